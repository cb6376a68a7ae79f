"""The safe-gust basin: the largest gust from which the bus returns to straight running.

A gust (the paper's pulse at the trailer, :mod:`cosim.bus.scenario`) of force g is safe
if the motion it starts dies out: the last of ``cycles`` cycles between returns to the
section θ = 0 is smaller (max|θ|) than the first one after the skipped one (or the motion
stopped crossing). It is
unsafe if the motion escapes (|θ| > :data:`~cosim.analysis.periodic.ESCAPE_RAD`, the
vehicle jackknifes) or grows. The largest safe gust is found by bisection in log g between
the last safe and the first unsafe gust of a grid. Below a subcritical Hopf point it is
the kick that lands on the unstable cycle; at and above V_crit it is 0.
"""
from __future__ import annotations

import math

from .periodic import SKIPPED_CYCLES, Kick, Shooter


def is_safe(kick: Kick) -> bool:
    """True if the motion after the gust of ``kick`` died out (see the module docstring)."""
    if kick.end == "escaped":
        return False
    peaks = kick.peaks_rad
    if len(peaks) < SKIPPED_CYCLES + 2:
        return True                          # stopped crossing: decayed (or overdamped)
    return peaks[-1] < peaks[SKIPPED_CYCLES]


def safe_gust(shooter: Shooter, kicks, cycles: int = 8, rtol: float = 0.01,
              hint_n: float | None = None):
    """The largest safe gust [N], bisected to ``rtol``; 0.0 if the smallest gust of the grid
    is unsafe; None if every gust up to the grid's largest is safe.

    ``kicks``: the grid of :func:`~cosim.analysis.periodic.find_orbits`; the first gust whose
    short return-map sample grows starts the search, each bracket end is then confirmed by
    following ``cycles`` returns. ``hint_n``: a kick on the unstable cycle (the boundary of
    the basin along the kicks), tried first as a bracket of width ``rtol``.
    """
    def safe(g: float) -> bool:
        return is_safe(shooter.kick(g, crossings=cycles + 2, max_periods=cycles + 4))
    if hint_n:
        lo, hi = hint_n / (1 + rtol) ** 0.5, hint_n * (1 + rtol) ** 0.5
        if safe(lo) and not safe(hi) and not any(not safe(k.gust_n) for k in kicks
                                                  if k.gust_n < lo and k.growth() >= 0):
            return lo
    grid = sorted(kicks, key=lambda k: k.gust_n)
    gusts = [k.gust_n for k in grid]
    first = next((i for i, k in enumerate(grid) if k.growth() >= 0), len(grid))
    i_hi = min(first, len(grid) - 1)
    while i_hi < len(grid) and safe(gusts[i_hi]):
        i_hi += 1
    if i_hi == len(grid):
        return None
    i_lo = i_hi - 1
    while i_lo >= 0 and not safe(gusts[i_lo]):
        i_lo -= 1
    if i_lo < 0:
        return 0.0
    lo, hi = gusts[i_lo], gusts[i_lo + 1]
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if safe(mid) else (lo, mid)
    return lo
