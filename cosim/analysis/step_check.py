"""Is the communication step small enough? Each number a bus run reports, at h and at h/2.

A co-simulation's numbers carry the error of its communication step: with inputs held over a
step (Gauss–Seidel or Jacobi without extrapolation) the coupling is first order in h, with
first-order input extrapolation second order (docs/step-check.md: the bus's growth rate at
64 … 0.25 ms). Running the same case at h/2 shows that error: the change of each number, and
the Richardson estimate of its h → 0 value x(h/2) + (x(h/2) − x(h)) / (2^p − 1) for order p.
A number "changes by" |x(h/2) − x(h)| relative to |x(h/2)| (σ: to at least
:data:`~cosim.analysis.verdict.MARGINAL_PER_S`, a growth rate near zero has no relative
scale); the step is fine when every change is below the tolerance.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..master import ConfigError
from .verdict import MARGINAL_PER_S
from ..bus.metrics import FREQUENCY, GROWTH_RATE

#: the default tolerance of a step check: a number may change by 1 % from h to h/2
STEP_TOLERANCE = 0.01
#: the steps ``--step auto`` tries: 1 ms × 2^-k, k = 0 … AUTO_HALVINGS
AUTO_BASE_S, AUTO_HALVINGS = 1e-3, 6

#: a number is in the asymptotic range of the step when its values at h and h/2 have one
#: sign and differ by at most this fraction of the finer (docs/step-check.md)
ASYMPTOTIC_CHANGE = 0.5

#: what is compared: key -> (words in the verdict, unit, floor of its relative scale)
NUMBERS = {GROWTH_RATE.name: (GROWTH_RATE.symbol, GROWTH_RATE.unit, MARGINAL_PER_S),
           FREQUENCY.name: (FREQUENCY.symbol, FREQUENCY.unit, 1e-3),
           "peak_theta_deg": ("peak θ", "deg", 1e-6),
           "peak_torque_nm": ("peak torque", "N m", 1e-3),
           "peak_pressure_bar": ("peak pressure", "bar", 1e-3)}


@dataclass(frozen=True)
class StepChoice:
    """What a bus run asks of its communication step (``--step-check``, ``--step auto``,
    ``cosim.run_bus(step_check=True)`` or ``step_s="auto"``).

    ``check``: the run again at h/2, each reported number's change and the verdict in the
    sidecar's ``step_check``; ``auto``: the largest 1 ms × 2^-k that passes is the run's step
    (implies ``check``); ``tolerance``: the change accepted, a fraction (0.01 = 1 %).
    """

    check: bool = False
    auto: bool = False
    tolerance: float = STEP_TOLERANCE

    def __post_init__(self):
        if not 0 < self.tolerance < 1:
            raise ConfigError(f"step tolerance {self.tolerance!r}: give a fraction between 0 "
                              "and 1, e.g. 0.01 for 1 %")
        if self.auto and not self.check:
            object.__setattr__(self, "check", True)


def coupling_order(algorithm: str, extrapolate: bool) -> int:
    """The order in h of the coupling error (measured on the bus: docs/step-check.md)."""
    return 2 if extrapolate else 1


@dataclass(frozen=True)
class StepCheck:
    """The numbers of one case at h and h/2, their changes, extrapolations and the verdict."""

    step_s: float
    order: int
    at_h: dict                  # key -> value at h
    at_half: dict               # key -> value at h/2
    word_h: str
    word_half: str
    tolerance: float = STEP_TOLERANCE
    #: what is compared, key -> (words, unit, floor of its relative scale); None: NUMBERS
    numbers: dict | None = None
    where: str = ""                 # appended to the sentence, e.g. " at 46.1 km/h"

    @property
    def compared(self) -> dict:
        return NUMBERS if self.numbers is None else self.numbers

    @property
    def changes(self) -> dict:
        """key -> relative change from h to h/2 (keys with a value at both)."""
        out = {}
        for key, (_, _, floor) in self.compared.items():
            a, b = self.at_h.get(key), self.at_half.get(key)
            if _finite(a) and _finite(b):
                out[key] = abs(b - a) / max(abs(b), floor)
        return out

    @property
    def extrapolated(self) -> dict:
        """key -> Richardson's h → 0 estimate from h and h/2, for the numbers in the
        asymptotic range only (:meth:`asymptotic`): elsewhere the error is not yet
        ∝ h^order and the estimate would invent a value (two stable σ extrapolated to an
        unstable one)."""
        k = 2 ** self.order - 1
        return {key: self.at_half[key] + (self.at_half[key] - self.at_h[key]) / k
                for key in self.changes if self.asymptotic(key)}

    def asymptotic(self, key: str) -> bool:
        """Whether the number ``key`` is in the asymptotic range of the step: its values at
        h and h/2 have one sign and differ by at most :data:`ASYMPTOTIC_CHANGE` of the
        finer one (then the estimate lies within (h/2's value) × (1 ± that / (2^p − 1)),
        of the same sign)."""
        a, b = self.at_h.get(key), self.at_half.get(key)
        if not (_finite(a) and _finite(b)) or (a == 0) != (b == 0) or a * b < 0:
            return False
        return abs(b - a) <= ASYMPTOTIC_CHANGE * abs(b) if b else True

    @property
    def same_jackknife(self) -> bool:
        """Jackknifed at both steps: the result does not depend on the step."""
        return self.word_h == self.word_half == "jackknifed"

    @property
    def flipped(self) -> bool:
        """The verdict word differs between h and h/2."""
        return self.word_h != self.word_half

    @property
    def fine(self) -> bool:
        if self.same_jackknife:
            return True
        return not self.flipped and all(c < self.tolerance for c in self.changes.values())

    def worst(self) -> tuple[str, float] | None:
        """(key, change) of the number that changes most."""
        ch = self.changes
        return max(ch.items(), key=lambda kv: kv[1]) if ch else None

    def suggested_step_s(self) -> float:
        """The largest h × 2^-k (k ≥ 1) whose change would be below the tolerance, the
        change scaling as h^order (for a step that is not fine)."""
        worst = self.worst()
        if worst is None or worst[1] == 0 or worst[1] > 1 or self.flipped:
            return self.step_s / 2      # no scaling to trust: halve and check again
        target = self.step_s * (self.tolerance / worst[1]) ** (1 / self.order)
        return self.step_s / 2 ** max(1, math.ceil(math.log2(self.step_s / target)))

    def sentence(self) -> str:
        """'step fine (σ changes 0.3 % from 1 ms to 0.5 ms)' or '**step too coarse**: …'."""
        worst, ch = self.worst(), self.changes
        span = f"from {_ms(self.step_s)} to {_ms(self.step_s / 2)}"
        if self.same_jackknife:
            return (f"step fine (jackknifed at {_ms(self.step_s)} and at "
                    f"{_ms(self.step_s / 2)}{self.where}: the verdict does not depend on the "
                    "step)")
        shown = ([GROWTH_RATE.name] if GROWTH_RATE.name in ch else []) + (
            [worst[0]] if worst and worst[0] != GROWTH_RATE.name else [])
        what = (", ".join(f"{self.compared[k][0]} changes {_pct(ch[k])}" for k in shown)
                + f" {span}{self.where}"
                if shown else f"no number to compare {span}{self.where}")
        flip = (f"; the verdict flips from {self.word_h} to {self.word_half}"
                if self.flipped else "")
        outside = [self.compared[k][0] for k in shown if not self.asymptotic(k)]
        if outside and not self.fine and not self.flipped:
            flip += (f"; {', '.join(outside)} not in the asymptotic range of the step (no "
                     "h → 0 estimate)")
        if self.fine:
            return f"step fine ({what})"
        return (f"**step too coarse**: {what}{flip} — use --step "
                f"{_ms(self.suggested_step_s())}" + (" and check again (or --step auto)"
                                                      if self.flipped or
                                                      (worst and worst[1] > 1) else ""))

    def as_dict(self) -> dict:
        return {"step_s": self.step_s, "half_step_s": self.step_s / 2, "order": self.order,
                "tolerance": self.tolerance, "at_h": self.at_h, "at_half": self.at_half,
                "verdict_h": self.word_h, "verdict_half": self.word_half,
                "changes": self.changes, "extrapolated": self.extrapolated,
                "not_asymptotic": [k for k in self.changes if not self.asymptotic(k)],
                "same_jackknife": self.same_jackknife, "flipped": self.flipped, "fine": self.fine, "sentence": self.sentence()}


def _finite(x) -> bool:
    return x is not None and math.isfinite(x)


def _pct(change: float) -> str:
    return f"{change:.2%}" if change < 10 else "more than 1000 %"


def _ms(h_s: float) -> str:
    return f"{h_s * 1e3:g} ms"


def numbers_of(run) -> dict:
    """The compared numbers of a :class:`~cosim.analysis.verdict_run.BusRun`."""
    return trace_numbers(run.outcome.data(), run.verdict)


def trace_numbers(data, v) -> dict:
    """The compared numbers of a bus trace ``data`` (label -> array, full rate) and its
    verdict ``v`` (None: no verdict): σ, f, peak θ, peak torque, peak line pressure."""
    import numpy as np

    from ..bus.interface import JOINT, JOINT_TORQUE, VEHICLE_THETA
    judged = v is not None and v.word != "undetermined"
    out = {GROWTH_RATE.name: v.growth_rate_per_s if judged else None,
           "frequency_hz": (v.frequency_hz or None) if judged else None}
    if VEHICLE_THETA in data and len(data[VEHICLE_THETA]):
        out["peak_theta_deg"] = float(np.degrees(np.max(np.abs(data[VEHICLE_THETA]))))
    torque = JOINT_TORQUE if JOINT_TORQUE in data else next(
        (k for k in data if k.startswith(f"{JOINT}.") and k.endswith("torque_nm")), None)
    if torque is not None and len(data[torque]):
        out["peak_torque_nm"] = float(np.max(np.abs(data[torque])))
    pressures = [f"{JOINT}.{p}" for p in ("p_x_pa", "p_y_pa") if f"{JOINT}.{p}" in data]
    if pressures:                           # the joint's line pressures, where it has them
        out["peak_pressure_bar"] = max(float(np.max(data[p])) for p in pressures) / 1e5
    return out


def judged_at(opts) -> tuple[dict, str]:
    """(the compared numbers, the verdict word) of the bus run of ``opts``, no files; in a
    fresh process when an FMU allows one instance per process (a PythonFMU joint), as the
    case pool runs such cases, so that a second run of the case is never an error."""
    from ..master import needs_fresh_process, run_cases
    if needs_fresh_process([opts.joint_fmu, opts.vehicle_fmu]):
        (res,) = run_cases(_judged_here, [opts], jobs=1, fresh=True)
        if isinstance(res, BaseException):
            raise res
        return res
    return _judged_here(opts)


def _judged_here(opts) -> tuple[dict, str]:
    """The run of ``opts`` (no files) and its verdict, as ``buscosim run`` judges it."""
    from ..bus.run import execute_plan, plan_bus
    from .verdict import judge_outcome
    outcome = execute_plan(plan_bus(opts))
    v, word, _ = judge_outcome(outcome, opts.gust_at_s if opts.gust_n else None)
    return trace_numbers(outcome.data(), v), word


def half_step(opts):
    """``opts`` at h/2, sampled at the instants the run at h records (decimation × 2): at
    every step of the h run by default (compare's cases are recorded at every step), so the
    peaks are compared at the same instants and only the step differs."""
    return dataclasses.replace(opts, step_s=opts.step_s / 2, decimation=opts.decimation * 2)


def check_at_half(opts, run, tolerance: float = STEP_TOLERANCE) -> StepCheck:
    """The step check of the bus run ``run`` of ``opts``: the case again at h/2 (no files)."""
    half, word = judged_at(half_step(opts))
    return StepCheck(opts.step_s, coupling_order(opts.algorithm, opts.extrapolate),
                     numbers_of(run), half, run.word, word, tolerance)


def finest_step(opts) -> tuple[float | None, str]:
    """The finest step the FMUs of ``opts`` take, and which says so: a co-simulation FMU
    that cannot vary its communication step (canHandleVariableCommunicationStepSize false)
    and states a default step is stepped in multiples of it (None, '': no limit)."""
    from ..master import load_model_info
    finest, who = None, ""
    for path in (opts.joint_fmu, opts.vehicle_fmu):
        info = load_model_info(path)
        if not info.model_exchange and info.default_step_s and \
                not info.capabilities.get("canHandleVariableCommunicationStepSize"):
            if finest is None or info.default_step_s > finest:
                finest, who = info.default_step_s, info.path.name
    return finest, who


def half_step_problem(opts) -> str | None:
    """Why the case of ``opts`` cannot be checked at h/2 (an FMU that takes only multiples
    of its own step), or None."""
    finest, who = finest_step(opts)
    if _allowed(opts.step_s / 2, finest):
        return None
    return (f"--step-check: {who} takes only multiples of its own step {finest:g} s "
            "(canHandleVariableCommunicationStepSize false), so h/2 = "
            f"{opts.step_s / 2:g} s cannot be run; check at --step {2 * opts.step_s:g}")


def _allowed(h_s: float, finest: float | None) -> bool:
    if finest is None:
        return True
    ratio = h_s / finest
    return ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) < 1e-9


def auto_step(opts, tolerance: float = STEP_TOLERANCE) -> tuple[float, list, str]:
    """``--step auto``: the largest 1 ms × 2^-k whose numbers change by less than
    ``tolerance`` when halved; (the step, the checks made, coarsest first, and what limited
    the search: '' or the FMU whose own step forbids a finer one). Each halving reuses the
    finer run of the previous check."""
    finest, who = finest_step(opts)
    checks, h = [], AUTO_BASE_S
    if not _allowed(h, finest):
        h = finest                     # the FMU's own step, checked against nothing finer
    coarse = judged_at(dataclasses.replace(opts, step_s=h, decimation=1))
    for _ in range(AUTO_HALVINGS):
        if not _allowed(h / 2, finest):
            return h, checks, (f"{who} takes multiples of its own step {finest:g} s "
                               "(canHandleVariableCommunicationStepSize false): no finer step "
                               "to check against")
        fine = judged_at(dataclasses.replace(opts, step_s=h / 2, decimation=1))
        check = StepCheck(h, coupling_order(opts.algorithm, opts.extrapolate),
                          coarse[0], fine[0], coarse[1], fine[1], tolerance)
        checks.append(check)
        if check.fine:
            return h, checks, ""
        h, coarse = h / 2, fine
    return h, checks, f"no step down to {_ms(h)} passed"


def auto_sentence(h_s: float, checks, limit: str) -> str:
    """What ``--step auto`` says of its choice: the step, each check made, what limited it."""
    return (f"--step auto: {_ms(h_s)} ("
            + "; ".join([f"{_ms(c.step_s)}: {c.sentence()}" for c in checks]
                        + ([limit] if limit else [])) + ")")
