"""The study kernel: what every study's cases share — compare, sweep, tune, postcritical.

A case's joint's labels (the joint itself and the task: :mod:`.case`), its identification (the
equivalent c, k, f at the critical-mode frequency per load, an amplitude sweep, a speed
schedule), the metrics and verdict of a gust case and their step check, the words of a
case's outcome, and the map's rows of an identified joint. The studies import these from
here and never from each other.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis.cases import build_case, identified_case
from ..analysis.identify import identify
from ..analysis.linearize import back_to_trim, settle
from ..analysis.stability import critical_speed, critical_speed_scheduled
from ..analysis.verdict import verdict
from ..bus.interface import JOINT_TORQUE, VEHICLE_THETA
from ..bus.jointdrive import JointSpec
from ..bus.metrics import (C_EQ, ENERGY, FREQUENCY, GROWTH_RATE, K_EQ, PEAK_PRESSURE,
                           PEAK_THETA, PEAK_TORQUE, SETTLING, V_CRIT)
from ..bus.scenario import GUST_AT_S, verdict_start_s
from ..master import warnings_in

ID_SPEED_KMH = 40.0
SCHEDULE_RTOL = 0.01        # |ΔK(jω)| / |K(jω)| that marks a speed-scheduled joint
SWEEP_AMPS_DEG = (1.0, 5.0)  # amplitude sweep beyond the 0.1° of the equivalent c, k
MIN_STOP_S = GUST_AT_S + 13.0


def file_label(label: str) -> str:
    """A label as part of a file name (``s1/joint`` → ``s1_joint``)."""
    return label.replace("/", "_").replace("\\", "_")


def unique_labels(paths) -> list[str]:
    """The shortest path suffix (without ``.fmu``) that tells each FMU apart: ``s1/joint``."""
    parts = [Path(p).with_suffix("").parts for p in paths]
    labels = []
    for i, p in enumerate(parts):
        for n in range(1, len(p) + 1):
            mine = p[-n:]
            if all(q[-n:] != mine for j, q in enumerate(parts) if j != i) or n == len(p):
                labels.append("/".join(mine))
                break
    return labels


def outcome(row: dict) -> str:
    """What a gust case says: 'stable', 'unstable', 'jackknifed', 'undetermined' or 'failed'.

    The same words as ``buscosim run`` (:func:`cosim.analysis.verdict.run_words`).

    A run that grew until the model's validity limit (the vehicle's jackknife
    limit) ended with status 'failed' but is an unstable result, not a failure; any other
    failed run is 'failed', whatever its trace looked like before.
    """
    status, kind = row.get("status"), row.get("verdict")
    if status == "terminated":             # the vehicle ended the run: it jackknifed
        return "jackknifed"
    # 'oscillatory' and 'divergent': the words of rows written before the verdict and the
    # mode were told apart (a resumed study)
    if status == "failed" and kind in ("unstable", "oscillatory", "divergent") \
            and row.get("failed_at_s") is not None and "jackknif" in (row.get("error") or ""):
        return "unstable"
    if status != "ok" or kind is None:
        return "failed"
    return {"stable": "stable", "undetermined": "undetermined"}.get(kind, "unstable")


def _identify_at(drv, speed_kmh: float, experiments: list) -> list:
    """Trim once at ``speed_kmh``; identify (c, k, f) for each (f [Hz], amplitude [deg])."""
    u = speed_kmh / 3.6
    settle(drv, u)
    drv.save_trim()
    out = []
    for f, amp_deg in experiments:
        r = identify(drv, f, math.radians(amp_deg), speed_mps=u)
        out.append([r.c_nms_per_rad, r.k_nm_per_rad, f])
        back_to_trim(drv, u)
    return out


def identify_joint(spec: JointSpec, loads_f: list, per_speed: list,
                   amps_deg=SWEEP_AMPS_DEG) -> dict:
    """``{"id": {load: [c, k, f]}, "amplitude": [[amp_deg, c, k]], "scheduled": …}``.

    ``loads_f``: ``[[load, f_hz]]``, identified at ID_SPEED_KMH; ``per_speed``:
    ``[[load, v_kmh, f_hz]]``; ``amps_deg``: the amplitude sweep's amplitudes beyond 0.1°
    (none: ``()``). If the joint's c or k changes by more than SCHEDULE_RTOL
    between ID_SPEED_KMH and the highest speed (a speed-scheduled valve), ``scheduled`` is
    ``[[load, v_kmh, c, k, f]]`` at every speed, else None.
    """
    with spec.driver() as drv:
        f0 = loads_f[0][1]        # the amplitude sweep runs at the first load's frequency
        rows = _identify_at(drv, ID_SPEED_KMH, [(f, 0.1) for _, f in loads_f]
                            + [(f0, a) for a in amps_deg])
        rows, sweep = rows[:len(loads_f)], rows[len(loads_f):]
        out = {"id": {load: r for (load, _), r in zip(loads_f, rows)}, "scheduled": None,
               "amplitude": [[0.1] + rows[0][:2]]
               + [[a, c, k] for a, (c, k, _) in zip(amps_deg, sweep)]}
        if "speed_mps" not in drv.ports or not per_speed:
            return out
        v_top = max(v for _, v, _ in per_speed)
        c0, k0, _ = rows[0]
        (c1, k1, _), = _identify_at(drv, v_top, [(f0, 0.1)])
        scale = max(abs(c0) * 2 * math.pi * f0, abs(k0), 1e-9)   # |K(jω)|
        if max(abs(c1 - c0) * 2 * math.pi * f0, abs(k1 - k0)) <= SCHEDULE_RTOL * scale:
            return out
        sched = []
        for v in sorted({v for _, v, _ in per_speed}):
            keys = [(load, f) for load, vv, f in per_speed if vv == v]
            for (load, _), r in zip(keys, _identify_at(drv, v, [(f, 0.1) for _, f in keys])):
                sched.append([load, v, *r])
        out["scheduled"] = sched
    return out


def half_step_check(opts, at_h: dict):
    """The gust case of ``opts`` again at h/2 (full rate, no trace; in a fresh process for an
    FMU that allows one instance per process): its
    :class:`~cosim.analysis.step_check.StepCheck` against the metrics ``at_h``."""
    from ..analysis.step_check import NUMBERS, StepCheck, coupling_order, half_step, judged_at
    half, word = judged_at(half_step(opts))
    return StepCheck(opts.step_s, coupling_order(opts.algorithm, opts.extrapolate),
                     {k: at_h.get(k) for k in NUMBERS}, {k: half.get(k) for k in NUMBERS},
                     _word(at_h), word)


def _word(metrics: dict) -> str:
    """The verdict word of a case's metrics, as ``buscosim run`` says it."""
    return outcome(dict(metrics, status=metrics.get("run_status")))


