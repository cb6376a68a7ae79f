"""The tube's tolerances (:mod:`cosim.analysis.tube`), apart from it so that the command
line's help can name the defaults without importing numpy."""
from __future__ import annotations

from dataclasses import dataclass

#: defaults chosen for a supplier's regression: 1 % of the reference's range, 1 ms (our step)
DEFAULT_REL = 0.01
DEFAULT_ABS = 0.0
DEFAULT_DT_S = 1e-3


@dataclass(frozen=True)
class Tolerance:
    """The tube's half-widths: ``rel`` of the reference's range, ``abs`` in the signal's unit
    (the larger wins), ``dt_s`` in seconds."""

    rel: float = DEFAULT_REL
    abs: float = DEFAULT_ABS
    dt_s: float = DEFAULT_DT_S
