"""The tasks of a joint comparison, run by the sweep engine (:mod:`cosim.studies.taskpool`).

Two kinds, each a JSON payload in and a JSON result out (a task's result is one point
file, so a rerun of ``buscosim compare`` skips every finished case):

- ``compare-identify``: per joint, the equivalent (c, k, f) at the critical-mode frequency
  of each load, an amplitude sweep and, for a speed-scheduled valve, (c, k) per speed;
- ``compare-gust``: per joint × load × speed, a gust co-simulation with its metrics and
  its trace CSV.
"""
from __future__ import annotations

import dataclasses
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ...analysis.identify import identify
from ...analysis.linearize import back_to_trim, settle
from ...analysis.verdict import verdict
from ...bus.interface import JOINT, JOINT_TORQUE, VEHICLE_THETA
from ...bus.jointdrive import JointSpec
from ...bus.run import run_bus
from ...bus.scenario import verdict_start_s
from ...bus.system import RunOptions
from ...master import warnings_in
from .cases import GUST_AT_S, ID_SPEED_KMH, SCHEDULE_RTOL, SWEEP_AMPS_DEG
from ..taskpool import pack_file
from ...bus.metrics import GROWTH_RATE


def joint_payload(joint) -> dict:
    """A :class:`.cases.Joint` as JSON."""
    return {"name": joint.name, "fmu": joint.fmu, "joint_map": joint.joint_map,
            "params": list(joint.params)}


def _spec(j: dict) -> JointSpec:
    return JointSpec(j["fmu"], j["joint_map"], tuple(j["params"]), f"--param {j['name']}")


def _identify_at(drv, speed_kmh: float, experiments: list) -> list:
    """Trim once at ``speed_kmh``; identify (c, k, f) for each (f [Hz], amplitude [deg])."""
    u = speed_kmh / 3.6
    settle(drv, u)
    drv.save_trim()
    out = []
    for f, amp_deg in experiments:
        r = identify(drv, f, math.radians(amp_deg), speed_mps=u)
        out.append([r.c_nms_per_rad, r.k_nm_per_rad, f])
        back_to_trim(drv, u)
    return out


def identify_task(payload: dict) -> dict:
    """Equivalent (c, k, f) of one joint; see :func:`identify_joint`."""
    return identify_joint(_spec(payload["joint"]), payload["loads_f"], payload["per_speed"])


def identify_joint(spec: JointSpec, loads_f: list, per_speed: list,
                   amps_deg=SWEEP_AMPS_DEG) -> dict:
    """``{"id": {load: [c, k, f]}, "amplitude": [[amp_deg, c, k]], "scheduled": …}``.

    ``loads_f``: ``[[load, f_hz]]``, identified at ID_SPEED_KMH; ``per_speed``:
    ``[[load, v_kmh, f_hz]]``; ``amps_deg``: the amplitude sweep's amplitudes beyond 0.1°
    (none: ``()``). If the joint's c or k changes by more than SCHEDULE_RTOL
    between ID_SPEED_KMH and the highest speed (a speed-scheduled valve), ``scheduled`` is
    ``[[load, v_kmh, c, k, f]]`` at every speed, else None.
    """
    with spec.driver() as drv:
        f0 = loads_f[0][1]        # the amplitude sweep runs at the first load's frequency
        rows = _identify_at(drv, ID_SPEED_KMH, [(f, 0.1) for _, f in loads_f]
                            + [(f0, a) for a in amps_deg])
        rows, sweep = rows[:len(loads_f)], rows[len(loads_f):]
        out = {"id": {load: r for (load, _), r in zip(loads_f, rows)}, "scheduled": None,
               "amplitude": [[0.1] + rows[0][:2]]
               + [[a, c, k] for a, (c, k, _) in zip(amps_deg, sweep)]}
        if "speed_mps" not in drv.ports or not per_speed:
            return out
        v_top = max(v for _, v, _ in per_speed)
        c0, k0, _ = rows[0]
        (c1, k1, _), = _identify_at(drv, v_top, [(f0, 0.1)])
        scale = max(abs(c0) * 2 * math.pi * f0, abs(k0), 1e-9)   # |K(jω)|
        if max(abs(c1 - c0) * 2 * math.pi * f0, abs(k1 - k0)) <= SCHEDULE_RTOL * scale:
            return out
        sched = []
        for v in sorted({v for _, v, _ in per_speed}):
            keys = [(load, f) for load, vv, f in per_speed if vv == v]
            for (load, _), r in zip(keys, _identify_at(drv, v, [(f, 0.1) for _, f in keys])):
                sched.append([load, v, *r])
        out["scheduled"] = sched
    return out


