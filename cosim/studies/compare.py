"""Comparison of joint FMUs (valve designs, suppliers) over loads and speeds.

Per design × load: the equivalent (c, k) at the critical-mode frequency and the
critical speed of the map with them. Per design × load × speed: a gust
co-simulation with peak |θ|, verdict (growth rate or settling time), peak joint
torque and dissipated energy. Every case runs in its own process, ``jobs`` at a
time; a failing case is reported in the table and does not stop the others.
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from ..analysis.cases import build_case
from ..analysis.identify import identify
from ..analysis.linearize import back_to_trim, critical_mode_frequency, settle
from ..analysis.stability import critical_speed, critical_speed_scheduled
from ..analysis.verdict import verdict
from ..bus.interface import JOINT, VEHICLE_THETA
from ..bus.run import run_bus
from ..bus.system import RunOptions
from ..master.isolation import needs_fresh_process, run_cases
from ..master.output import atomic_write_text, ensure_dir
from ..bus.scenario import verdict_start_s
from .compare_cases import GUST_AT_S, ID_SPEED_KMH, SCHEDULE_RTOL, SWEEP_AMPS_DEG, CompareStudy, \
    file_label
from .compare_cases import outcome
from .compare_report import growth_plot, overlays, report
from .report_html import html_report

def _identify_at(drv, speed_kmh: float, experiments: list) -> list:
    """Trim once at ``speed_kmh``; identify (c, k, f) for each (f [Hz], amplitude [deg])."""
    u = speed_kmh / 3.6
    settle(drv, u)
    drv.save_trim()
    out = []
    for f, amp_deg in experiments:
        r = identify(drv, f, math.radians(amp_deg), speed_mps=u)
        out.append((r.c_nms_per_rad, r.k_nm_per_rad, f))
        back_to_trim(drv, u)
    return out


def _identify(args) -> dict:
    """(joint, [(load, f_hz)], {(load, v): f_hz}) -> identified (c, k, f).

    ``{"id": {load: (c, k, f)}, "scheduled": None | {(load, v): (c, k, f)}}``: at
    ID_SPEED_KMH; if the joint's c or k changes by more than SCHEDULE_RTOL between
    ID_SPEED_KMH and the highest speed (a speed-scheduled valve), at every speed.
    """
    joint, loads_f, per_speed = args
    with joint.spec.driver() as drv:
        f0 = loads_f[0][1]        # the amplitude sweep runs at the first load's frequency
        rows = _identify_at(drv, ID_SPEED_KMH, [(f, 0.1) for _, f in loads_f]
                            + [(f0, a) for a in SWEEP_AMPS_DEG])
        rows, sweep = rows[:len(loads_f)], rows[len(loads_f):]
        out = {"id": {load: r for (load, _), r in zip(loads_f, rows)}, "scheduled": None,
               "amplitude": [(0.1,) + rows[0][:2]]
               + [(a, c, k) for a, (c, k, _) in zip(SWEEP_AMPS_DEG, sweep)]}
        if "speed_mps" not in drv.ports or not per_speed:
            return out
        v_top = max(v for _, v in per_speed)
        c0, k0, _ = rows[0]
        (c1, k1, _), = _identify_at(drv, v_top, [(f0, 0.1)])
        scale = max(abs(c0) * 2 * math.pi * f0, abs(k0), 1e-9)   # |K(jω)|
        if max(abs(c1 - c0) * 2 * math.pi * f0, abs(k1 - k0)) <= SCHEDULE_RTOL * scale:
            return out
        sched = {}
        for v in sorted({v for _, v in per_speed}):
            keys = [key for key in per_speed if key[1] == v]
            for key, r in zip(keys, _identify_at(drv, v, [(per_speed[key], 0.1) for key in keys])):
                sched[key] = r
        out["scheduled"] = sched
    return out


def _gust(args) -> dict:
    """Gust co-simulation of one joint × load × speed; returns metrics and writes the trace."""
    joint, load, v_kmh, vehicle, stop_s, out_dir = args
    opts = RunOptions(joint_fmu=joint.fmu, vehicle_fmu=vehicle, joint_map=joint.joint_map,
                      load=load, speed_mps=v_kmh / 3.6, stop_s=stop_s, gust_at_s=GUST_AT_S,
                      params=joint.spec.run_params())
    path = Path(out_dir) / f"{file_label(joint.name)}_{load}_{v_kmh:g}.csv"
    res = run_bus(opts, path).result
    data = res.recorder.as_dict()
    t, th = data["time_s"], data[VEHICLE_THETA]
    torque = next(v for k, v in data.items() if k.startswith(f"{JOINT}."))
    energy = [v for k, v in data.items() if k.endswith("energy_dissipated_j")]
    after = t >= GUST_AT_S
    peak = float(np.max(np.abs(th[after]))) if after.any() else 0.0
    v = verdict(t, th, verdict_start_s(GUST_AT_S))
    settle_s = None
    if v.kind == "stable" and peak > 0:
        above = np.nonzero(np.abs(th) > 0.05 * peak)[0]
        if above.size and above[-1] < len(t) - 1:     # back within 5 % of the peak for good
            settle_s = float(t[above[-1] + 1] - GUST_AT_S)
    return {"status": res.status, "error": res.reason, "failed_at_s": res.failed_at_s,
            "peak_theta_deg": math.degrees(peak),
            "verdict": v.kind, "growth_rate_per_s": v.growth_rate_per_s,
            "frequency_hz": v.frequency_hz, "settling_time_s": settle_s,
            "peak_torque_nm": float(np.max(np.abs(torque))),
            "energy_j": float(energy[0][-1]) if energy else None, "csv": str(path),
            "time_s": t[:: 10].tolist(), "theta_deg": np.degrees(th[:: 10]).tolist()}


def run_compare(study: CompareStudy, out_dir, progress=None) -> list[dict]:
    """Run every case of ``study``; write summary.csv, overlays and report.md into ``out_dir``.

    ``progress(done, total)`` is called after each finished case.
    """
    joints, loads, speeds_kmh = study.joints, study.loads, study.speeds_kmh
    out = ensure_dir(out_dir)
    traces = ensure_dir(out / "traces")
    f_crit = {load: critical_mode_frequency(build_case(load, 0, 0), ID_SPEED_KMH) for load in loads}
    f_speed = {(load, float(v)): critical_mode_frequency(build_case(load, 0, 0), float(v))
               for load in loads for v in speeds_kmh}
    id_cases = [(j, [(load, f_crit[load]) for load in loads], f_speed) for j in joints]
    gust_cases = [(j, load, float(v), study.vehicle_fmu, study.stop_s, str(traces))
                  for j in joints for load in loads for v in speeds_kmh]
    fresh = needs_fresh_process([j.fmu for j in joints] + [study.vehicle_fmu])
    results = run_cases(_dispatch, [("id", c) for c in id_cases]
                        + [("gust", c) for c in gust_cases], study.jobs, progress, fresh=fresh)
    ids, gusts = results[:len(id_cases)], iter(results[len(id_cases):])
    rows = []
    for j, ident in zip(joints, ids):
        for load in loads:
            map_rows = _map_rows(ident, load, speeds_kmh)
            for v in speeds_kmh:
                g = next(gusts)                 # gust_cases are in joint, load, speed order
                row = dict(map_rows[float(v)], design=j.name, load=load, speed_kmh=float(v))
                if isinstance(g, Exception):
                    row.update(status="error", error=str(g))
                else:
                    row.update({k2: g[k2] for k2 in _GUST_KEYS})
                    row["_trace"] = (g["time_s"], g["theta_deg"])
                rows.append(row)
    _write_summary(rows, out / "summary.csv")
    figures = overlays(rows, loads, speeds_kmh, out)
    figures["_growth"] = growth_plot(rows, joints, loads, out)
    report(rows, joints, loads, speeds_kmh, figures, out / "report.md", ids)
    html_report(out / "report.md", out / "report.html")
    return rows


_GUST_KEYS = ("status", "error", "failed_at_s", "peak_theta_deg", "verdict", "growth_rate_per_s",
              "frequency_hz", "settling_time_s", "peak_torque_nm", "energy_j", "csv")


def _map_rows(ident, load: str, speeds_kmh) -> dict:
    """speed -> equivalent c, k and the map's critical speed for one joint and load."""
    speeds = [float(v) for v in speeds_kmh]
    if isinstance(ident, Exception):
        return {v: dict(c_eq_nms_per_rad=None, k_eq_nm_per_rad=None, v_crit_kmh=None,
                        kind="error", id_error=str(ident)) for v in speeds}
    c, k, f = ident["id"][load]
    sched = ident.get("scheduled")
    if not sched:
        cs = critical_speed(build_case(load, c, k))
        row = dict(c_eq_nms_per_rad=c, k_eq_nm_per_rad=k, f_eq_hz=f, v_crit_kmh=cs.v_crit_kmh,
                   kind=cs.kind, scheduled=False)
        return {v: dict(row) for v in speeds}
    per_v = {v: sched[(load, v)] for v in speeds}
    cs = critical_speed_scheduled(build_case(load, 0, 0).params, speeds,
                                  [per_v[v][0] for v in speeds], [per_v[v][1] for v in speeds])
    return {v: dict(c_eq_nms_per_rad=per_v[v][0], k_eq_nm_per_rad=per_v[v][1],
                    f_eq_hz=per_v[v][2], v_crit_kmh=cs.v_crit_kmh, kind=cs.kind, scheduled=True)
            for v in speeds}


def _dispatch(item):
    kind, case = item
    return _identify(case) if kind == "id" else _gust(case)


COLUMNS = ("design", "load", "speed_kmh", "c_eq_nms_per_rad", "k_eq_nm_per_rad", "f_eq_hz",
           "scheduled", "v_crit_kmh", "kind", "outcome", "status", "failed_at_s", "verdict",
           "peak_theta_deg", "growth_rate_per_s", "frequency_hz", "settling_time_s",
           "peak_torque_nm", "energy_j", "error", "id_error", "csv")


def _write_summary(rows, path) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        r = dict(r, outcome=outcome(r))         # the word of report.md and buscosim run
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    atomic_write_text(path, buf.getvalue())


