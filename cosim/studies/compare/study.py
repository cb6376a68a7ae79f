"""Comparison of joint FMUs (valve designs, suppliers) over loads and speeds.

Per design × load: the equivalent (c, k) at the critical-mode frequency and the
critical speed of the map with them. Per design × load × speed: a gust
co-simulation with peak |θ|, verdict (growth rate or settling time), peak joint
torque and dissipated energy. The cases are tasks of the sweep engine
(:mod:`.tasks`, :mod:`cosim.studies.taskpool`): ``jobs`` local workers, each finished
case kept in ``points/`` (a rerun resumes); a failing case is reported in the table and
does not stop the others.
"""
from __future__ import annotations

import csv
import dataclasses
import io
from pathlib import Path

from ...analysis.cases import build_case
from ...bus.conventions import joint_problem
from ...analysis.linearize import critical_mode_frequency
from ...master import atomic_write_text, ensure_dir, load_model_info, needs_fresh_process
from .cases import CompareStudy
from ..case import Case, Fmu
from ..kernel import ID_SPEED_KMH, file_label, map_rows, outcome
from ..aside import Aside, load_at_first, loaded
from .report import coupled_section, growth_plot, overlays, report, step_check_lines
from ..provenance import inputs_section, relative, study_inputs, torque_warnings, write_inputs
from ..taskpool import Engine, Task, read_record, run_tasks, task_key
from ..report_html import html_report, md_text
from .charts import growth_chart, overlay_charts
from .refs import judge_refs, overlay_series, report_lines
from ...bus.metrics import (C_EQ, ENERGY, FREQUENCY, GROWTH_RATE, K_EQ, PEAK_THETA,
                           PEAK_TORQUE, SETTLING, V_CRIT, current_names)


def compare_tasks(study: CompareStudy, traces: Path) -> tuple[list, list]:
    """The identification tasks (one per joint) and gust tasks (joint × load × speed).

    On a cluster (``study.scheduler``) a gust task names its trace (``trace_name``, relative
    to the study's folder) and sends it back through Dask; locally it writes ``trace``."""
    f_crit = {load: critical_mode_frequency(build_case(load, 0, 0), ID_SPEED_KMH)
              for load in study.loads}
    per_speed = [[load, float(v), critical_mode_frequency(build_case(load, 0, 0), float(v))]
                 for load in study.loads for v in study.speeds_kmh]
    shas = {p: load_model_info(p).sha256 for p in {j.fmu for j in study.joints}
            | {study.vehicle_fmu}}
    ids, gusts = [], []
    vehicle = Fmu(study.vehicle_fmu, shas[study.vehicle_fmu])
    for j in study.joints:
        joint = dataclasses.replace(j, sha256=shas[j.fmu])
        ident = {"joint": shas[j.fmu], "joint_map": j.joint_map, "params": list(j.params)}
        loads_f = [[load, f_crit[load]] for load in study.loads]
        ids.append(Task(task_key(dict(ident, analysis="compare-identify", loads_f=loads_f,
                                      per_speed=per_speed)),
                        Case("compare-identify", joint, vehicle,
                             {"loads_f": loads_f, "per_speed": per_speed})))
        for load in study.loads:
            for v in study.speeds_kmh:
                trace = traces / f"{file_label(j.name)}_{load}_{float(v):g}.csv"
                # on a cluster the trace comes back with the result: named, not a path
                case = Case("compare-gust", joint, vehicle, {
                    "load": load, "speed_kmh": float(v), "stop_s": study.stop_s,
                    "decimation": study.decimation, "step_check": study.step_check,
                    **({"trace_name": f"traces/{trace.name}"} if study.scheduler else {})},
                    trace=None if study.scheduler else str(trace))
                key = task_key(dict(ident, analysis=case.analysis, load=load,
                                    speed_kmh=float(v), vehicle=shas[study.vehicle_fmu],
                                    stop_s=study.stop_s, trace=trace.name,
                                    **({"decimation": study.decimation}
                                       if study.decimation != 1 else {}),
                                    **({"step_check": True} if study.step_check else {})))
                gusts.append(Task(key, case))
    return ids, gusts


