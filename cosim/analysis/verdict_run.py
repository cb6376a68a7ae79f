"""A bus run with its verdict: ``buscosim run`` of the default bus system.

The verdict comes from θ(t) after the gust (the linear regime: the window ends at
|θ| = 1° for a growing motion): stable with its decay rate, unstable with growth rate
and frequency, jackknifed at t (the vehicle FMU ended the run), or undetermined.
"""
from __future__ import annotations

from pathlib import Path

import dataclasses
import math
from dataclasses import dataclass

from ..bus.conventions import JointProblem, fit_c_k, joint_problem
from ..bus.interface import JOINT_TORQUE, VEHICLE_THETA, VEHICLE_THETA_DOT
from ..bus.run import RunOutcome, RunPlan, execute_plan, plan_bus
from ..bus.scenario import GUST_AT_S
from ..bus.system import RunOptions
from ..master import ConfigError, stop_waits
from .step_check import StepCheck, StepChoice, auto_sentence, auto_step, check_at_half, \
    half_step_problem
from .verdict import LINEAR_LIMIT_RAD, Verdict, judge_outcome
from ..bus.metrics import GROWTH_RATE

#: the convention fit reads no sample this close [s] to one beyond the linear limit
LARGE_MOTION_MARGIN_S = 2.0
#: the fewest small-amplitude samples the convention fit needs
MIN_LINEAR_SAMPLES = 200


@dataclass(frozen=True)
class BusRun:
    """A finished bus run and what it says."""

    outcome: RunOutcome
    verdict: Verdict | None
    word: str                  # stable, unstable, jackknifed, undetermined, failed
    sentence: str
    #: what the trace says of the joint's conventions (a torque that drives, none at all)
    joint_check: JointProblem | None = None
    #: the step check made (:class:`cosim.analysis.step_check.StepCheck`; None: none asked)
    step_check: StepCheck | None = None


@dataclass(frozen=True)
class RunOutputs:
    """Where a run writes (no ``csv_path``: nothing is written) and how: the plot's
    title (default the CSV's name; the verdict is added below it), a units row in the CSV."""

    csv_path: str | Path | None = None
    plot_path: str | Path | None = None
    plot_title: str | None = None
    units_row: bool = False


def judge(outcome: RunOutcome, opts: RunOptions) -> tuple[Verdict | None, str, str]:
    """The verdict of a finished run of ``opts`` and its words."""
    return judge_outcome(outcome, opts.gust_at_s if opts.gust_n else None)


def _verdict_entry(v: Verdict | None, word: str, sentence: str) -> dict:
    """The sidecar's ``verdict``: the same keys for every bus run."""
    numbers = v.as_dict() if v is not None else {}
    return {**numbers, "word": word, "sentence": sentence, "mode": numbers.get("mode"),
            "marginal": numbers.get("marginal"),
            GROWTH_RATE.name: numbers.get(GROWTH_RATE.name),
            "frequency_hz": numbers.get("frequency_hz")}


def run_system_with_verdict(plan: RunPlan, outputs: RunOutputs = RunOutputs(),
                            observers=()) -> tuple[RunOutcome, str | None]:
    """A system file's run (``plan``: of :func:`cosim.bus.run.plan_system`); when it is a bus
    (θ of the vehicle recorded, a gust event), the verdict of ``buscosim run`` in the sidecar
    and plot title: (outcome, sentence or None)."""
    with stop_waits():      # as run_with_verdict: a signal stops the run, then it is written
        return _system_run(plan, outputs, observers)


def _system_run(plan: RunPlan, outputs: RunOutputs, observers) -> tuple:
    system = plan.system
    outcome = execute_plan(plan, outputs.csv_path, observers, outputs.units_row)
    gusts = [e for e in system.spec.events if e.kind == "gust"]
    sentence = None
    if VEHICLE_THETA in outcome.table.units and gusts:
        gust_at_s = float(gusts[0].params.get("start_s", GUST_AT_S))
        v, word, sentence = judge_outcome(outcome, gust_at_s)
        outcome.verdict, outcome.word, outcome.sentence = v, word, sentence
        outcome.table = dataclasses.replace(outcome.table, extra={
            "verdict": _verdict_entry(v, word, sentence)})
    if outputs.csv_path is not None:
        title = f"{Path(outputs.csv_path).name}" + (f"\nverdict: {sentence}" if sentence else
                                                    f": status {outcome.status}")
        outcome.write(outputs.csv_path, outputs.plot_path, title)
    return outcome, sentence


def check_joint(outcome: RunOutcome, opts: RunOptions) -> JointProblem | None:
    """The joint's convention problem from c, k fitted on the small-amplitude part of the
    trace after the gust (M ≈ c θ̇ + k θ; None where nothing moved or the run failed)."""
    if outcome.result.status not in ("ok", "terminated") or not opts.gust_n:
        return None
    data = outcome.data()
    if JOINT_TORQUE not in data:
        return None
    return joint_check_on(data, opts.gust_at_s, Path(opts.joint_fmu).name, opts.joint_map,
                          opts.joint_map_option)