def gust_metrics(res, data=None) -> dict:
    """Metrics and verdict of a gust run's result ``res`` and its full-rate trace ``data``
    (default: the rows it recorded), and θ(t) at about 100 Hz for the overlays."""
    from ..analysis.step_check import trace_numbers
    data = res.recorder.as_dict() if data is None else data
    t, th = np.asarray(data["time_s"]), np.asarray(data[VEHICLE_THETA])
    every = max(1, round(0.01 / (t[1] - t[0]))) if len(t) > 1 else 1
    energy = [data[k] for k in data if k.endswith("energy_dissipated_j")]  # (reads one)
    after = t >= GUST_AT_S
    peak = float(np.max(np.abs(th[after]))) if after.any() else 0.0
    # a failed run is no verdict (a crash before the window would read as "stable, 0.0"),
    # unless it failed at the vehicle's jackknife limit: then its growth is the result
    judged = res.status in ("ok", "terminated") or "jackknif" in (res.reason or "")
    v = verdict(t, th, verdict_start_s(GUST_AT_S)) if judged else None
    settle_s = None
    if v is not None and v.word == "stable" and peak > 0:
        above = np.nonzero(np.abs(th) > 0.05 * peak)[0]
        if above.size and above[-1] < len(t) - 1:     # back within 5 % of the peak for good
            settle_s = float(t[above[-1] + 1] - GUST_AT_S)
    numbers = trace_numbers(data, v)
    return {"run_status": res.status, "error": res.reason, "failed_at_s": res.failed_at_s,
            PEAK_THETA.name: math.degrees(peak),
            "verdict": v and v.word, "mode": v and v.mode, "marginal": v and v.marginal,
            GROWTH_RATE.name: v and v.growth_rate_per_s,
            FREQUENCY.name: v and v.frequency_hz, SETTLING.name: settle_s,
            "verdict_reason": (v.reason or None) if v else None,
            "modes": [m.as_dict() for m in v.modes] if v else [],
            "run_warning": "; ".join(warnings_in(res.notices)) or None,
            PEAK_TORQUE.name: numbers.get(PEAK_TORQUE.name),
            PEAK_PRESSURE.name: numbers.get(PEAK_PRESSURE.name),
            ENERGY.name: float(energy[0][-1]) if energy else None,
            "time_s": t[::every].tolist(), "theta_deg": np.degrees(th[::every]).tolist(),
            "torque_nm": (np.asarray(data[JOINT_TORQUE])[::every].tolist()
                          if JOINT_TORQUE in data else None)}


def map_rows(ident, load: str, speeds_kmh) -> dict:
    """speed -> equivalent c, k and the map's critical speed for one joint and load
    (``ident``: the record of a ``compare-identify`` task)."""
    speeds = [float(v) for v in speeds_kmh]
    if ident.get("status") != "ok":
        return {v: {C_EQ.name: None, K_EQ.name: None, V_CRIT.name: None, "kind": "error",
                    "id_error": ident.get("error")} for v in speeds}
    c, k, f = ident["id"][load]
    sched = ident.get("scheduled")
    known = ident.get("critical") or {}
    v_crit, kind = (known[load] if known.get("speeds_kmh") == speeds and load in known
                    else map_critical(ident, load, speeds))
    if not sched:
        row = {C_EQ.name: c, K_EQ.name: k, "f_eq_hz": f, V_CRIT.name: v_crit,
               "kind": kind, "scheduled": False}
        return {v: dict(row) for v in speeds}
    per_v = {v: (c, k, f) for ld, v, c, k, f in sched if ld == load}
    return {v: {C_EQ.name: per_v[v][0], K_EQ.name: per_v[v][1], "f_eq_hz": per_v[v][2],
                V_CRIT.name: v_crit, "kind": kind, "scheduled": True}
            for v in speeds}


def map_critical(ident, load: str, speeds_kmh) -> tuple:
    """(V_crit [km/h] or None, kind) of the map with one joint's identified c, k at ``load``
    (scheduled over ``speeds_kmh`` for a speed-scheduled valve); ``ident``: the record of a
    ``compare-identify`` task, whose worker stores them as ``critical`` (the study's process
    then computes none)."""
    speeds = [float(v) for v in speeds_kmh]
    sched = ident.get("scheduled")
    if not sched:
        c, k, _ = ident["id"][load]
        cs = critical_speed(identified_case(load, c, k))
        return cs.v_crit_kmh, cs.kind
    per_v = {v: (c, k) for ld, v, c, k, _ in sched if ld == load}
    cs = critical_speed_scheduled(build_case(load, 0, 0).params, speeds,
                                  [per_v[v][0] for v in speeds], [per_v[v][1] for v in speeds])
    return cs.v_crit_kmh, cs.kind
