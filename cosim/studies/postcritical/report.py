"""The result files of ``buscosim postcritical``: branches, safe gusts, Hopf point, diagram, report.

``branches.csv`` (design, load, speed_kmh, amplitude_deg, period_s, floquet_max, stable,
kick_gust_n), ``safe_gust.csv`` (design, load, speed_kmh, max_safe_gust_n; empty: no gust
up to the largest tried destabilizes), ``hopf.json``, ``bifurcation.png``, ``report.md`` and
a self-contained ``report.html``.
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from ...analysis.periodic import ESCAPE_RAD
from ...bus.scenario import GUST_FORCE_N as PAPER_GUST_N
from ...bus.plots import fit_legends, legend_outside, save_figure
from ..provenance import inputs_section, study_inputs, write_inputs
from ...master import atomic_write_text, json_text
from ..report_html import html_report
from .charts import bifurcation_chart

BRANCH_COLUMNS = ("design", "load", "speed_kmh", "amplitude_deg", "period_s", "floquet_max",
                  "stable", "kick_gust_n")
SAFE_COLUMNS = ("design", "load", "speed_kmh", "max_safe_gust_n")


def _csv(path: Path, columns, rows) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, columns, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if r.get(k) is None else r[k] for k in columns})
    atomic_write_text(path, buf.getvalue())


def branch_fit(hopf: dict, branches: list[dict]) -> dict:
    """Near V_crit: the side of the small cycles, the exponent of amplitude ∝ |V − V_crit|^β
    (log–log fit of the smallest cycle per speed within 3 km/h) and the speed where the fitted
    amplitude² reaches zero (the co-simulated bus's own Hopf point)."""
    vc = hopf.get("v_crit_kmh")
    if vc is None:
        return {}
    near = {}
    for b in branches:
        if 0 < abs(b["speed_kmh"] - vc) <= 3.0:
            v = b["speed_kmh"]
            near[v] = min(near.get(v, math.inf), b["amplitude_deg"])
    if len(near) < 2:
        return {"branch_side": "none" if not near else ("below" if min(near) < vc else "above")}
    v = np.array(sorted(near))
    a = np.array([near[x] for x in v])
    side = "below" if np.mean(v < vc) > 0.5 else "above"
    beta = float(np.polyfit(np.log(np.abs(v - vc)), np.log(a), 1)[0])
    slope, icpt = np.polyfit(v, a ** 2, 1)
    return {"branch_side": side, "amplitude_exponent": beta,
            "v_hopf_cosim_kmh": float(-icpt / slope) if slope else None}


def hopf_step_check(hopf: dict, results, half) -> dict | None:
    """The co-simulated Hopf point (amplitude² -> 0) from the checked speeds at 1 ms and at
    0.5 ms, their difference and Richardson's h -> 0 estimate (first order); None without."""
    speeds = {v for v, _ in half}
    fits = [branch_fit(hopf, _cycles_of([(v, r) for v, r in recs if v in speeds]))
            .get("v_hopf_cosim_kmh") for recs in (results, half)]
    if None in fits:
        return None
    at_h, at_half = fits
    return {"v_hopf_cosim_kmh": at_h, "v_hopf_cosim_half_kmh": at_half,
            "change_kmh": at_half - at_h, "extrapolated_kmh": 2 * at_half - at_h,
            "v_crit_kmh": hopf.get("v_crit_kmh")}


def _cycles_of(results) -> list[dict]:
    return [{"speed_kmh": v, "amplitude_deg": o["amplitude_deg"]} for v, rec in results
            if rec and rec.get("status") == "ok" for o in rec.get("orbits") or []]


def write_outputs(study, hopf: dict, results: list, out: Path, folds=(), checks=(),
                  half=()) -> dict:
    """Write every result file; return the summary (hopf.json's content)."""
    design, load = study.joint.name, study.load
    branches, safe, failed = [], [], []
    for v, rec in results:
        if rec is None or rec.get("status") != "ok":
            failed.append((v, (rec or {}).get("error", "not computed (interrupted?)")))
            continue
        for o in sorted(rec["orbits"], key=lambda o: o["amplitude_deg"]):
            branches.append({"design": design, "load": load, "speed_kmh": v,
                             "amplitude_deg": o["amplitude_deg"], "period_s": o["period_s"],
                             "floquet_max": o["floquet"], "stable": o["stable"],
                             "kick_gust_n": o["gust_n"]})
        safe.append({"design": design, "load": load, "speed_kmh": v,
                     "max_safe_gust_n": rec["max_safe_gust_n"],
                     "restores_state": rec["restores_state"]})
    _csv(out / "branches.csv", BRANCH_COLUMNS, branches)
    _csv(out / "safe_gust.csv", SAFE_COLUMNS, safe)
    fit = branch_fit(hopf, branches)
    fit["kind_cosim"] = {"below": "subcritical", "above": "supercritical"}.get(
        fit.get("branch_side"))
    summary = dict(hopf, design=design, load=load, tyre=study.tyre, mu=study.mu, **fit,
                   folds=[{"v_fold_kmh": f.get("v_fold_kmh"), "bracket_kmh": f["bracket_kmh"]}
                          for f in folds],
                   restores_state=all(x["restores_state"] for x in safe),
                   agrees_with_lyapunov=_agrees(hopf, fit), failed_speeds=failed,
                   escape_deg=math.degrees(ESCAPE_RAD),
                   step_check=[c.as_dict() for c in checks] or None,
                   step_check_hopf=hopf_step_check(hopf, results, half) if half else None)
    atomic_write_text(out / "hopf.json", json_text(summary, indent=1) + "\n")
    _plot(study, summary, branches, safe, out / "bifurcation.png", folds)
    inputs = study_inputs([study.joint], study.vehicle_fmu)
    write_inputs(inputs, out)
    atomic_write_text(out / "report.md", _report(study, summary, branches, safe) + "\n"
                      + "\n".join(inputs_section(inputs)) + "\n")
    html_report(out / "report.md", out / "report.html", charts={
        "bifurcation.png": [bifurcation_chart(study, summary, branches, safe)]})
    return summary


def _agrees(hopf: dict, fit: dict):
    """Subcritical ⇔ the small cycles lie where straight running is stable (below V_crit:
    the bus loses stability as the speed rises)."""
    side = fit.get("branch_side")
    if hopf.get("kind") not in ("subcritical", "supercritical") or side in (None, "none"):
        return None
    return (hopf["kind"] == "subcritical") == (side == "below")


def _plot(study, hopf, branches, safe, path: Path, folds=()) -> None:
    """The bifurcation diagram (left) and the safe gust (right) over speed; ``hopf``: the
    summary (the Routh–Hurwitz V_crit and the co-simulated bus's own Hopf point)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8), sharex=True)
    vc = hopf.get("v_crit_kmh")
    speeds = [x["speed_kmh"] for x in safe] or list(study.speeds_kmh)
    _branches(ax, branches, vc, folds)
    if vc is not None:                    # straight running (θ = 0): stable, then not
        ax.plot([min(speeds), vc], [0, 0], "-", color="k", lw=2,
                label="straight running, stable")
        ax.plot([vc, max(speeds)], [0, 0], "--", color="k", lw=2,
                label="straight running, unstable")
    for a_ in (ax, bx):
        if vc is not None:
            a_.axvline(vc, color="C3", lw=1, label=f"V_crit (Routh–Hurwitz) = {vc:.2f} km/h")
            a_.axvspan(vc, max(speeds), color="C3", alpha=0.06)
        a_.grid(alpha=0.3)
        a_.set_xlabel("speed V0 [km/h]")
    cosim_vc = hopf.get("v_hopf_cosim_kmh")       # where the fitted cycles reach zero
    if cosim_vc is not None and math.isfinite(cosim_vc):
        ax.plot([cosim_vc], [0.0], "D", color="C1", ms=7, zorder=5,
                label=f"Hopf point of the co-simulated bus (amplitude² fit), {cosim_vc:.2f} km/h")
    ax.set_ylim(bottom=-0.5)
    for stable, style, face, name in ((True, "-o", "C0", "stable cycle"),
                                      (False, "--o", "white", "unstable cycle")):
        if any(b["stable"] == stable for b in branches):    # only entries that are drawn
            ax.plot([], [], style, color="C0", mfc=face, label=name)
    ax.set_ylabel("cycle amplitude max|θ| [deg]")
    ax.set_title(f"{study.joint.name}, {study.load}, {study.tyre} tyres: limit cycles")
    legend_outside(ax, below=True, fontsize=8)
    _safe_gusts(bx, safe)
    # fixed margins, not tight_layout nor the tight box (each a drawing of its own, 0.1-0.4
    # s): the labels fit in them, and the figure grows by the legends below
    fig.subplots_adjust(left=0.06, right=0.98, top=0.93, bottom=0.1, wspace=0.2)
    fit_legends(fig)
    save_figure(fig, path, tight=False)
    plt.close(fig)


def _branches(ax, branches, vc, folds) -> None:
    """Cycles: the i-th smallest per speed is branch i; solid where stable, into the Hopf
    point and into the folds."""
    ranks: dict = {}
    for b in branches:
        ranks.setdefault(b["speed_kmh"], []).append(b)
    lines: dict = {}
    for v in sorted(ranks):
        for i, b in enumerate(ranks[v]):
            lines.setdefault(i, []).append(b)
    if vc is not None and lines.get(0):   # the smallest cycles are born at the Hopf point
        first = min(lines[0], key=lambda b: abs(b["speed_kmh"] - vc))
        if abs(first["speed_kmh"] - vc) <= 1.5:
            ax.plot([first["speed_kmh"], vc], [first["amplitude_deg"], 0.0],
                    "-" if first["stable"] else "--", color="C0")
    for pts in lines.values():
        for a, b in zip(pts, pts[1:]):
            ax.plot([a["speed_kmh"], b["speed_kmh"]], [a["amplitude_deg"], b["amplitude_deg"]],
                    "-" if a["stable"] and b["stable"] else "--", color="C0")
        for b in pts:
            ax.plot(b["speed_kmh"], b["amplitude_deg"], "o", color="C0",
                    mfc="C0" if b["stable"] else "white")
    for f in folds:                        # the pair of cycles that meets there
        amps = [o["amplitude_deg"] for o in f.get("orbits") or []]
        if f.get("v_fold_kmh") is None or not amps:
            continue
        vf, af = f["v_fold_kmh"], sum(amps) / len(amps)
        near = min(ranks, key=lambda v: abs(v - vf) if len(ranks[v]) >= 2 else math.inf)
        for b in ranks[near][:2]:
            ax.plot([b["speed_kmh"], vf], [b["amplitude_deg"], af],
                    "-" if b["stable"] else "--", color="C0")
        ax.plot(vf, af, "D", color="C1", ms=7, label=f"fold at {vf:.2f} km/h")


def _safe_gusts(bx, safe) -> None:
    pts = [(s["speed_kmh"], s["max_safe_gust_n"]) for s in safe if s["max_safe_gust_n"]]
    bx.set_yscale("log")
    if pts:
        bx.plot(*zip(*pts), "o-", color="C2", label="largest safe gust")
    bottom = min([PAPER_GUST_N / 2] + [g / 2 for _, g in pts])
    bx.set_ylim(bottom, max([PAPER_GUST_N * 10] + [g * 2 for _, g in pts]))
    zero = [s["speed_kmh"] for s in safe if s["max_safe_gust_n"] == 0.0]
    if zero:                              # a log axis has no 0: marked along the bottom
        bx.plot(zero, [bottom] * len(zero), "x", color="C3", clip_on=False,
                label="0: straight running unstable")
    bx.axhline(PAPER_GUST_N, color="grey", ls=":", label="the paper's gust, 1 kN")
    bx.set_ylabel("largest safe gust at the trailer (0.2 s) [N]")
    bx.set_title("safe-gust basin of straight running")
    legend_outside(bx, below=True, fontsize=8)


def _report(study, s: dict, branches, safe) -> str:
    from .words import report_lines
    return "\n".join(report_lines(study, s, branches, safe)) + "\n"
