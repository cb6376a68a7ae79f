"""The CPU time of this process's step loops: a study's floor (benchmarks/studies.py).

Every completed run of an :class:`~cosim.master.execution.execution.Execution` and every
drive of one FMU by the core (:mod:`.core.drive`: a joint's trim and identification) adds
the CPU time of the thread that stepped; a case records the difference across it.
"""
from __future__ import annotations

_TOTAL = [0.0]


def count_loop_cpu(seconds: float) -> float:
    """Add a step loop's CPU time [s]; returns it."""
    _TOTAL[0] += seconds
    return seconds


def loop_cpu_total() -> float:
    """CPU time [s] of every step loop completed in this process so far."""
    return _TOTAL[0]
