"""``buscosim tune``: the valve settings that meet stability requirements with the least objective.

A tune file (:mod:`.spec`) names a joint FMU or a design file, the free parameters with their
bounds, the requirements on every load and the objective. The search (:mod:`.search`) asks for
trials in batches; each is a task of the sweep engine (:mod:`.trial`), so a run resumes and
can use a Dask cluster. The outputs (:mod:`.outputs`, :mod:`.report`): ``trials.csv``,
``best.json`` (``closest.json`` when no trial is feasible), ``best_design.toml`` for a design
file, ``tune.png``, ``report.md``/``.html``, ``inputs.json`` and the check run ``check/``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ...master import atomic_write_text, ensure_dir
from ..case import Joint
from ..taskpool import Engine, Pool
from ..provenance import inputs_section, study_inputs, write_inputs
from ..report_html import html_report
from .outputs import summary, trial_rows, write_design, write_json, write_trials
from .report import check_study, plot, report
from .search import Evaluator, Trial, best_trial, search
from .sensitivity import probe
from .spec import TuneSpec, load_tune

__all__ = ["TuneResult", "load_tune", "run_tune"]


@dataclass(frozen=True)
class TuneResult:
    """What a tuning found: the best (or closest) trial, whether it is feasible, counts."""

    best: Trial | None
    feasible: bool
    trials: int
    computed: int
    misses: tuple = ()
    kept: dict = None          # free parameters without effect, kept at their start: value


def run_tune(spec: TuneSpec, out_dir, engine: Engine = Engine(), progress=None,
             check: bool = True) -> TuneResult:
    """Search, then write every output; the outputs are written also after Ctrl-C (then of
    the trials finished so far, without the check run)."""
    from dataclasses import replace

    from ...master import needs_fresh_process
    out = ensure_dir(out_dir)
    if needs_fresh_process([spec.joint_fmu, spec.vehicle_fmu]):   # PythonFMU: a process each
        engine = replace(engine, isolate=True)
    write_inputs(study_inputs([Joint("start", spec.joint_fmu, spec.joint_map, spec.fixed)],
                              spec.vehicle_fmu), out)
    workers = engine.workers or _cores()
    with Pool(engine) as pool:
        ev = Evaluator(spec, out / "points", pool, engine, progress)
        try:
            search(ev, workers)
            best = best_trial(ev)
            if best is not None and ev.feasible(best.record):
                ev.sensitivity = probe(ev, best)
        finally:
            result = _write(ev, out, check_rows=None)
    if check and result.feasible:
        from ..compare import run_compare
        rows = run_compare(check_study(ev, result.best, engine.workers, engine.scheduler),
                           out / "check", fresh=engine.fresh)
        result = _write(ev, out, check_rows=rows)
    return result


def _cores() -> int:
    import os
    return os.cpu_count() or 1


def _write(ev: Evaluator, out: Path, check_rows) -> TuneResult:
    best = best_trial(ev)
    feasible = best is not None and ev.feasible(best.record)
    write_trials(trial_rows(ev), out / "trials.csv")
    (out / ("closest.json" if feasible else "best.json")).unlink(missing_ok=True)
    if best is not None:
        write_json(summary(ev, best, feasible), out / ("best.json" if feasible else "closest.json"))
        plot(ev, out / "tune.png")
    if feasible and ev.spec.design:
        write_design(ev, best, out / "best_design.toml")
    elif feasible is False:
        (out / "best_design.toml").unlink(missing_ok=True)
    lines = report(ev, best, feasible, check_rows, out)
    inputs = study_inputs([Joint("start", ev.spec.joint_fmu, ev.spec.joint_map, ev.spec.fixed)],
                          ev.spec.vehicle_fmu)
    atomic_write_text(out / "report.md", "\n".join(lines + [""] + inputs_section(inputs)) + "\n")
    html_report(out / "report.md", out / "report.html", title="Tuning")
    from .outputs import misses
    settled = ev.sensitivity.settled if ev.sensitivity is not None else None
    kept = {n: v for n, v in (settled or {}).items() if best and v != best.values[n]}
    return TuneResult(best, feasible, len(ev.trials), ev.computed,
                      tuple(misses(ev, best)) if best and not feasible else (), kept)
