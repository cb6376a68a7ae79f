"""The search of a tuning: scipy's differential evolution, then COBYQA at the best trial.

Why these: both are in scipy (no new dependency) and both treat a requirement as a
constraint, not as a penalty. Differential evolution (Lampinen's rules: a feasible trial beats
an infeasible one, the smaller violation beats the larger) explores the bounds globally, and
with ``vectorized=True`` it hands us a whole generation at once, whose trials run in parallel
on the workers. Its convergence is slow near the optimum, which usually lies on a requirement's
boundary (the least damping that still gives V_crit >= 80 km/h); COBYQA (derivative-free,
bounds and nonlinear constraints) finds that boundary in a few trials, one after another.
Optuna's TPE was the other candidate: it also asks in batches and knows constraints, but
would add a dependency and, at 60 trials, does not place the boundary to 1 %.

Every trial is a task of the sweep engine, keyed by its parameter values; with the seed of the
file the search is deterministic, so a rerun asks for the same trials and finds the finished
ones in ``points/`` (resume after Ctrl-C).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ...master import ConfigError, load_model_info
from ..case import Case, Fmu, Joint
from ..taskpool import Engine, Pool, Task, read_record, run_tasks, task_key
from ..kernel import ID_SPEED_KMH
from .spec import METRICS, V_MAX_KMH, TuneSpec

#: a requirement is met within this relative tolerance (the constrained solver's last digits)
FEASIBLE_RTOL = 1e-6
#: share of the budget for differential evolution; the rest polishes the best trial
EXPLORE_SHARE = 0.6
#: the search gives up when this many first trials (or more) all failed with one
#: configuration error: the rest of the budget would fail the same way
GIVE_UP_AFTER = 5
_CONFIG_ERRORS = ("ConfigError", "SystemStructureError", "UnsupportedFmuError", "FmuFileError")


@dataclass(frozen=True)
class Trial:
    """One evaluated trial: its number and phase, free values and the engine's record."""

    number: int
    phase: str                # "start", "evolve" or "polish"
    values: dict              # free parameter -> value in its FMU unit
    key: str
    record: dict
    position: tuple           # the values as the search sees them: each in [0, 1] of its bounds


