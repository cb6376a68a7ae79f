"""Beyond the linear threshold: limit cycles, Hopf criticality and the safe gust of one joint.

Per design × load: the Hopf point of the (c, k)-reduced model (V_crit from Routh–Hurwitz
with the joint's equivalent c, k identified at the critical speed, the first Lyapunov
coefficient of the nonlinear vehicle with the chosen tyre); per speed, a task of the
sweep engine (:mod:`cosim.studies.taskpool`, resumable): the periodic orbits of the co-simulated bus
(:mod:`cosim.analysis.periodic`) and the largest safe gust (:mod:`cosim.analysis.basin`).
Speeds just below and above V_crit are added to resolve the branch where it starts.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from vehicle_model.params import LOAD_CASES, TYRES

from ...analysis.basin import safe_gust
from ...analysis.cases import identified_case
from ...analysis.linearize import linearize_fmu
from ...analysis.lyapunov import hopf_point
from ...analysis.periodic import Shooter, find_orbits, gust_grid
from ...bus.system import DEFAULT_VEHICLE_FMU, RunOptions
from ...master import ConfigError, ensure_dir, load_model_info
from ..aside import load_at_first, loaded
from ..case import Case, Fmu, Joint
from ..taskpool import Engine, Task, read_record, run_tasks, task_key

#: offsets from V_crit [km/h] added to the speeds: the branch near its start
NEAR_HOPF_KMH = (0.1, 0.3, 1.0)
#: the step check reruns the speeds this close to V_crit: where the cycle amplitude
#: (∝ √(V_hopf − V)) and the co-simulated Hopf point move most with the step
CHECK_NEAR_KMH = 0.3
GRID = (12, 1e3, 1.5e6)         # default kicks: count, smallest and largest gust [N]


@dataclass(frozen=True)
class PostcriticalStudy:
    """One joint design and load: the speeds, the tyre and the vehicle FMU."""

    joint: Joint
    load: str = "empty"
    speeds_kmh: tuple = tuple(20.0 + 2.0 * i for i in range(41))
    tyre: str = "linear"
    mu: float = 0.8
    vehicle_fmu: str = DEFAULT_VEHICLE_FMU
    gusts: tuple = GRID          # kicks: count, smallest and largest gust [N]
    step_check: bool = False     # the speeds around V_crit again at half the step

    def __post_init__(self):
        problems = []
        if self.load not in LOAD_CASES:
            problems.append(f"--load {self.load!r}: valid: {sorted(LOAD_CASES)}")
        if self.tyre not in TYRES:
            problems.append(f"--tyre {self.tyre!r}: valid: {list(TYRES)}")
        if not self.mu > 0:
            problems.append(f"--mu {self.mu!r}: the friction coefficient must be > 0")
        count, low, high = self.gusts
        if not (count >= 2 and 0 < low < high):
            problems.append(f"--gusts-n {low:g}:{high:g}:{count}: need 0 < low < high, "
                            "count >= 2")
        if not self.speeds_kmh or not all(v > 1.0 for v in self.speeds_kmh):
            problems.append(f"--speeds-kmh: give speeds > 1 km/h (got {list(self.speeds_kmh)})")
        if problems:
            raise ConfigError("; ".join(problems))

    def vehicle_params(self) -> tuple:
        return (f"vehicle.tyre={self.tyre}", f"vehicle.mu={self.mu!r}")


def hopf_of(study: PostcriticalStudy) -> dict:
    """V_crit, frequency, equivalent c, k and l1 (the joint identified twice: at 40 km/h,
    then at the critical speed found with those values)."""
    case, v_id, out = None, 40.0, {}
    for _ in range(2):
        lin = linearize_fmu(study.joint.spec, study.load, v_id, (0.05, 2.0), [0.1])
        eq = lin.linearization.equivalent()
        case = identified_case(study.load, eq.c_nms_per_rad, eq.k_nm_per_rad)
        case = dataclasses.replace(case, params=case.params.replace(tyre=study.tyre, mu=study.mu))
        hp = hopf_point(case)
        out = {"c_nms_per_rad": eq.c_nms_per_rad, "k_nm_per_rad": eq.k_nm_per_rad,
               "identified_at_kmh": v_id}
        if hp is None:
            break
        v_id = hp.v_crit_kmh
    if hp is None:
        return dict(out, v_crit_kmh=None, frequency_hz=None, lyapunov_1=None, kind="none")
    return dict(out, v_crit_kmh=hp.v_crit_kmh, frequency_hz=hp.frequency_hz,
                lyapunov_1=hp.lyapunov_1, kind=hp.kind)


def _shooter(case, v_kmh: float) -> Shooter:
    spec, given = case.joint.spec, case.inputs
    return Shooter(RunOptions(joint_fmu=spec.fmu, vehicle_fmu=case.vehicle.path,
                              joint_map=spec.joint_map, load=given["load"],
                              speed_mps=v_kmh / 3.6, params=spec.run_params()
                              + tuple(given["vehicle_params"]),
                              step_s=given.get("step_s", 1e-3)))


def speed_task(case) -> dict:
    """The orbits and the safe gust at one speed (a task of the engine)."""
    with _shooter(case, case.inputs["speed_kmh"]) as sh:
        orbits, kicks = find_orbits(sh, gust_grid(*case.inputs["grid"]))
        unstable = [o.gust_n for o in orbits if not o.stable]
        safe = safe_gust(sh, kicks, hint_n=min(unstable) if unstable else None)
        restores = sh.restores_state
    return {"orbits": [dataclasses.asdict(o) | {"stable": o.stable} for o in orbits],
            "max_safe_gust_n": safe, "restores_state": restores,
            "kicks": [[k.gust_n, k.growth(), k.end] for k in kicks]}


def fold_task(case) -> dict:
    """A fold of the branches between two speeds whose orbit counts differ by two: bisection
    in speed (natural-parameter steps) to ``tol_kmh``; the orbits at the side that has them."""
    (lo, n_lo), (hi, n_hi) = case.inputs["bracket"]
    last = []
    while hi - lo > case.inputs["tol_kmh"]:
        mid = 0.5 * (lo + hi)
        with _shooter(case, mid) as sh:
            orbits = find_orbits(sh, gust_grid(*case.inputs["grid"]))[0]
        if len(orbits) == n_lo:
            lo = mid
        else:
            hi = mid
        if len(orbits) == max(n_lo, n_hi):
            last = [dataclasses.asdict(o) | {"stable": o.stable} for o in orbits]
    return {"v_fold_kmh": 0.5 * (lo + hi), "bracket_kmh": [lo, hi], "orbits": last}


def _task(analysis: str, joint: Joint, vehicle_fmu: str, inputs: dict, shas: dict) -> Task:
    """A task keyed by its inputs and its FMUs' sha256 (the FMUs go with it by content to a
    cluster's workers)."""
    ident = dict(inputs, analysis=analysis, joint=shas[joint.fmu], joint_map=joint.joint_map,
                 params=list(joint.params), vehicle=shas[vehicle_fmu])
    return Task(task_key(ident), Case(analysis, dataclasses.replace(joint, sha256=shas[joint.fmu]),
                                      Fmu(vehicle_fmu, shas[vehicle_fmu]), inputs))