def run_compare(study: CompareStudy, out_dir, progress=None, fresh: bool = False,
                counts: dict | None = None) -> list[dict]:
    """Run every case of ``study`` not done before; write summary.csv, plots and the report.

    The cases are tasks of the sweep engine (:mod:`cosim.studies.taskpool`) on ``study.jobs`` local
    workers; each finished case is a file in ``out_dir/points``, so running the same
    comparison again computes only what is missing (``fresh``: everything).
    ``progress(done, total, failed)`` is called after each computed case; ``counts`` (a dict), if
    given, receives the engine's counts (points, skipped, computed, failed).
    """
    out = ensure_dir(out_dir)
    inputs = study_inputs(study.joints, study.vehicle_fmu)
    write_inputs(inputs, out)
    traces = ensure_dir(out / "traces")
    id_tasks, gust_tasks = compare_tasks(study, traces.resolve())
    isolate = needs_fresh_process([j.fmu for j in study.joints] + [study.vehicle_fmu])
    engine = Engine(workers=study.jobs, scheduler=study.scheduler, isolate=isolate, fresh=fresh,
                    sandbox=study.sandbox)
    with Aside() as aside:      # beside the cases and the report: the coupled linearization
        # needs no case (0.9 s of CPU for six designs): it runs while the cases do
        aside.compute(lambda: coupled_section(study.joints, study.loads, study.speeds_kmh),
                      "the coupled linearization")
        done = run_tasks(id_tasks + gust_tasks, out / "points", engine,
                         load_at_first(progress, "markdown"))
        loaded()
        if counts is not None:
            counts.update(done)
        ids = [_record(out, t) for t in id_tasks]
        gust_records = [_record(out, t) for t in gust_tasks]
        rows = _rows(study, out, ids, gust_records,
                     {j["path"]: j["sha256"] for j in inputs["joints"]})
        _write_summary(rows, out / "summary.csv")
        _write_report(study, rows, ids, out, aside)
        judged = judge_refs(study.refs, rows, out)
        extra = report_lines(judged) + sandbox_lines(ids + gust_records)
        if study.postcritical:
            from .post import run_section
            extra += run_section(study, rows, out, engine, progress)
        _finish_report(out / "report.md", extra, rows, study.decimation, inputs)
        charts = overlay_charts(rows, study.loads, study.speeds_kmh, overlay_series(judged))
        charts["growth_rate.png"] = [growth_chart(rows, study.joints, study.loads)]
    html_report(out / "report.md", out / "report.html", charts=charts)   # the PNGs in it
    return rows


def _write_report(study, rows, ids, out: Path, aside) -> None:
    """report.md's tables and figures (the PNGs drawn ``aside``), the coupled section's."""
    figures = overlays(rows, study.loads, study.speeds_kmh, out, aside.draw)
    figures["_growth"] = growth_plot(rows, study.joints, study.loads, out, aside.draw)
    report(rows, study.joints, study.loads, study.speeds_kmh, figures, out / "report.md",
           ids, aside.result("the coupled linearization"))


def _rows(study: CompareStudy, out: Path, ids: list, gusts: list, shas: dict) -> list[dict]:
    """One row per joint × load × speed: the map's c, k, V_crit and the gust case's metrics
    (``gusts``: the records in joint, load, speed order)."""
    gusts, rows = iter(gusts), []
    for j, ident in zip(study.joints, ids):
        check = _joint_check(j, ident, study.loads[0])
        for load in study.loads:
            by_speed = map_rows(ident, load, study.speeds_kmh)
            for v in study.speeds_kmh:
                g = next(gusts)
                row = dict(by_speed[float(v)], design=j.name, load=load, speed_kmh=float(v),
                           fmu=j.fmu, fmu_sha256=shas[j.fmu], joint_map=j.joint_map,
                           params=" ".join(j.params), joint_check=check)
                if g.get("status") != "ok":
                    row.update(status="error", error=g.get("error"))
                else:
                    row.update({k2: g.get(k2) for k2 in _GUST_KEYS}, status=g["run_status"])
                    row["_trace"] = (g["time_s"], g["theta_deg"])
                    row["_torque"] = g.get("torque_nm")
                    if row.get("csv"):
                        row["csv"] = relative(row["csv"], out)
                rows.append(row)
    return rows