class Evaluator:
    """Trials as engine tasks on one pool; remembers every trial in the order asked."""

    def __init__(self, spec: TuneSpec, points, pool: Pool, engine: Engine, progress=None):
        from ...analysis.cases import build_case
        from ...analysis.linearize import critical_mode_frequency
        self.spec, self.points, self.pool, self.engine = spec, points, pool, engine
        self.progress = progress
        self.shas = {p: load_model_info(p).sha256 for p in (spec.joint_fmu, spec.vehicle_fmu)}
        self.loads_f = [[load, critical_mode_frequency(build_case(load, 0, 0), ID_SPEED_KMH)]
                        for load in spec.loads]
        self.trials: list[Trial] = []
        self._by_key: dict = {}
        self._phase = "start"
        self.computed = 0
        self.sensitivity = None      # the best trial's probes (.sensitivity), once measured

    def task(self, values: dict) -> Task:
        s = self.spec
        params = list(s.fixed) + [f"{n}={v!r}" for n, v in values.items()]
        inputs = {"loads_f": self.loads_f, "gust_kmh": list(s.speeds("gust")),
                  "safe_gust_kmh": list(s.speeds("safe_gust")),
                  "identify": bool([m for m in self.metric_names() if METRICS[m].source == "id"]),
                  "gust_n": s.gust_n, "stop_s": s.stop_s,
                  # only when a requirement asks: the trials of earlier tunings keep their keys
                  **({"step_check": True} if "step_change" in self.metric_names() else {})}
        ident = dict(inputs, analysis="tune-trial", vehicle_sha=self.shas[s.vehicle_fmu],
                     joint=self.shas[s.joint_fmu], joint_map=s.joint_map, params=params)
        case = Case("tune-trial", Joint("trial", s.joint_fmu, s.joint_map, tuple(params),
                                         self.shas[s.joint_fmu]),
                    Fmu(s.vehicle_fmu, self.shas[s.vehicle_fmu]), inputs)
        return Task(task_key(ident), case)

    def metric_names(self) -> set:
        return {r.metric for r in self.spec.requirements} | {self.spec.objective}

    def values_at(self, u) -> dict:
        return {f.name: f.value(x) for f, x in zip(self.spec.free, np.atleast_1d(u))}

    def evaluate(self, rows, phase: str, values: list | None = None) -> list[dict]:
        """The records of the trials at positions ``rows`` (S × N in [0, 1]), or of the
        explicit ``values`` dicts; new trials run on the pool as one batch."""
        self._phase = phase
        values = values if values is not None else [self.values_at(u) for u in rows]
        rows = rows if rows is not None else \
            [[f.position(v[f.name]) for f in self.spec.free] for v in values]
        tasks = [self.task(v) for v in values]
        fresh = [t for t in tasks if t.key not in self._by_key]
        try:
            if fresh:
                counts = run_tasks(fresh, self.points, self.engine, self._progress, self.pool)
                self.computed += counts["computed"]
        finally:                 # also after Ctrl-C: the batch's finished trials are kept
            self._register(values, tasks, rows)
        for v, t, u in zip(values, tasks, rows):
            if t.key not in self._by_key:
                self._add(Trial(len(self.trials), phase, v, t.key,
                                {"status": "failed", "error": "no result"}, tuple(map(float, u))))
        self._give_up_if_hopeless()
        return [self._by_key[t.key].record for t in tasks]

    def _give_up_if_hopeless(self) -> None:
        """ConfigError when every trial so far (at least GIVE_UP_AFTER) failed with the same
        configuration error (numbers aside: each trial's values differ)."""
        if len(self.trials) < GIVE_UP_AFTER:
            return
        errors = {re.sub(r"[-+]?\d[\d.]*(e[-+]?\d+)?", "#", str(t.record.get("error")))
                  for t in self.trials if t.record.get("status") == "failed"}
        first = self.trials[0].record
        if len(errors) == 1 and len(self.trials) == sum(
                t.record.get("status") == "failed" for t in self.trials) and \
                str(first.get("error", "")).startswith(_CONFIG_ERRORS):
            raise ConfigError(f"tune stopped after {len(self.trials)} trials: every one failed "
                              f"with the same configuration error, as the rest of the budget "
                              f"would: {first['error']}")

    def _register(self, values, tasks, rows) -> None:
        for v, t, u in zip(values, tasks, rows):
            rec = read_record(self.points, t.key) if t.key not in self._by_key else None
            if rec is not None:
                self._add(Trial(len(self.trials), self._phase, v, t.key, rec,
                                tuple(map(float, u))))

    def _add(self, trial: Trial) -> None:
        self.trials.append(trial)
        self._by_key[trial.key] = trial

    def _progress(self, done, total, failed) -> None:
        if self.progress:
            self.progress(len(self.trials) + done, failed)

    def margins(self, record: dict) -> np.ndarray:
        """Each requirement's relative shortfall on each load (<= 0: met)."""
        vals = record.get("values") or {}
        out = []
        for r in self.spec.requirements:
            for load in self.spec.loads:
                out.append(r.margin(metric_value(vals.get(load, {}), r.key)))
        return np.array(out)

    def objective(self, record: dict) -> float:
        """The objective's largest value over the loads (inf where missing)."""
        vals = record.get("values") or {}
        got = [metric_value(vals.get(load, {}), self.spec.objective_key) for load in self.spec.loads]
        return float(max(got)) if got and None not in got else float("inf")

    def feasible(self, record: dict) -> bool:
        return record.get("status") == "ok" and bool(np.all(self.margins(record) <= FEASIBLE_RTOL))