def gust_task(payload: dict) -> dict:
    """Gust co-simulation of one joint × load × speed: metrics, a decimated θ(t), its trace.

    The case is recorded at every step and judged on that full-rate trace (the verdict, the
    peaks, the step check: the same numbers as ``buscosim run``); the trace CSV holds every
    ``decimation``-th step and the last, as the study asks."""
    j, load, v_kmh = payload["joint"], payload["load"], payload["speed_kmh"]
    spec = _spec(j)
    opts = RunOptions(joint_fmu=j["fmu"], vehicle_fmu=payload["vehicle_fmu"],
                      joint_map=j["joint_map"], load=load, speed_mps=v_kmh / 3.6,
                      stop_s=payload["stop_s"], gust_at_s=GUST_AT_S, params=spec.run_params())
    remote = "trace" not in payload        # on a cluster: the trace goes back through Dask
    tmp = tempfile.mkdtemp(prefix="buscosim_trace_") if remote else None
    path = Path(tmp) / Path(payload["trace_name"]).name if remote else Path(payload["trace"])
    try:
        outcome = run_bus(opts)
        out = gust_metrics(outcome.result, outcome.data())
        if payload.get("step_check"):
            out.update(_step_check(opts, out))
        _write_every(outcome, path, payload.get("decimation", 1))
        if remote:
            name = payload["trace_name"]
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


def half_step_check(opts, at_h: dict):
    """The gust case of ``opts`` again at h/2 (full rate, no trace; in a fresh process for an
    FMU that allows one instance per process): its
    :class:`~cosim.analysis.step_check.StepCheck` against the metrics ``at_h``."""
    from ...analysis.step_check import NUMBERS, StepCheck, coupling_order, half_step, judged_at
    half, word = judged_at(half_step(opts))
    return StepCheck(opts.step_s, coupling_order(opts.algorithm, opts.extrapolate),
                     {k: at_h.get(k) for k in NUMBERS}, {k: half.get(k) for k in NUMBERS},
                     _word(at_h), word)


def _word(metrics: dict) -> str:
    """The verdict word of a case's metrics, as ``buscosim run`` says it."""
    from .cases import outcome
    return outcome(dict(metrics, status=metrics.get("run_status")))


def _step_check(opts, at_h: dict) -> dict:
    check = half_step_check(opts, at_h)
    return {"step_check": check.sentence(), "step_fine": check.fine,
            "sigma_half_step_per_s": check.at_half.get(GROWTH_RATE.name),
            "sigma_extrapolated_per_s": check.extrapolated.get(GROWTH_RATE.name)}


def gust_metrics(res, data=None) -> dict:
    """Metrics and verdict of a gust run's result ``res`` and its full-rate trace ``data``
    (default: the rows it recorded), and θ(t) at about 100 Hz for the overlays."""
    from ...analysis.step_check import trace_numbers
    data = res.recorder.as_dict() if data is None else data
    t, th = np.asarray(data["time_s"]), np.asarray(data[VEHICLE_THETA])
    every = max(1, round(0.01 / (t[1] - t[0]))) if len(t) > 1 else 1
    energy = [data[k] for k in data if k.endswith("energy_dissipated_j")]  # (reads one)
    after = t >= GUST_AT_S
    peak = float(np.max(np.abs(th[after]))) if after.any() else 0.0
    # a failed run is no verdict (a crash before the window would read as "stable, 0.0"),
    # unless it failed at the vehicle's jackknife limit: then its growth is the result
    judged = res.status in ("ok", "terminated") or "jackknif" in (res.reason or "")
    v = verdict(t, th, verdict_start_s(GUST_AT_S)) if judged else None
    settle_s = None
    if v is not None and v.word == "stable" and peak > 0:
        above = np.nonzero(np.abs(th) > 0.05 * peak)[0]
        if above.size and above[-1] < len(t) - 1:     # back within 5 % of the peak for good
            settle_s = float(t[above[-1] + 1] - GUST_AT_S)
    numbers = trace_numbers(data, v)
    return {"run_status": res.status, "error": res.reason, "failed_at_s": res.failed_at_s,
            "peak_theta_deg": math.degrees(peak),
            "verdict": v and v.word, "mode": v and v.mode, "marginal": v and v.marginal,
            GROWTH_RATE.name: v and v.growth_rate_per_s,
            "frequency_hz": v and v.frequency_hz, "settling_time_s": settle_s,
            "verdict_reason": (v.reason or None) if v else None,
            "modes": [m.as_dict() for m in v.modes] if v else [],
            "run_warning": "; ".join(warnings_in(res.notices)) or None,
            "peak_torque_nm": numbers.get("peak_torque_nm"),
            "peak_pressure_bar": numbers.get("peak_pressure_bar"),
            "energy_j": float(energy[0][-1]) if energy else None,
            "time_s": t[::every].tolist(), "theta_deg": np.degrees(th[::every]).tolist(),
            "torque_nm": (np.asarray(data[JOINT_TORQUE])[::every].tolist()
                          if JOINT_TORQUE in data else None)}
