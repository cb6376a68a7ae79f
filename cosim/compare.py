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


@dataclass(frozen=True)
class Joint:
    """A joint FMU to compare: name (file stem), path, joint map and parameters."""

    name: str
    fmu: str
    joint_map: str = ""
    params: tuple = ()            # ((name, value), ...) FMU parameters/start values


def _identify_at(drv, speed_kmh: float, freqs: list) -> list:
    """Trim at ``speed_kmh`` and identify (c, k) at 0.1° at each frequency [Hz]."""
    from .identify import identify
    from .linearize import back_to_trim, settle
    u = speed_kmh / 3.6
    settle(drv, u)
    drv.save_trim()
    out = []
    for f in freqs:
        r = identify(drv, f, math.radians(0.1), speed_mps=u)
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
        rows = _identify_at(drv, ID_SPEED_KMH, [f for _, f in loads_f])
        out = {"id": {load: r for (load, _), r in zip(loads_f, rows)}, "scheduled": None}
        if "speed_mps" not in drv.ports or not per_speed:
            return out
        v_top = max(v for _, v in per_speed)
        c0, k0, f0 = rows[0]
        (c1, k1, _), = _identify_at(drv, v_top, [f0])
        scale = max(abs(c0) * 2 * math.pi * f0, abs(k0), 1e-9)   # |K(jω)|
        if max(abs(c1 - c0) * 2 * math.pi * f0, abs(k1 - k0)) <= SCHEDULE_RTOL * scale:
            return out
        sched = {}
        for v in sorted({v for _, v in per_speed}):
            keys = [key for key in per_speed if key[1] == v]
            for key, r in zip(keys, _identify_at(drv, v, [per_speed[key] for key in keys])):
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
    _write_summary(rows, out / "summary.csv")
    figures = _overlays(rows, loads, speeds_kmh, out)
    _report(rows, joints, loads, speeds_kmh, figures, out / "report.md")
    return rows


_GUST_KEYS = ("status", "error", "failed_at_s", "peak_theta_deg", "verdict", "growth_rate_per_s",
              "frequency_hz", "settling_time_s", "peak_torque_nm", "energy_j", "csv")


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


def _overlays(rows, loads, speeds, out: Path) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .output import atomic_path
    figures = {}
    for load in loads:
        fig, axes = plt.subplots(len(speeds), 1, figsize=(9, 2.2 * len(speeds)), sharex=True,
                                 dpi=90, squeeze=False)
        for ax, v in zip(axes[:, 0], speeds):
            for r in rows:
                if r["load"] == load and r["speed_kmh"] == float(v) and "_trace" in r:
                    ax.plot(*r["_trace"], lw=1, label=r["design"])
            ax.set_ylabel(f"θ [deg]\n{v:g} km/h", fontsize=8)
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=7, ncol=6)
        axes[0, 0].set_title(f"gust response, load {load}", fontsize=10)
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        name = f"overlay_{load}.png"
        with atomic_path(out / name) as tmp:
            fig.savefig(tmp, format="png")
        plt.close(fig)
        figures[load] = name
        lines = ["time_s," + ",".join(f"{r['design']}@{r['speed_kmh']:g}kmh.theta_deg"
                                      for r in rows if r["load"] == load and "_trace" in r)]
        series = [r["_trace"] for r in rows if r["load"] == load and "_trace" in r]
        if series:
            for i, t in enumerate(series[0][0]):
                lines.append(f"{t:.6g}," + ",".join(f"{s[1][i]:.8g}" if i < len(s[1]) else ""
                                                    for s in series))
        atomic_write_text(out / f"overlay_{load}.csv", "\n".join(lines) + "\n")
    return figures