def joint_check_on(data, gust_at_s: float, label: str, joint_map: str = "",
                   option: str = "--joint-map") -> JointProblem | None:
    """:func:`~cosim.bus.conventions.joint_problem` of c, k fitted where the motion is small.

    A sign or a scale shows at any amplitude; relief valves, the end stop and the orifices'
    turbulent law only at large ones, where a straight-line fit of M(θ, θ̇) reads them as
    a negative stiffness. So the fit reads only samples of the linear range: |θ| ≤
    :data:`~cosim.analysis.verdict.LINEAR_LIMIT_RAD` and farther than
    :data:`LARGE_MOTION_MARGIN_S` from any sample beyond it (θ passes zero fast in a large
    swing). A trace with too few such samples is a nonlinearity, said with its numbers.
    """
    import numpy as np
    t = np.asarray(data["time_s"])
    theta = np.asarray(data[VEHICLE_THETA])
    after = t >= gust_at_s
    small = after & ~_near_large(t, np.abs(theta) > LINEAR_LIMIT_RAD)
    if np.count_nonzero(small) < MIN_LINEAR_SAMPLES:
        if not (np.abs(theta[after]) > LINEAR_LIMIT_RAD).any():
            return None       # too few samples after the gust, none large: nothing to judge
        peak = float(np.degrees(np.max(np.abs(theta[after]))))
        return JointProblem("nonlinear", (
            f"{label}: no convention check: the articulation left the linear range "
            f"(|θ| up to {peak:.2f}°, beyond {math.degrees(LINEAR_LIMIT_RAD):g}° for most of "
            "the run); what the joint does there is its nonlinearity (relief valves, end "
            "stop), not a sign; check the conventions with a smaller gust (--gust-n)"),
            warning=False)
    c, k = fit_c_k(theta[small], np.asarray(data[VEHICLE_THETA_DOT])[small],
                   np.asarray(data[JOINT_TORQUE])[small])
    return joint_problem(label, c, k, joint_map, option)


def _near_large(t, large):
    """Samples within LARGE_MOTION_MARGIN_S of a sample in ``large``."""
    import numpy as np
    if not large.any():
        return large
    idx = np.nonzero(large)[0]
    lo = np.searchsorted(t, t[idx] - LARGE_MOTION_MARGIN_S)
    hi = np.searchsorted(t, t[idx] + LARGE_MOTION_MARGIN_S, side="right")
    mark = np.zeros(len(t) + 1, int)
    np.add.at(mark, lo, 1)
    np.add.at(mark, hi, -1)
    return np.cumsum(mark[:-1]) > 0


def run_with_verdict(opts: RunOptions, outputs: RunOutputs = RunOutputs(), observers=(),
                     plan=None, step: StepChoice | None = None) -> BusRun:
    """Co-simulate the default bus, judge θ(t), check the step if asked, then write CSV and
    sidecar (with the verdict and the step check: once, complete) and the plot.

    ``plan``: the run's :class:`cosim.bus.run.RunPlan` if made before (of ``opts``); ``step``:
    ``--step auto``'s trial runs come first (the chosen step's run is then a plan of its
    own), ``--step-check``'s run at h/2 after the run, before anything is written.
    """
    made, chosen = (), None
    if step is not None and step.auto:
        h, made, limit = auto_step(opts, step.tolerance)
        chosen = auto_sentence(h, made, limit)
        if h != opts.step_s:
            opts, plan = dataclasses.replace(opts, step_s=h), None
    elif step is not None and step.check and half_step_problem(opts):
        raise ConfigError(half_step_problem(opts))          # said before anything runs
    plan = plan or plan_bus(opts)
    with stop_waits():      # a signal from here on: the run stops at a step, then is written
        outcome = execute_plan(plan, outputs.csv_path, observers, outputs.units_row)
        if chosen:
            outcome.notices.insert(0, chosen)
        v, word, sentence = judge(outcome, opts)
        bus = BusRun(outcome, v, word, sentence, check_joint(outcome, opts))
        try:
            if step is not None and step.check:
                bus = dataclasses.replace(bus, step_check=_step_check(opts, bus, step, made))
        finally:            # an interrupted step check loses nothing of the run: written
            _finish(bus, outputs, made)
    return bus


def _step_check(opts: RunOptions, bus: BusRun, step: StepChoice, made: tuple):
    """The run's step check (``--step auto``: the chosen step's, already made; None where
    there is none to make: no finer step allowed, or the run at h/2 was interrupted)."""
    if step.auto:
        return made[-1] if made else None
    check = check_at_half(opts, bus, step.tolerance)
    if check.word_half == "interrupted":
        bus.outcome.notices.append("the step check's run at h/2 was interrupted: no step "
                                   "check in the sidecar")
        return None
    return check


def _finish(bus: BusRun, outputs: RunOutputs, made: tuple) -> None:
    """The run's verdict, joint check and step check in its outcome and sidecar; the files."""
    outcome, check = bus.outcome, bus.step_check
    extra = {"joint_check": bus.joint_check.text if bus.joint_check and
             bus.joint_check.warning else None,
             "verdict": _verdict_entry(bus.verdict, bus.word, bus.sentence)}
    if check is not None:
        extra["step_check"] = check.as_dict()
    if made:                                # --step auto: every check made, coarsest first
        extra["step_auto"] = {"chosen_step_s": check.step_s if check and check.fine else None,
                              "checks": [c.as_dict() for c in made]}
    outcome.table = dataclasses.replace(outcome.table, extra=extra)
    outcome.verdict, outcome.word, outcome.sentence = bus.verdict, bus.word, bus.sentence
    outcome.joint_check, outcome.step_check = bus.joint_check, check
    if outputs.csv_path is not None:         # the plot says the verdict too
        title = f"{outputs.plot_title or Path(outputs.csv_path).name}\nverdict: {bus.sentence}"
        outcome.write(outputs.csv_path, outputs.plot_path, title)
