"""Sweeps: every point of a sweep file on local forked workers or a Dask cluster by address.

FMUs travel to the workers by content (scattered once, written to a sha256-named file in the
worker's temp folder), so workers need no shared filesystem. Each finished point is one
atomic file ``DIR/points/<key>.json`` (the key hashes the point, the FMUs' contents, the
analysis and the version): a rerun skips every valid point file and computes the rest.
``results.csv`` / ``results.json`` and a plot are rewritten from the point files at the end,
also after an interrupt. A point that fails, whose worker dies (a crashing FMU), or that runs
past ``point_timeout`` (then each point runs in a child process on its worker) is recorded
``failed`` with the reason; the others go on. The engine is :mod:`cosim.studies.taskpool`.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ...master import ensure_dir, needs_fresh_process
from ..case import Case, Fmu, Joint
from ..taskpool import Engine, Task, run_tasks
from .file import SweepSpec, point_key, sha256_of
from .results import write_results

__all__ = ["Engine", "run_sweep", "sweep_tasks"]


def sweep_tasks(spec: SweepSpec) -> list[Task]:
    """The tasks of a sweep: one per point, keyed by :func:`.file.point_key`."""
    shas = {p: sha256_of(p) for p in {pt["joint"] for pt in spec.points}}
    if spec.analysis == "gust":
        shas[spec.vehicle_fmu] = sha256_of(spec.vehicle_fmu)
    tasks = []
    ship = spec.analysis != "noop"           # a no-op point needs no FMU on the worker
    for point in spec.points:
        joint = Joint(Path(point["joint"]).stem, point["joint"], spec.joint_map,
                      sha256=shas.get(point["joint"]) if ship else None)
        vehicle = Fmu(spec.vehicle_fmu, shas.get(spec.vehicle_fmu) if ship else None)
        case = Case(spec.analysis, joint, vehicle, {"options": spec.options, "point": point})
        tasks.append(Task(point_key(spec, point, shas), case))
    return tasks


def run_sweep(spec: SweepSpec, out_dir, engine: Engine = Engine(), progress=None) -> dict:
    """Run every point not yet in ``out_dir/points``; return counts (done, skipped, failed,
    flagged: points whose joint fails the convention check)."""
    out = ensure_dir(out_dir)
    tasks = sweep_tasks(spec)
    fmus = {p for t in tasks for p in t.fmus}
    if fmus and needs_fresh_process(sorted(fmus)):    # e.g. PythonFMU FMUs: a process each
        engine = replace(engine, isolate=True)
    counts = None
    try:
        counts = run_tasks(tasks, out / "points", engine, progress)
    finally:                     # also after Ctrl-C: the results of every finished point
        rows = write_results(spec, Path(out))
    # a point whose joint fails the convention check ran, but its numbers are of a joint
    # the other way round: counted beside the failed ones
    counts["flagged"] = sum(1 for r in rows if r.get("joint_check"))
    return counts