def _cell(rows, design, load, v) -> str:
    r = next((r for r in rows if r["design"] == design and r["load"] == load
              and r["speed_kmh"] == float(v)), None)
    if r is None:
        return "—"
    if r.get("status") != "ok" and (r.get("verdict") in (None, "stable", "undetermined")
                                    or r.get("failed_at_s") is None):
        return f"failed ({r.get('error') or r.get('status')})"
    if r.get("verdict") == "undetermined":
        return (f"undetermined (θ after {GUST_AT_S + 3:g} s holds less than half a period: "
                "use a longer --stop-time)")
    stopped = ""
    if r.get("status") != "ok":          # an unstable run that ended the model's validity
        why = r.get("error") or ""
        why = why.rsplit("failed: ", 1)[-1] if "failed: " in why else why
        stopped = f"; run stopped at {r['failed_at_s']:.1f} s: {why[:100]}"
    if r["verdict"] == "stable" and not stopped:
        return "stable, " + (f"settles (5 %) in {r['settling_time_s']:.1f} s"
                             if r["settling_time_s"] is not None else
                             f"decays, σ = {r['growth_rate_per_s']:+.3f} 1/s")
    return f"**unstable** ({r['verdict']}, σ = {r['growth_rate_per_s']:+.3f} 1/s{stopped})"


def _coupled_section(joints, loads, speeds) -> list[str]:
    """Coupled vs (c, k)-reduced least-stable eigenvalue for designs that are ours."""
    from joint_model import shipped_designs
    from vehicle_model.params import load_case

    from .coupled import compare
    ours = [(j, j.name.removeprefix("joint_")) for j in joints
            if j.name.removeprefix("joint_") in shipped_designs()]
    if not ours:
        return []
    lines = ["## Coupled linearization vs the (c, k) reduction", "",
             "Vehicle and the joint's internal states linearized together (our designs' Python "
             "models, seal friction off) against the 4-state model with c, k from the closed-form "
             "K(jω) at the critical-mode frequency. Least-stable eigenvalues [1/s]:", "",
             "| design | load | speed | coupled | reduced | Δσ | reduction |",
             "|---|---|---|---|---|---|---|"]
    poor = []
    for j, design in ours:
        for load in loads:
            for v in speeds:
                r = compare(design, load_case(load), float(v))
                lc, lr = r.lead_coupled, r.lead_reduced
                verdict = _reduction_verdict(lc, lr)
                if verdict != "adequate":
                    poor.append(f"{j.name} {load} {v:g} km/h")
                lines.append(f"| {j.name} | {load} | {v:g} km/h | {lc.real:+.4f} {lc.imag:+.3f}j | "
                             f"{lr.real:+.4f} {lr.imag:+.3f}j | {lc.real - lr.real:+.1e} | "
                             f"{verdict} |")
    lines += ["", "The reduction is *adequate* when the coupled mode has the reduced one's kind "
              "(oscillatory/real) and |Δσ| ≤ max(1e-3 1/s, 10 % of |σ|). "
              + (f"It is not at: {'; '.join(poor)}. There the slow internal modes of the joint "
                 "(accumulator gas, bleeds and leakage, time constants of minutes) couple with "
                 "a slow vehicle root (the divergence near its threshold): the frequency-domain "
                 "c, k of the critical oscillatory mode does not represent the joint at those "
                 "near-zero frequencies, so trust the co-simulation (and its duration) there."
                 if poor else "It is everywhere in this table: the joint's internal dynamics "
                 "(oil compliance, accumulators) act far from the critical mode's frequency."), ""]
    return lines


def _agreement(rows, design: str, params) -> str:
    """One sentence: do the map (equivalent c, k) and the gust co-simulations agree?"""
    agree, differ = 0, []
    for r in rows:
        if (r["design"] != design or r.get("v_crit_kmh", 0) is None
                or r.get("verdict") in (None, "undetermined")):
            continue
        map_stable = r.get("kind") == "none" or r["speed_kmh"] < r["v_crit_kmh"]
        sim_stable = r.get("status") == "ok" and r["verdict"] == "stable"
        if map_stable == sim_stable:
            agree += 1
        else:
            near = r.get("v_crit_kmh") is not None and abs(r["speed_kmh"] - r["v_crit_kmh"]) < 3
            differ.append(f"{r['load']} {r['speed_kmh']:g} km/h (map: "
                          f"{'stable' if map_stable else 'unstable'}, co-simulation: "
                          f"{'stable' if sim_stable else 'unstable'}"
                          + (", within 3 km/h of V_crit" if near else "") + ")")
    given = ", ".join(f"{n} = {v:g}" for n, v in params) if params else "none (FMU start values)"
    id_error = next((r["id_error"] for r in rows if r["design"] == design and r.get("id_error")), "")
    text = f"Parameters set: {given}. " + (f"Identification of c, k FAILED: {id_error}. "
                                            if id_error else "")
    if not agree + len(differ):
        return text + "No case where both the map and a co-simulation verdict exist."
    text += (f"Map (V_crit with the equivalent c, k) and gust co-simulations agree on "
             f"stable/unstable in {agree} of {agree + len(differ)} cases")
    return text + (f"; they differ at {'; '.join(differ)}." if differ else ".")