def metric_value(vals: dict, key: str):
    """A metric's value; the map's "stable up to the search limit" counts as V_MAX_KMH."""
    if key == "v_crit_kmh" and "v_crit_kmh" in vals and vals["v_crit_kmh"] is None:
        return V_MAX_KMH
    return vals.get(key)


def budget_plan(n_free: int, trials: int, workers: int) -> tuple[int, int]:
    """(population, generations after the first) of the evolution for ``trials`` in all."""
    pop = max(5, min(10 * n_free, trials // 3))
    if workers > 1 and pop % workers and pop + workers - pop % workers <= trials // 2:
        pop += workers - pop % workers              # whole batches keep every worker busy
    gens = max(0, int(EXPLORE_SHARE * trials) // pop - 1)
    return pop, gens


def search(ev: Evaluator, workers: int) -> None:
    """Run the start design, the evolution and the polish; the trials are in ``ev.trials``."""
    from scipy.optimize import Bounds, NonlinearConstraint, differential_evolution, minimize
    from scipy.stats import qmc
    spec = ev.spec
    n = len(spec.free)
    start = {f.name: f.start for f in spec.free if f.start is not None}
    if len(start) == n:
        ev.evaluate(None, "start", [start])
    pop, gens = budget_plan(n, spec.trials, workers)
    init = qmc.LatinHypercube(d=n, rng=np.random.default_rng(spec.seed)).random(pop)
    u0 = np.array([f.position(start[f.name]) for f in spec.free]) if len(start) == n else None
    x0 = u0 if u0 is not None and np.all((u0 >= 0) & (u0 <= 1)) else None

    def g_all(u):                    # (N, S) -> (M, S): a generation's trials in one batch
        return np.array([ev.margins(r) for r in ev.evaluate(np.atleast_2d(u.T), "evolve")]).T

    def f_all(u):
        return np.array([ev.objective(r) for r in ev.evaluate(np.atleast_2d(u.T), "evolve")])
    differential_evolution(f_all, Bounds(np.zeros(n), np.ones(n)), init=init, x0=x0,
                           maxiter=gens, polish=False, vectorized=True, updating="deferred",
                           constraints=NonlinearConstraint(g_all, -np.inf, 0.0),
                           rng=np.random.default_rng(spec.seed))
    left = spec.trials - len(ev.trials)
    best = best_trial(ev)
    if left < 2 or best is None:
        return
    scale = abs(ev.objective(best.record)) if ev.feasible(best.record) else 1.0
    scale = scale if np.isfinite(scale) and scale > 0 else 1.0
    finite = [ev.objective(t.record) for t in ev.trials if np.isfinite(ev.objective(t.record))]
    worst = max(finite) / scale * 10 if finite else 1e6

    def f(u):
        obj = ev.objective(ev.evaluate(np.atleast_2d(u), "polish")[0]) / scale
        return obj if np.isfinite(obj) else worst

    def g(u):
        return ev.margins(ev.evaluate(np.atleast_2d(u), "polish")[0])
    minimize(f, np.clip(best.position, 0, 1), method="COBYQA", bounds=Bounds(np.zeros(n), np.ones(n)),
             constraints=NonlinearConstraint(g, -np.inf, 0.0),
             options={"maxfev": left, "initial_tr_radius": 0.05, "final_tr_radius": 1e-4})


def best_trial(ev: Evaluator) -> Trial | None:
    """The feasible trial of least objective, else the trial of least shortfall."""
    ok = [t for t in ev.trials if ev.feasible(t.record)]
    if ok:
        return min(ok, key=lambda t: (ev.objective(t.record), t.number))
    ran = [t for t in ev.trials if t.record.get("status") == "ok"]
    if not ran:
        return None
    return min(ran, key=lambda t: (float(np.sum(np.maximum(ev.margins(t.record), 0))), t.number))
