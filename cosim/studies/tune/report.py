"""The tuning's plot, its report in words and the check run of the best design (``compare``)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..compare.cases import CompareStudy
from ..case import Joint
from ..kernel import outcome
from .outputs import influential, misses, spread
from .search import Evaluator, Trial, metric_value, best_trial
from .spec import METRICS
from ..report_html import md_cell
from ...bus.metrics import GROWTH_RATE

CHECK_SPEEDS_KMH = (40.0, 60.0, 80.0)


def plot(ev: Evaluator, path) -> None:
    """Objective over the trials (feasible filled, running best) and the first requirement's
    values against the most influential free parameter, the limit drawn."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ...bus.plots import legend_outside, save_figure
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    _objective_panel(ax1, ev)
    legend_outside(ax1, below=True)
    _requirement_panel(ax2, ev)
    legend_outside(ax2, below=True)
    save_figure(fig, path)
    plt.close(fig)


def _objective_panel(ax1, ev: Evaluator) -> None:
    spec = ev.spec
    n = [t.number for t in ev.trials]
    obj = [ev.objective(t.record) for t in ev.trials]
    ok = [ev.feasible(t.record) for t in ev.trials]
    fin = [(x, y, f) for x, y, f in zip(n, obj, ok) if math.isfinite(y)]
    ax1.scatter([x for x, _, f in fin if f], [y for _, y, f in fin if f], c="#2e7d32",
                label="feasible")
    ax1.scatter([x for x, _, f in fin if not f], [y for _, y, f in fin if not f],
                facecolors="none", edgecolors="#c62828", label="misses a requirement")
    best, run = math.inf, []
    for y, f in zip(obj, ok):
        best = min(best, y) if f else best
        run.append(best if math.isfinite(best) else np.nan)
    ax1.step(n, run, where="post", color="k", lw=1, label="best feasible so far")
    best_t = best_trial(ev)
    if best_t is not None and ev.feasible(best_t.record):
        ax1.scatter([best_t.number], [ev.objective(best_t.record)], marker="*", s=180,
                    c="#fbc02d", edgecolors="k", zorder=3, label=f"best (trial {best_t.number})")
    obj_m = METRICS[spec.objective]
    ax1.set(xlabel="trial", ylabel=f"{spec.objective_key} [{obj_m.unit}] (largest over loads)",
            title="objective over the trials")


def _requirement_panel(ax2, ev: Evaluator) -> None:
    from matplotlib.ticker import NullFormatter
    spec = ev.spec
    r0 = spec.requirements[0]
    name = influential(ev)
    unit = next(f.unit for f in spec.free if f.name == name)
    for load in spec.loads:
        pts = [(t.values[name], metric_value((t.record.get("values") or {}).get(load, {}), r0.key))
               for t in ev.trials if t.record.get("status") == "ok"]
        pts = [(x, y) for x, y in pts if y is not None]
        ax2.scatter([x for x, _ in pts], [y for _, y in pts], s=14, label=load)
    ax2.axhline(r0.limit, color="k", ls="--", lw=1, label=f"required {r0.op} {r0.limit:g}")
    if next(f for f in spec.free if f.name == name).log and any(
            t.values[name] > 0 for t in ev.trials if t.record.get("status") == "ok"):
        ax2.set_xscale("log")
        ax2.xaxis.set_minor_formatter(NullFormatter())
    ax2.set(xlabel=f"{name} [{unit or '-'}]", ylabel=f"{r0.key} [{METRICS[r0.metric].unit}]",
            title=f"{r0.metric} against the most influential parameter")


def check_study(ev: Evaluator, best: Trial, workers, scheduler) -> CompareStudy:
    """``compare`` of the start design against the best at the loads and 40/60/80 km/h."""
    spec = ev.spec
    tuned = tuple(spec.fixed) + tuple(f"{k}={v!r}" for k, v in best.values.items())
    joints = (Joint("start", spec.joint_fmu, spec.joint_map, tuple(spec.fixed)),
              Joint("best", spec.joint_fmu, spec.joint_map, tuned))
    return CompareStudy(joints, spec.loads, CHECK_SPEEDS_KMH, spec.vehicle_fmu, spec.stop_s,
                        workers, scheduler=scheduler)


def _table(head, rows) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + \
        ["| " + " | ".join(md_cell(x) for x in r) + " |" for r in rows]


def _num(x, unit="") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return f"{x:.4g}" + (f" {unit}" if unit else "")


def report(ev: Evaluator, best: Trial | None, feasible: bool, check_rows, out: Path) -> list[str]:
    """The report's Markdown lines."""
    spec = ev.spec
    what = f"design file `{spec.design}`" if spec.design else f"joint FMU `{spec.joint_fmu}`"
    lines = [f"# Tuning of {what}", "",
             f"Tune file `{spec.source}`; {len(ev.trials)} trials of a budget of {spec.trials} "
             f"({ev.computed} computed in this run); loads: {', '.join(spec.loads)}.", "",
             "## What was required", ""]
    lines += [f"- {r.describe()} on every load" for r in spec.requirements]
    lines += [f"- minimize {spec.objective_key} ({METRICS[spec.objective].description}), its "
              "largest value over the loads", ""]
    lines += _free_table(ev, best)
    lines += _found(ev, best, feasible)
    if check_rows:
        lines += _check(check_rows)
    lines += ["", "## The trials", "", "![tuning](tune.png)", "",
              "Every trial is a row of `trials.csv`: parameters, each requirement's value per "
              "load, the objective, `feasible`, what it misses, its wall time."]
    return lines


