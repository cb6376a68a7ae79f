"""The files of a tuning: trials.csv, best.json (or closest.json), best_design.toml, tune.png."""
from __future__ import annotations

import csv
import io
import math
import tomllib
from pathlib import Path

import numpy as np

from ...master import Assignment, atomic_write_text, convert, json_text, load_model_info
from .search import Evaluator, Trial, metric_value
from .spec import METRICS

#: trials within this share of the best objective count for the spread ("how sure")
NEAR_BEST = 0.05


def _fmt(x):
    return "" if x is None else x


def trial_rows(ev: Evaluator) -> list[dict]:
    """One row per trial: parameters, each requirement's value per load, objective, feasible."""
    spec, rows = ev.spec, []
    for t in ev.trials:
        vals = t.record.get("values") or {}
        row = {"trial": t.number, "phase": t.phase, **t.values}
        for r in spec.requirements:
            for load in spec.loads:
                row[f"{r.key}[{load}]"] = metric_value(vals.get(load, {}), r.key)
        for load in spec.loads:
            row[f"{spec.objective_key}[{load}]"] = metric_value(vals.get(load, {}), spec.objective_key)
        row["objective"] = ev.objective(t.record)
        row["feasible"] = ev.feasible(t.record)
        row["misses"] = "; ".join(misses(ev, t))
        row |= {"status": t.record.get("status"), "error": t.record.get("error"),
                "wall_s": t.record.get("wall_s"), "key": t.key}
        rows.append(row)
    return rows


def misses(ev: Evaluator, t: Trial) -> list[str]:
    """The requirements trial ``t`` misses, each with its value and load."""
    if t.record.get("status") != "ok":
        return [f"failed: {t.record.get('error')}"]
    vals, out = t.record.get("values") or {}, []
    for r in ev.spec.requirements:
        for load in ev.spec.loads:
            v = metric_value(vals.get(load, {}), r.key)
            if r.margin(v) > 1e-6:
                shown = "no value" if v is None else f"{v:.4g}"
                out.append(f"{r.describe()} ({load}: {shown})")
    return out


def write_trials(rows: list[dict], path) -> None:
    cols = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _fmt(r.get(k)) if not (isinstance(r.get(k), float) and math.isinf(r[k]))
                    else "" for k in cols})
    atomic_write_text(path, buf.getvalue())


def spread(ev: Evaluator, best: Trial) -> dict:
    """The feasible trials within :data:`NEAR_BEST` of the best objective: count, ranges, and
    each parameter's measured effect (:mod:`.sensitivity`)."""
    b = ev.objective(best.record)
    near = [t for t in ev.trials if ev.feasible(t.record)
            and ev.objective(t.record) <= b + NEAR_BEST * abs(b)]
    probes = ev.sensitivity.as_dict() if ev.sensitivity else {}
    return {"trials": len(near), "within": NEAR_BEST,
            "ranges": {f.name: [min(t.values[f.name] for t in near),
                                max(t.values[f.name] for t in near)] for f in ev.spec.free},
            "influence": {f.name: None if probes.get(f.name, {}).get("objective_change") is None
                          else abs(probes[f.name]["objective_change"]) for f in ev.spec.free},
            "probes": probes}


def design_values(ev: Evaluator, best: Trial) -> dict:
    """The free values the tuned design gets: the best's, parameters without effect at their
    start values when that design was checked (:class:`.sensitivity.Sensitivity`)."""
    s = ev.sensitivity
    return dict(s.settled) if s is not None and s.settled is not None else dict(best.values)


