"""One trial of a tuning: a joint's parameters in, every requirement's and the objective's value
per load out (a task of the sweep engine, ``analysis = "tune-trial"``).

What a trial computes is what its metrics need (:data:`.spec.METRICS`):

- ``id``: the equivalent c, k at the critical-mode frequency of each load, identified at
  :data:`~cosim.studies.compare.cases.ID_SPEED_KMH` as ``compare`` does, and the map's critical
  speed from them (from c, k per speed for a speed-scheduled valve);
- ``gust``: a gust co-simulation per load at each speed asked for: peak line pressure,
  dissipated energy, peak torque and angle, growth rate;
- ``safe_gust``: the post-critical largest safe gust per load at each speed asked for.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ...analysis.basin import safe_gust
from ...analysis.periodic import Shooter, find_orbits, gust_grid
from ...bus.conventions import joint_problem
from ...master import ConfigError
from ...bus.jointdrive import JointSpec
from ...bus.run import run_bus
from ...bus.scenario import GUST_AT_S
from ...bus.system import RunOptions
from ..kernel import ID_SPEED_KMH, gust_metrics, identify_joint, map_rows
from ..postcritical import GRID
from ...bus.metrics import ENERGY, GROWTH_RATE, PEAK_PRESSURE, PEAK_THETA, PEAK_TORQUE

#: speeds [km/h] at which a speed-scheduled valve's c, k are identified for its critical speed
SCHEDULE_SPEEDS_KMH = (20.0, ID_SPEED_KMH, 60.0, 80.0, 100.0, 120.0, 150.0)


#: the joint outputs a gust run's pressure metric reads (names ending so)
PRESSURE_OUTPUTS = ("p_x_pa", "p_y_pa")


def metric_key(metric: str, at_kmh: float | None) -> str:
    """How a trial's result names a metric: ``v_crit_kmh``, ``peak_pressure_bar@60``."""
    return metric if at_kmh is None else f"{metric}@{at_kmh:g}"


def trial_task(case) -> dict:
    """``{"values": {load: {metric_key: value}}, "notes": [...]}`` of one trial.

    ``case``: a :class:`~cosim.studies.case.Case`: the trial's joint (its parameters the
    trial's values) and vehicle; its inputs ``loads_f`` (``[[load, f_hz]]``), ``gust_kmh``
    and ``safe_gust_kmh`` (speeds), ``gust_n``, ``stop_s``, ``identify``, ``step_check``.
    A value is None where its computation failed; ``notes`` say why.
    """
    j, payload = case.joint, dict(case.inputs, vehicle_fmu=case.vehicle.path)
    spec = JointSpec(j.fmu, j.joint_map, tuple(j.params), "free/fixed")
    loads = [load for load, _ in payload["loads_f"]]
    values: dict = {load: {} for load in loads}
    notes: list = []
    if payload.get("identify", True):
        _identified(spec, payload["loads_f"], values)
        first = values[loads[0]]
        check = joint_problem(Path(spec.fmu).name, first["c_eq_nms_per_rad"],
                              first["k_eq_nm_per_rad"], spec.joint_map, "tune.joint_map")
        if check and check.warning:
            # a design of a joint with a convention the other way round is no design: the
            # search would optimise −c (tune stops after GIVE_UP_AFTER such trials)
            raise ConfigError(f"the joint fails the convention check: {check.text}")
    for v in payload.get("gust_kmh", ()):
        for load in loads:
            values[load].update(_gust(payload, spec, load, v, notes))
    for v in payload.get("safe_gust_kmh", ()):
        for load in loads:
            values[load][metric_key("safe_gust_n", v)] = _safe_gust(payload, spec, load, v)
    return {"values": values, "notes": notes}


def _identified(spec: JointSpec, loads_f: list, values: dict) -> None:
    per_speed = [[load, v, f] for load, f in loads_f for v in SCHEDULE_SPEEDS_KMH]
    ident = dict(identify_joint(spec, loads_f, per_speed, amps_deg=()), status="ok")
    for load, _ in loads_f:
        rows = map_rows(ident, load, SCHEDULE_SPEEDS_KMH)
        at_id = rows[ID_SPEED_KMH]
        values[load].update(c_eq_nms_per_rad=at_id["c_eq_nms_per_rad"],
                            k_eq_nm_per_rad=at_id["k_eq_nm_per_rad"], f_eq_hz=at_id["f_eq_hz"],
                            v_crit_kmh=at_id["v_crit_kmh"], kind=at_id["kind"],
                            scheduled=bool(at_id["scheduled"]))


def _gust(payload: dict, spec: JointSpec, load: str, v_kmh: float, notes: list) -> dict:
    """The run metrics of a gust run, as ``compare`` computes them, and the peak pressure."""
    opts = RunOptions(joint_fmu=spec.fmu, vehicle_fmu=payload["vehicle_fmu"],
                      joint_map=spec.joint_map, load=load, speed_mps=v_kmh / 3.6,
                      stop_s=payload["stop_s"], gust_n=payload["gust_n"], gust_at_s=GUST_AT_S,
                      params=spec.run_params())
    res = run_bus(opts).result
    m = gust_metrics(res)
    pressures = [v for k, v in res.recorder.as_dict().items() if k.endswith(PRESSURE_OUTPUTS)]
    got = {PEAK_PRESSURE.name: max(float(np.max(x)) for x in pressures) / 1e5
           if pressures else None,
           **{k.name: m[k.name] for k in (ENERGY, PEAK_TORQUE, PEAK_THETA, GROWTH_RATE)}}
    if payload.get("step_check"):
        from ..kernel import half_step_check
        check = half_step_check(opts, m)
        worst = check.worst()
        got["step_change"] = 1.0 if check.flipped else (worst[1] if worst else None)
    if res.status not in ("ok", "terminated"):
        notes.append(f"gust run, {load}, {v_kmh:g} km/h: {res.status}: {res.reason}")
        if "jackknif" not in (res.reason or ""):        # no value from a failed run
            got = dict.fromkeys(got)
    return {metric_key(n, v_kmh): x for n, x in got.items()}


def _safe_gust(payload: dict, spec: JointSpec, load: str, v_kmh: float) -> float:
    """The largest safe gust [N]; the grid's largest gust when every gust up to it is safe."""
    opts = RunOptions(joint_fmu=spec.fmu, vehicle_fmu=payload["vehicle_fmu"],
                      joint_map=spec.joint_map, load=load, speed_mps=v_kmh / 3.6,
                      params=spec.run_params())
    with Shooter(opts) as sh:
        orbits, kicks = find_orbits(sh, gust_grid(*GRID))
        unstable = [o.gust_n for o in orbits if not o.stable]
        safe = safe_gust(sh, kicks, hint_n=min(unstable) if unstable else None)
    return float(GRID[2]) if safe is None else float(safe)
