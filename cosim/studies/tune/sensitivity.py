"""Does the objective depend on each free parameter? Measured, not guessed from the trials.

A rank correlation over the search's trials mistakes chance for influence: the trials differ
in every parameter at once, so a parameter without any effect (a relief valve that never
opens in the requirements' motions) can correlate with the objective through the others. The
probe asks the model instead: from the best trial, each free parameter alone is moved to its
start value (or, when the best lies near the start, to its farther bound) and the change of
the objective is measured. A parameter whose move changes the objective by less than
:data:`NO_EFFECT_RTOL` (and leaves the best feasible) has no effect there: the tuned design
keeps its start value, a choice the search's arbitrary last digits should not make, and
the design with every such parameter at its start is run once more to check it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: relative change of the objective below which moving a parameter has no effect
NO_EFFECT_RTOL = 1e-3
#: a best value within this share of its bounds' span from the start is "at the start":
#: the probe moves it to the farther bound instead
NEAR_START = 0.05


@dataclass(frozen=True)
class Probe:
    """One parameter moved alone from the best trial: where to, and what it changed."""

    name: str
    moved_to: float
    objective_change: float | None     # relative to the best objective; None: the probe failed
    feasible: bool

    @property
    def no_effect(self) -> bool:
        return self.feasible and self.objective_change is not None and \
            abs(self.objective_change) < NO_EFFECT_RTOL


@dataclass(frozen=True)
class Sensitivity:
    """The probes of the best trial and the design written from it."""

    best_number: int
    probes: tuple                      # Probe per free parameter
    settled: dict | None               # the best's values, no-effect ones at their start (checked)

    def as_dict(self) -> dict:
        return {p.name: {"moved_to": p.moved_to, "objective_change": p.objective_change,
                         "feasible": p.feasible, "no_effect": p.no_effect} for p in self.probes}


def _probe_value(free, best_value: float) -> float:
    span = free.high - free.low
    if free.start is not None and abs(best_value - free.start) > NEAR_START * span:
        return float(free.start)
    return float(free.low if abs(best_value - free.low) > abs(best_value - free.high)
                 else free.high)


def probe(ev, best) -> Sensitivity:
    """Move each free parameter of ``best`` alone (one batch on the pool), then check the
    design with the no-effect parameters at their start values."""
    free = ev.spec.free
    base = ev.objective(best.record)
    scale = abs(base) if np.isfinite(base) and base != 0 else 1.0
    moved = [dict(best.values, **{f.name: _probe_value(f, best.values[f.name])}) for f in free]
    records = ev.evaluate(None, "probe", moved)
    probes = []
    for f, values, rec in zip(free, moved, records):
        obj = ev.objective(rec)
        change = (obj - base) / scale if np.isfinite(obj) else None
        probes.append(Probe(f.name, values[f.name], change, ev.feasible(rec)))
    reset = {p.name: p.moved_to for p, f in zip(probes, free)
             if p.no_effect and f.start is not None and p.moved_to == f.start}
    if not reset:
        return Sensitivity(best.number, tuple(probes), None)
    settled = dict(best.values, **reset)
    rec = ev.evaluate(None, "probe", [settled])[0]
    obj = ev.objective(rec)
    ok = ev.feasible(rec) and np.isfinite(obj) and abs(obj - base) / scale < NO_EFFECT_RTOL
    return Sensitivity(best.number, tuple(probes), settled if ok else None)