def summary(ev: Evaluator, best: Trial, feasible: bool) -> dict:
    """best.json (or closest.json): parameters with units, requirements per load, objective."""
    spec = ev.spec
    vals = best.record.get("values") or {}
    obj = METRICS[spec.objective]
    return {
        "feasible": feasible, "trial": best.number, "phase": best.phase,
        "joint_fmu": spec.joint_fmu, "design": spec.design or None, "tune_file": spec.source,
        "design_values": design_values(ev, best) if feasible else None,
        "parameters": {f.name: {"value": best.values[f.name], "unit": f.unit,
                                "bounds": [f.low, f.high], "log": f.log, "start": f.start}
                       for f in spec.free},
        "fixed": list(spec.fixed),
        "objective": {"name": spec.objective, "at_kmh": spec.objective_at_kmh,
                      "unit": obj.unit, "value": ev.objective(best.record),
                      "per_load": {ld: metric_value(vals.get(ld, {}), spec.objective_key)
                                   for ld in spec.loads}},
        "requirements": [{"requirement": r.describe(), "metric": r.metric, "op": r.op,
                          "limit": r.limit, "unit": METRICS[r.metric].unit, "at_kmh": r.at_kmh,
                          "per_load": {ld: {"value": metric_value(vals.get(ld, {}), r.key),
                                            "met": r.margin(metric_value(vals.get(ld, {}), r.key))
                                            <= 1e-6} for ld in spec.loads}}
                         for r in spec.requirements],
        "misses": misses(ev, best),
        "spread": spread(ev, best) if feasible else None,
        "trials": len(ev.trials),
    }


def write_json(data: dict, path) -> None:
    atomic_write_text(path, json_text(data, indent=2) + "\n")


def write_design(ev: Evaluator, best: Trial, path) -> None:
    """The tuned design file: the start design with the best values put in."""
    from joint_model.design import design_from_dict, design_to_toml, design_with, load_design

    from ...bus.native_models import design_paths
    design = load_design(ev.spec.design)
    data = tomllib.loads(Path(ev.spec.design).read_text(encoding="utf-8"))
    paths = design_paths(design)
    info = load_model_info(ev.spec.joint_fmu)
    fixed = [p.split("=", 1) for p in ev.spec.fixed]
    values = {paths[n]: float(convert(Assignment("joint", n, v, "fixed"), info.variables[n]))
              for n, v in fixed}
    chosen = design_values(ev, best)
    values |= {paths[n]: float(v) for n, v in chosen.items()}
    tuned = design_with(data, values)
    tuned["description"] = _tuned_description(ev, best, chosen, data.get("description", ""))
    text = design_to_toml(tuned)
    design_from_dict(tomllib.loads(text), str(path))        # it must build
    atomic_write_text(path, text)


def _tuned_description(ev: Evaluator, best: Trial, chosen: dict, before: str) -> str:
    """What the tuning changed, then the start design's own words (which describe the start
    values, not these)."""
    def g(x):
        return "(none)" if x is None else f"{x:.6g}"
    changed = [f"{f.name} {g(f.start)} -> {g(chosen[f.name])} {f.unit}".rstrip()
               for f in ev.spec.free if f.start is None or chosen[f.name] != f.start]
    kept = [f.name for f in ev.spec.free if f.start is not None and chosen[f.name] == f.start]
    text = (f"Tuned by buscosim tune ({Path(ev.spec.source).name}, trial {best.number}): "
            + ("; ".join(changed) or "no value changed"))
    if kept:
        text += f"; kept at the start value (no effect on the objective): {', '.join(kept)}"
    return text + (f". Start design: {before.strip()}" if before.strip() else ".")


def influential(ev: Evaluator) -> str:
    """The free parameter whose move changed the objective most (the probes), else the one
    whose rank correlation with the first requirement is the largest."""
    from scipy.stats import spearmanr
    if ev.sensitivity is not None:
        measured = [p for p in ev.sensitivity.probes if p.objective_change is not None]
        if measured:
            return max(measured, key=lambda p: abs(p.objective_change)).name
    r0 = ev.spec.requirements[0]
    ok = [t for t in ev.trials if t.record.get("status") == "ok"]
    ys = [min((metric_value((t.record.get("values") or {}).get(ld, {}), r0.key) or math.nan)
              for ld in ev.spec.loads) for t in ok]
    best, score = ev.spec.free[0].name, -1.0
    for f in ev.spec.free:
        xs = [t.values[f.name] for t in ok]
        if len(set(xs)) > 2 and len(ok) > 2:
            rho = spearmanr(xs, ys, nan_policy="omit").statistic
            if np.isfinite(rho) and abs(rho) > score:
                best, score = f.name, abs(rho)
    return best
