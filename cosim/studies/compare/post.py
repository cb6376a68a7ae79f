"""The optional post-critical section of ``buscosim compare --postcritical``.

Per design × load: the Hopf kind from the first Lyapunov coefficient with the design's
equivalent c, k (linear tyres), and per requested speed the periodic orbits and the largest
safe gust of the co-simulated bus (:func:`cosim.studies.postcritical.study.speed_task`, tasks of the same engine,
resumable). Written to ``postcritical.csv`` and as a report section.
"""
from __future__ import annotations

import csv
import dataclasses
import io

from ...analysis.cases import identified_case
from ...analysis.lyapunov import hopf_point
from ...master import atomic_write_text, load_model_info
from ..taskpool import read_record, run_tasks
from ..postcritical import GRID, speed_task_for
from ..postcritical.words import safe_gust_reading
from ..report_html import md_cell
from ...bus.scenario import GUST_FORCE_N as PAPER_GUST_N

COLUMNS = ("design", "load", "speed_kmh", "v_crit_kmh", "kind", "lyapunov_1", "max_safe_gust_n",
           "cycles_deg", "cycles_stable", "status")


def run_section(study, rows, out, engine, progress=None) -> list[str]:
    """Compute the section's tasks; write postcritical.csv; return the report lines."""
    shas = {p: load_model_info(p).sha256 for p in {j.fmu for j in study.joints}
            | {study.vehicle_fmu}}
    hopf, tasks = {}, []
    for j in study.joints:
        for load in study.loads:
            r = next(x for x in rows if x["design"] == j.name and x["load"] == load)
            if r.get("c_eq_nms_per_rad") is not None:
                case = identified_case(load, r["c_eq_nms_per_rad"], r["k_eq_nm_per_rad"])
                hopf[(j.name, load)] = hopf_point(dataclasses.replace(
                    case, params=case.params.replace(tyre=study.tyre, mu=study.mu)))
            for v in study.speeds_kmh:
                tasks.append(((j.name, load, float(v)), speed_task_for(
                    j, study.vehicle_fmu, load, v, _tyre_params(study), GRID, shas)))
    run_tasks([t for _, t in tasks], out / "points", engine, progress)
    table = []
    for (name, load, v), task in tasks:
        rec = read_record(out / "points", task.key) or {"status": "failed"}
        hp = hopf.get((name, load))
        orbits = rec.get("orbits") or []
        table.append({"design": name, "load": load, "speed_kmh": v,
                      "v_crit_kmh": hp.v_crit_kmh if hp else None,
                      "kind": hp.kind if hp else "no Hopf point",
                      "lyapunov_1": hp.lyapunov_1 if hp else None,
                      "max_safe_gust_n": rec.get("max_safe_gust_n"),
                      "cycles_deg": ";".join(f"{o['amplitude_deg']:.4g}" for o in orbits),
                      "cycles_stable": ";".join(str(o["stable"]) for o in orbits),
                      "status": rec.get("status") if rec.get("status") == "ok"
                      else f"failed: {rec.get('error')}"})
    _write(table, out / "postcritical.csv")
    return _lines(study, table)


def _tyre_params(study) -> tuple:
    """The vehicle's tyre settings; the linear tyre's keep the keys of earlier results."""
    return (("vehicle.tyre=linear",) if study.tyre == "linear" else
            (f"vehicle.tyre={study.tyre}", f"vehicle.mu={study.mu!r}"))


def _write(table, path) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in table:
        w.writerow({k: "" if r[k] is None else r[k] for k in COLUMNS})
    atomic_write_text(path, buf.getvalue())


def _cell(r) -> str:
    """'safe gust 327 kN (×327 the paper's); unstable cycle ±24.5°' — each cycle with its
    stability, which decides what it means: an unstable one bounds the basin of straight
    running, a stable one is where the bus settles."""
    if not r["status"] == "ok":
        return "FAILED"
    g = r["max_safe_gust_n"]
    gust = ("safe gust: any < 1.5 MN" if g is None else "safe gust 0 (straight running "
            "unstable)" if g == 0 else f"safe gust {g / 1e3:.3g} kN (×{g / PAPER_GUST_N:.3g} "
            "the paper's)")
    amps = [a for a in r["cycles_deg"].split(";") if a]
    stable = r["cycles_stable"].split(";") if r["cycles_stable"] else []
    cycles = [f"{'stable' if st == 'True' else 'unstable'} cycle ±{float(a):.3g}°"
              for a, st in zip(amps, stable + [""] * len(amps))]
    return "; ".join([gust] + cycles)


def _lines(study, table) -> list[str]:
    speeds = [float(v) for v in study.speeds_kmh]
    lines = ["## Post-critical: Hopf kind, limit cycles and safe gust", "",
             "Per design and load: the first Lyapunov coefficient l1 at V_crit (nonlinear vehicle, "
             "the tyres below, the joint as its equivalent c, k; > 0 subcritical: unstable cycles "
             "below V_crit bound the basin of straight running). Per speed: the largest safe "
             "gust (0.2 s at the trailer) and the amplitudes of the co-simulated bus's limit "
             "cycles (shooting, `buscosim postcritical` for one design in depth).", "",
             f"Tyres: {study.tyre}" + (f" (μ = {study.mu:g})" if study.tyre != "linear" else "")
             + ". " + safe_gust_reading(), "",
             "| design | load | V_crit, kind (l1) | " + " | ".join(f"{v:g} km/h" for v in speeds)
             + " |", "|---|---|---|" + "---|" * len(speeds)]
    keys = sorted({(r["design"], r["load"]) for r in table}, key=lambda k: (
        [j.name for j in study.joints].index(k[0]), list(study.loads).index(k[1])))
    for name, load in keys:
        mine = {r["speed_kmh"]: r for r in table if r["design"] == name and r["load"] == load}
        r0 = next(iter(mine.values()))
        head = ("—" if r0["v_crit_kmh"] is None else
                f"{r0['v_crit_kmh']:.1f} km/h, {r0['kind']} ({r0['lyapunov_1']:.3g})")
        lines.append(f"| {name} | {load} | {head} | "
                     + " | ".join(md_cell(_cell(mine[v])) for v in speeds) + " |")
    return lines + ["", "All numbers: `postcritical.csv`.", ""]
