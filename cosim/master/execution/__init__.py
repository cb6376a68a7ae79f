"""Running a system: the execution (libcosim's shape: slaves, one algorithm, observers,
manipulators), instances, the watchdog of in-process calls, sessions stepped by their
caller, the compiled stepping core and the pool of processes that run whole cases.
Imports the slaves, system and model rooms and the base.
"""