def speed_task_for(joint: Joint, vehicle_fmu: str, load: str, v_kmh: float,
                   vehicle_params, grid, shas: dict, step_s: float | None = None) -> Task:
    """The engine task of :func:`speed_task` (``shas``: FMU path -> sha256; ``step_s``: a
    step other than the default 1 ms, for a step check)."""
    return _task("postcritical-speed", joint, vehicle_fmu, {
        "load": load, "speed_kmh": float(v_kmh), "vehicle_params": list(vehicle_params),
        "grid": list(grid), **({"step_s": step_s} if step_s else {})}, shas)


def study_speeds(study: PostcriticalStudy, hopf: dict) -> list[float]:
    """The requested speeds and, around a Hopf point, V_crit ± :data:`NEAR_HOPF_KMH`."""
    speeds = {round(float(v), 6) for v in study.speeds_kmh}
    if hopf["kind"] in ("subcritical", "supercritical"):
        speeds |= {round(hopf["v_crit_kmh"] + s * d, 6) for d in NEAR_HOPF_KMH for s in (-1, 1)}
    return sorted(v for v in speeds if v > 1.0)


def run_postcritical(study: PostcriticalStudy, out_dir, engine: Engine = Engine(),
                     progress=None) -> dict:
    """Hopf point, then every speed on the engine; write the result files into ``out_dir``."""
    from .report import write_outputs
    out = ensure_dir(out_dir)
    hopf = hopf_of(study)
    shas = {p: load_model_info(p).sha256 for p in (study.joint.fmu, study.vehicle_fmu)}
    tasks = [speed_task_for(study.joint, study.vehicle_fmu, study.load, v,
                            study.vehicle_params(), study.gusts, shas)
             for v in study_speeds(study, hopf)]
    # the report's imports are made while the speeds run (matplotlib: 0.4-1 s)
    counts = run_tasks(tasks, out / "points", engine,
                       load_at_first(progress, "markdown", f"{__package__}.words"))
    loaded()
    results = [(t.payload.inputs["speed_kmh"], read_record(out / "points", t.key))
               for t in tasks]
    folds = _folds(results, study, tasks[0].payload.inputs, shas, out, engine)
    checks, half = (_step_checks(study, hopf, results, shas, out, engine)
                    if study.step_check else ((), ()))
    summary = write_outputs(study, hopf, results, Path(out), folds, checks, half)
    return dict(summary, counts=counts)