def _joint_check(joint, ident, load: str) -> str:
    """The convention warning of a joint (its first load's identification), '' if none."""
    if ident.get("status") != "ok":
        return ""
    c, k, _ = ident["id"][load]
    found = joint_problem(joint.name, c, k, joint.joint_map, f"--joint-map-for {joint.name}")
    return found.text if found and found.warning else ""


def _finish_report(path: Path, extra: list, rows: list, decimation: int, inputs: dict) -> None:
    """The report's last parts: a joint that resists nothing (or drives) said first, before
    any map from it; the post-critical section (``extra``); the traces' resolution; inputs."""
    title, rest = path.read_text().split("\n", 1)
    found = torque_warnings(rows)
    warned = "".join(f"\n**Check the joint map:** {md_text(w.text)}\n" for w in found if w.warning)
    warned += step_check_lines(rows)
    noted = "".join(f"Note: {md_text(w.text)}\n\n" for w in found if not w.warning)
    every = "every step" if decimation == 1 else f"every {decimation}th step and the last"
    atomic_write_text(path, title + "\n" + warned + rest + "\n"
                      + "".join(line + "\n" for line in extra) + ("\n" + noted if noted else "")
                      + f"\nThe gust runs step 1 ms; the verdicts and metrics are judged on "
                        f"every step, the trace files hold {every} (--decimation).\n\n"
                      + "\n".join(inputs_section(inputs)) + "\n")


def sandbox_lines(records) -> list[str]:
    """The report's *Sandbox* section: what the sandbox refused the cases' FMUs, each kind
    of attempt once with the number of cases (none: no section)."""
    import re
    seen: dict = {}
    for rec in records:           # an attempt once per case, however often a case made it
        for text in dict.fromkeys(re.sub(r" \(\d+ times\)", "", t)
                                  for t in rec.get("sandbox_notices") or ()):
            seen[text] = seen.get(text, 0) + 1
    if not seen:
        return []
    return ["", "## Sandbox", "", "The cases' processes were confined (README: Faults); "
            "what they tried and were refused:", ""] + \
        [f"- {md_text(text)} ({n} case{'s' if n > 1 else ''})" for text, n in seen.items()]


def _record(out: Path, task: Task) -> dict:
    """A case's record, an earlier version's names read as today's (a resumed study)."""
    rec = read_record(out / "points", task.key)
    return current_names(rec) if rec else {"status": "failed",
                                           "error": "no result (interrupted?)"}


_GUST_KEYS = ("error", "failed_at_s", PEAK_THETA.name, "verdict", "mode", "marginal",
              GROWTH_RATE.name, "verdict_reason", "modes", "run_warning",
              FREQUENCY.name, SETTLING.name, PEAK_TORQUE.name, ENERGY.name, "csv",
              "step_check", "step_fine", "sigma_half_step_per_s", "sigma_extrapolated_per_s")


COLUMNS = ("design", "fmu", "fmu_sha256", "joint_map", "params", "load", "speed_kmh",
           C_EQ.name, K_EQ.name, "f_eq_hz",
           "scheduled", V_CRIT.name, "kind", "verdict", "mode", "marginal", "status",
           "failed_at_s",
           PEAK_THETA.name, GROWTH_RATE.name, FREQUENCY.name, SETTLING.name,
           PEAK_TORQUE.name, ENERGY.name, "joint_check", "run_warning", "step_check", "step_fine",
           "sigma_half_step_per_s", "sigma_extrapolated_per_s", "error", "id_error", "csv")


def _write_summary(rows, path) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        # one vocabulary with buscosim run and sweeps: verdict = the word, mode, marginal
        r = dict(r, verdict=outcome(r))
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    atomic_write_text(path, buf.getvalue())