def _free_table(ev: Evaluator, best: Trial | None) -> list[str]:
    rows = [[f"`{f.name}`", f.unit or "-", f"{f.low:.4g} … {f.high:.4g}" + (" (log)" if f.log
                                                                             else ""),
             _num(f.start), _num(best.values[f.name]) if best else "–"] for f in ev.spec.free]
    fixed = [f"`{p}`" for p in ev.spec.fixed]
    return ["## Free parameters", ""] + _table(["parameter", "unit", "bounds", "start",
                                                 "best"], rows) + \
        ["", f"Fixed: {', '.join(fixed)}." if fixed else "Nothing fixed.", ""]


def _found(ev: Evaluator, best: Trial | None, feasible: bool) -> list[str]:
    spec = ev.spec
    lines = ["## What was found", ""]
    if best is None:
        return lines + ["No trial ran to the end; see the error column of `trials.csv`.", ""]
    vals = best.record.get("values") or {}
    head = ["requirement"] + list(spec.loads)
    rows = [[r.describe()] + [_num(metric_value(vals.get(ld, {}), r.key)) for ld in spec.loads]
            for r in spec.requirements]
    rows.append([f"objective {spec.objective_key}"] +
                [_num(metric_value(vals.get(ld, {}), spec.objective_key)) for ld in spec.loads])
    if feasible:
        sp = spread(ev, best)
        lines += [f"Trial {best.number} ({best.phase}) meets every requirement on every load "
                  f"with {spec.objective_key} = {_num(ev.objective(best.record))} "
                  f"{METRICS[spec.objective].unit}.", ""]
        lines += _how_sure(ev, sp)
        active = [r.describe() for r in spec.requirements
                  if min(-r.margin(metric_value(vals.get(ld, {}), r.key)) for ld in spec.loads) < 0.01]
        if active:
            lines += [f"**At its limit:** {'; '.join(active)} holds with less than 1 % to "
                      "spare, as a least-objective design does. At a speed requirement's "
                      "exact value the bus is at its threshold (the check run's marginal "
                      "cases); require a margin (e.g. 5 km/h more) for a design that is "
                      "stable there.", ""]
    else:
        lines += ["**No trial meets every requirement in these bounds.** The closest, trial "
                  f"{best.number}, misses: " + "; ".join(misses(ev, best)) + ". Widen the "
                  "bounds, free another parameter or relax the requirement.", ""]
    return lines + _table(head, rows) + [""]


def _how_sure(ev: Evaluator, sp: dict) -> list[str]:
    """The spread of the near-best trials, then what the probes measured per parameter."""
    from .sensitivity import NO_EFFECT_RTOL
    probes = sp["probes"]
    none = [n for n, p in probes.items() if p["no_effect"]]
    ranges = "; ".join(f"`{n}` {lo:.4g} … {hi:.4g}" for n, (lo, hi) in sp["ranges"].items()
                       if n not in none)
    lines = [f"**How sure:** {sp['trials']} feasible trial(s) lie within {sp['within']:.0%} "
             "of the best objective" + (f"; their values span {ranges}. A narrow span of a "
                                        "parameter the objective depends on means its "
                                        "optimum is well placed; a wide one, that the "
                                        "objective is flat there." if ranges else ".")]
    moved = [f"`{n}` to {p['moved_to']:.4g}: {p['objective_change']:+.2%}"
             for n, p in probes.items() if p["objective_change"] is not None]
    if moved:
        lines += [f"Each parameter moved alone from the best (to its start value, or its "
                  f"farther bound) changes the objective by: {'; '.join(moved)}."]
    if none:
        kept = ev.sensitivity is not None and ev.sensitivity.settled is not None
        lines += [f"**No effect:** {', '.join(f'`{n}`' for n in none)} — moving it changes the "
                  f"objective by less than {NO_EFFECT_RTOL:.1%}: the requirements' motions do "
                  "not reach it (e.g. a relief valve that never opens), so the search's value "
                  "means nothing" + ("; the tuned design keeps its start value (checked: "
                                     "feasible, the same objective)." if kept else ".")]
    return lines + [""]


def _check(rows) -> list[str]:
    lines = ["## Check run: start against best (`compare`)", "",
             "Gust co-simulations of the start design and the best, as `buscosim compare` runs "
             "them (folder `check/`, its `report.md` has the traces):", ""]
    body = [[r["design"], r["load"], f"{r['speed_kmh']:g}", _num(r.get("c_eq_nms_per_rad")),
             _num(r.get("v_crit_kmh")), outcome(r) + (" (marginal)" if r.get("marginal") else ""),
             _num(r.get(GROWTH_RATE.name)),
             _num(r.get("peak_theta_deg"))] for r in rows]
    return lines + _table(["design", "load", "km/h", "c_eq [N m s/rad]", "V_crit [km/h]",
                           "verdict", "σ [1/s]", "peak θ [°]"], body) + [""]