def _step_checks(study, hopf: dict, results, shas: dict, out: Path, engine: Engine) -> list:
    """The speeds within :data:`CHECK_NEAR_KMH` of V_crit (else the first) again at 0.5 ms:
    per speed, the
    change of the largest cycle's amplitude and of the safe gust (the cycle count decides);
    (the checks, the half-step records as (speed, record))."""
    from ...analysis.step_check import StepCheck
    near = [v for v, _ in results if hopf.get("v_crit_kmh") is not None
            and abs(v - hopf["v_crit_kmh"]) <= CHECK_NEAR_KMH + 1e-4] or [results[0][0]]
    tasks = [speed_task_for(study.joint, study.vehicle_fmu, study.load, v,
                            study.vehicle_params(), study.gusts, shas, step_s=5e-4) for v in near]
    run_tasks(tasks, out / "points", engine)
    at_h = dict(results)
    numbers = {"amplitude_deg": ("cycle amplitude", "deg", 1e-3),
               "max_safe_gust_n": ("safe gust", "N", 1.0)}
    checks, half = [], []
    for v, task in zip(near, tasks):
        a, b = at_h.get(v) or {}, read_record(out / "points", task.key) or {}
        checks.append(StepCheck(1e-3, 1, _numbers(a), _numbers(b), _cycles(a), _cycles(b),
                                numbers=numbers, where=f" at {v:.4g} km/h"))
        half.append((v, b))
    return checks, half


def _numbers(rec: dict) -> dict:
    amps = [o["amplitude_deg"] for o in rec.get("orbits") or []]
    return {"amplitude_deg": max(amps) if amps else None,
            "max_safe_gust_n": rec.get("max_safe_gust_n")}


def _cycles(rec: dict) -> str:
    if rec.get("status") != "ok":
        return "failed"
    n = len(rec.get("orbits") or [])
    return f"{n} cycle" + ("s" * (n != 1))


FOLD_TOL_KMH = 0.05


def _folds(results, study, inputs: dict, shas: dict, out: Path, engine: Engine) -> list[dict]:
    """Refine every fold bracketed by neighbouring speeds (tasks, resumable; ``inputs``: a
    speed task's, whose speed the bracket replaces)."""
    n = [(v, len(r["orbits"])) for v, r in results if r and r.get("status") == "ok"]
    base = {k: v for k, v in inputs.items() if k != "speed_kmh"}
    tasks = [_task("postcritical-fold", study.joint, study.vehicle_fmu,
                   dict(base, bracket=[[a, na], [b, nb]], tol_kmh=FOLD_TOL_KMH), shas)
             for (a, na), (b, nb) in zip(n, n[1:]) if abs(na - nb) == 2]
    if tasks:
        run_tasks(tasks, out / "points", engine)
    return [read_record(out / "points", t.key)
            or {"status": "failed", "bracket_kmh": [x[0] for x in t.payload.inputs["bracket"]]}
            for t in tasks]


__all__ = ["PostcriticalStudy", "run_postcritical", "hopf_of", "speed_task"]
