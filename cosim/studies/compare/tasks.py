"""The tasks of a joint comparison, run by the sweep engine (:mod:`cosim.studies.taskpool`).

Two kinds, each a :class:`~cosim.studies.case.Case` in and a JSON result out (a task's
result is one point file, so a rerun of ``buscosim compare`` skips every finished case):

- ``compare-identify``: per joint, the equivalent (c, k, f) at the critical-mode frequency
  of each load, an amplitude sweep and, for a speed-scheduled valve, (c, k) per speed;
- ``compare-gust``: per joint × load × speed, a gust co-simulation with its metrics and
  its trace CSV.
"""
from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path

from ...bus.run import run_bus
from ...bus.scenario import GUST_AT_S
from ...bus.system import RunOptions
from ..kernel import gust_metrics, half_step_check, identify_joint, map_critical
from ..taskpool import pack_file
from ...bus.metrics import GROWTH_RATE


def identify_task(case) -> dict:
    """Equivalent (c, k, f) of one joint (see :func:`identify_joint`) and the map's critical
    speed with them per load (``critical``: computed here, beside the gust cases)."""
    out = identify_joint(case.joint.spec, case.inputs["loads_f"], case.inputs["per_speed"])
    loads = [load for load, _ in case.inputs["loads_f"]]
    speeds = [v for load, v, _ in case.inputs["per_speed"] if load == loads[0]]
    out["critical"] = {"speeds_kmh": speeds,
                       **{load: list(map_critical(out, load, speeds)) for load in loads}}
    return out


def gust_task(case) -> dict:
    """Gust co-simulation of one joint × load × speed: metrics, a decimated θ(t), its trace.

    The case is recorded at every step and judged on that full-rate trace (the verdict, the
    peaks, the step check: the same numbers as ``buscosim run``); the trace CSV holds every
    ``decimation``-th step and the last, as the study asks."""
    given, spec = case.inputs, case.joint.spec
    load, v_kmh = given["load"], given["speed_kmh"]
    opts = RunOptions(joint_fmu=spec.fmu, vehicle_fmu=case.vehicle.path,
                      joint_map=spec.joint_map, load=load, speed_mps=v_kmh / 3.6,
                      stop_s=given["stop_s"], gust_at_s=GUST_AT_S, params=spec.run_params())
    remote = case.trace is None            # on a cluster: the trace goes back through Dask
    tmp = tempfile.mkdtemp(prefix="buscosim_trace_") if remote else None
    path = Path(tmp) / Path(given["trace_name"]).name if remote else Path(case.trace)
    try:
        outcome = run_bus(opts)
        out = gust_metrics(outcome.result, outcome.data())
        if given.get("step_check"):
            out.update(_step_check(opts, out))
        _write_every(outcome, path, given.get("decimation", 1))
        if remote:
            name = given["trace_name"]
            out.update(csv=name, files=[], files_out={
                name: pack_file(path), str(Path(name).with_suffix(".json")):
                pack_file(path.with_suffix(".json"))})
        else:
            out.update(csv=str(path), files=[str(path)])
        return out
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _write_every(outcome, path: Path, every: int) -> None:
    """Write the full-rate ``outcome``'s CSV + sidecar with every ``every``-th row and the last
    (the rows a run at ``--decimation every`` records)."""
    outcome.table = dataclasses.replace(
        outcome.table, columns=outcome.data().every(max(1, every)),
        extra={**outcome.table.extra, "trace_decimation": every})
    outcome.write(path)


def _step_check(opts, at_h: dict) -> dict:
    check = half_step_check(opts, at_h)
    return {"step_check": check.sentence(), "step_fine": check.fine,
            "sigma_half_step_per_s": check.at_half.get(GROWTH_RATE.name),
            "sigma_extrapolated_per_s": check.extrapolated.get(GROWTH_RATE.name)}
