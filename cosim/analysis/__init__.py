"""Analyses: stability maps and critical speeds, identification, trim and linearization,
coupled linearization, verdicts from traces, characteristic curves."""