def _reduction_verdict(coupled: complex, reduced: complex) -> str:
    same_kind = (abs(coupled.imag) > 1e-6) == (abs(reduced.imag) > 1e-6)
    close = abs(coupled.real - reduced.real) <= max(1e-3, 0.1 * abs(reduced.real))
    if same_kind and close:
        return "adequate"
    return "**differs**" + ("" if same_kind else " (kind)")


def _value_range(rows, key: str) -> str:
    """'1.23e+04', or 'a … b (30–80 km/h)' for speed-scheduled rows."""
    values = [r[key] for r in rows if r.get(key) is not None]
    if not values:
        return "—"
    if not rows[0].get("scheduled"):
        return f"{values[0]:.4g}"
    speeds = [r["speed_kmh"] for r in rows]
    return f"{values[0]:.4g} … {values[-1]:.4g} ({min(speeds):g}–{max(speeds):g} km/h)"


def _report(rows, joints, loads, speeds, figures, path) -> None:
    lines = ["# Joint comparison", "",
             f"Gust 1000 N on the trailer for 0.2 s at {GUST_AT_S:g} s; verdicts from θ(t) after "
             f"{GUST_AT_S + 3:g} s (growth rate σ of the dominant mode). Equivalent c, k identified "
             f"through the FMU at {ID_SPEED_KMH:g} km/h, 0.1°, at the frequency of each load's "
             "critical mode; V_crit from the linear model with them. A joint whose c or k "
             f"changes by more than {SCHEDULE_RTOL:.0%} of |K(jω)| up to the highest speed is "
             "speed-scheduled: it is identified at every speed (the range is shown) and V_crit "
             "uses c(V), k(V) interpolated between the speeds.", ""]
    key_speeds = [v for v in (40, 60, 80) if float(v) in [float(s) for s in speeds]] or list(speeds)
    for j in joints:
        lines += [f"## {j.name}", "", "| load | c_eq [N m s/rad] | k_eq [N m/rad] | V_crit (map) | "
                  + " | ".join(f"{v:g} km/h" for v in key_speeds) + " |",
                  "|---|---|---|---|" + "---|" * len(key_speeds)]
        for load in loads:
            mine = [r for r in rows if r["design"] == j.name and r["load"] == load]
            r = mine[0]
            ceq, keq = (_value_range(mine, key) for key in ("c_eq_nms_per_rad", "k_eq_nm_per_rad"))
            vc = ("stable to 300 km/h" if r.get("kind") == "none" else
                  "—" if r.get("v_crit_kmh") is None else f"{r['v_crit_kmh']:.1f} km/h ({r['kind']})")
            if r.get("scheduled"):
                vc += ", with c(V), k(V)"
            lines.append(f"| {load} | {ceq} | {keq} | {vc} | "
                         + " | ".join(_cell(rows, j.name, load, v) for v in key_speeds) + " |")
        lines += ["", _agreement(rows, j.name, j.params), ""]
    lines += _coupled_section(joints, loads, key_speeds)
    lines += ["## Gust responses", ""]
    for load, fig in figures.items():
        lines += [f"### {load}", "", f"![{load}]({fig})", ""]
    lines += ["All numbers: `summary.csv`; traces: `traces/`; overlays: `overlay_<load>.csv`.", ""]
    atomic_write_text(path, "\n".join(lines))
