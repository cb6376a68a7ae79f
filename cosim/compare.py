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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .isolation import run_cases
from .output import atomic_write_text, ensure_dir

GUST_AT_S = 5.0
ID_SPEED_KMH = 40.0
SCHEDULE_RTOL = 0.01        # |ΔK(jω)| / |K(jω)| that marks a speed-scheduled joint
SWEEP_AMPS_DEG = (1.0, 5.0)  # amplitude sweep beyond the 0.1° of the equivalent c, k


@dataclass(frozen=True)
class Joint:
    """A joint FMU to compare: name (file stem), path, joint map and parameters."""

    name: str
    fmu: str
    joint_map: str = ""
    params: tuple = ()            # ((name, value), ...) FMU parameters/start values


def _identify_at(drv, speed_kmh: float, experiments: list) -> list:
    """Trim once at ``speed_kmh``; identify (c, k, f) for each (f [Hz], amplitude [deg])."""
    from .identify import identify
    from .linearize import back_to_trim, settle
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
    from .jointdrive import JointDriver, parse_joint_map
    joint, loads_f, per_speed = args
    with JointDriver(joint.fmu, parse_joint_map(joint.joint_map), dict(joint.params)) as drv:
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
    from .execution import Execution
    from .runner import RunOptions, default_system, spec_as_dict, write_results
    from .system import System
    from .verdict import verdict
    joint, load, v_kmh, vehicle, stop_s, out_dir = args
    opts = RunOptions(joint_fmu=joint.fmu, vehicle_fmu=vehicle, joint_map=joint.joint_map,
                      load=load, speed_mps=v_kmh / 3.6, stop_s=stop_s, gust_at_s=GUST_AT_S,
                      params=tuple(f"joint.{n}={v}" for n, v in joint.params))
    spec, _ = default_system(opts)
    system = System(spec)
    res = Execution(system).run()
    path = Path(out_dir) / f"{joint.name}_{load}_{v_kmh:g}.csv"
    write_results(res, system, path, spec_as_dict(spec))
    data = res.recorder.as_dict()
    t, th = data["time_s"], data["vehicle.theta_rad"]
    torque = next(v for k, v in data.items() if k.startswith("joint.") and k != "time_s")
    energy = [v for k, v in data.items() if k.endswith("energy_dissipated_j")]
    after = t >= GUST_AT_S
    peak = float(np.max(np.abs(th[after]))) if after.any() else 0.0
    v = verdict(t, th, GUST_AT_S + 3.0)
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


def run_compare(joints, loads, speeds_kmh, vehicle_fmu, out_dir, stop_s=30.0, jobs=None,
                progress=None) -> list[dict]:
    """Run everything; write summary.csv, overlays and report.md into ``out_dir``."""
    from .errors import ConfigError
    if not stop_s > GUST_AT_S + 3.0:
        raise ConfigError(f"--stop-time {stop_s:g} s: the verdict uses θ after {GUST_AT_S + 3:g} s "
                          f"(gust at {GUST_AT_S:g} s + 3 s); use ≥ {GUST_AT_S + 13:g} s, 30 s "
                          "resolves growth rates of ±0.01 1/s")
    from .cases import build_case
    from .linearize import critical_mode_frequency
    out = ensure_dir(out_dir)
    traces = ensure_dir(out / "traces")
    f_crit = {load: critical_mode_frequency(build_case(load, 0, 0), ID_SPEED_KMH) for load in loads}
    f_speed = {(load, float(v)): critical_mode_frequency(build_case(load, 0, 0), float(v))
               for load in loads for v in speeds_kmh}
    id_cases = [(j, [(load, f_crit[load]) for load in loads], f_speed) for j in joints]
    gust_cases = [(j, load, float(v), vehicle_fmu, stop_s, str(traces))
                  for j in joints for load in loads for v in speeds_kmh]
    results = run_cases(_dispatch, [("id", c) for c in id_cases]
                        + [("gust", c) for c in gust_cases], jobs, progress)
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
    from .compare_report import overlays, report
    _write_summary(rows, out / "summary.csv")
    figures = overlays(rows, loads, speeds_kmh, out)
    report(rows, joints, loads, speeds_kmh, figures, out / "report.md", ids)
    return rows


_GUST_KEYS = ("status", "error", "failed_at_s", "peak_theta_deg", "verdict", "growth_rate_per_s",
              "frequency_hz", "settling_time_s", "peak_torque_nm", "energy_j", "csv")


def outcome(row: dict) -> str:
    """What a gust case says: 'stable', 'unstable', 'undetermined' or 'failed'.

    A run that grew until the model's validity limit (the vehicle's jackknife
    limit) ended with status 'failed' but is an unstable result, not a failure.
    """
    status, kind = row.get("status"), row.get("verdict")
    if status == "failed" and kind in ("oscillatory", "divergent") \
            and row.get("failed_at_s") is not None:
        return "unstable"
    if status != "ok" or kind is None:
        return "failed"
    return {"stable": "stable", "undetermined": "undetermined"}.get(kind, "unstable")


def _map_rows(ident, load: str, speeds_kmh) -> dict:
    """speed -> equivalent c, k and the map's critical speed for one joint and load."""
    from .cases import build_case
    from .stability import critical_speed, critical_speed_scheduled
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
           "scheduled", "v_crit_kmh", "kind", "status", "failed_at_s", "verdict",
           "peak_theta_deg", "growth_rate_per_s", "frequency_hz", "settling_time_s",
           "peak_torque_nm", "energy_j", "error", "id_error", "csv")


def _write_summary(rows, path) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    atomic_write_text(path, buf.getvalue())


