"""The articulated bus on the master: joint interface and maps, default system, events, builds."""
