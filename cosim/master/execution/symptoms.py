"""Symptoms of an FMU that misbehaves without a word (status OK), found in the finished trace.

Cheap checks on what was recorded, said as notices with the way out (prefixed
:data:`WARNING`: the outputs are likely wrong although every status was OK); nothing is
changed.
"""
from __future__ import annotations

import numpy as np

#: the prefix of a notice that says the run's numbers are likely wrong (said as a warning,
#: flagged in studies' rows), not just what the master did
WARNING = "warning: "


def warnings_in(notices) -> list[str]:
    """The warnings among a run's notices, without the prefix (for a study's row)."""
    return [n[len(WARNING):] for n in notices if n.startswith(WARNING)]


def frozen_output_notices(system, recorded_columns, rec, stop_s: float) -> list[str]:
    """Told the stop time, a co-simulation FMU whose continuous output moved in the first
    step and never again: the signature of an FMU that integrated straight to its stop time
    in its first step (OpenModelica 1.13's CS FMUs with their default solver do), which its
    status does not reveal."""
    spec = system.spec
    if rec.n < 4:
        return []
    out = []
    for label, _, kind, *_ in recorded_columns:
        name, _, var = label.partition(".")
        info = system.infos.get(name)
        v = info.variables.get(var) if info else None
        if kind != "out" or v is None or v.variability != "continuous" or \
                info.model_exchange or not spec.tells_stop_time(name):
            continue
        x = rec.column(label)
        if np.all(np.isfinite(x)) and x[1] != x[0] and np.ptp(x[1:]) == 0:
            out.append(f"{WARNING}{name} ({info.path.name}): {var} jumped in the first step and then "
                       f"kept its value for the whole run while the FMU was told the stop "
                       f"time {stop_s:g} s; some tools' FMUs then integrate straight to the "
                       "stop time in their first step: run with --tell-stop-time no (system "
                       "files: stop_time_defined = false)")
    return out
