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

from .verdict import MARGINAL_PER_S

#: the default tolerance of a step check: a number may change by 1 % from h to h/2
STEP_TOLERANCE = 0.01
#: the steps ``--step auto`` tries: 1 ms × 2^-k, k = 0 … AUTO_HALVINGS
AUTO_BASE_S, AUTO_HALVINGS = 1e-3, 6

#: what is compared: key -> (words in the verdict, unit, floor of its relative scale)
NUMBERS = {"growth_rate_per_s": ("σ", "1/s", MARGINAL_PER_S),
           "frequency_hz": ("f", "Hz", 1e-3),
           "peak_theta_deg": ("peak θ", "deg", 1e-6),
           "peak_torque_nm": ("peak torque", "N m", 1e-3),
           "peak_pressure_bar": ("peak pressure", "bar", 1e-3)}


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
        """key -> Richardson's h → 0 estimate from h and h/2."""
        k = 2 ** self.order - 1
        return {key: self.at_half[key] + (self.at_half[key] - self.at_h[key]) / k
                for key in self.changes}

    @property
    def flipped(self) -> bool:
        """The verdict word differs between h and h/2."""
        return self.word_h != self.word_half

    @property
    def fine(self) -> bool:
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
        shown = (["growth_rate_per_s"] if "growth_rate_per_s" in ch else []) + (
            [worst[0]] if worst and worst[0] != "growth_rate_per_s" else [])
        what = (", ".join(f"{self.compared[k][0]} changes {_pct(ch[k])}" for k in shown)
                + f" {span}{self.where}"
                if shown else f"no number to compare {span}{self.where}")
        flip = (f"; the verdict flips from {self.word_h} to {self.word_half}"
                if self.flipped else "")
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
                "flipped": self.flipped, "fine": self.fine, "sentence": self.sentence()}


def _finite(x) -> bool:
    return x is not None and math.isfinite(x)


def _pct(change: float) -> str:
    return f"{change:.2%}" if change < 10 else "more than 1000 %"


def _ms(h_s: float) -> str:
    return f"{h_s * 1e3:g} ms"


def numbers_of(run) -> dict:
    """The compared numbers of a :class:`~cosim.analysis.verdict_run.BusRun`."""
    import numpy as np

    from ..bus.interface import JOINT, JOINT_TORQUE, VEHICLE_THETA
    data = run.outcome.data()
    v = run.verdict
    out = {"growth_rate_per_s": v.growth_rate_per_s if v else None,
           "frequency_hz": (v.frequency_hz or None) if v else None}
    if VEHICLE_THETA in data and len(data[VEHICLE_THETA]):
        out["peak_theta_deg"] = float(np.degrees(np.max(np.abs(data[VEHICLE_THETA]))))
    if JOINT_TORQUE in data and len(data[JOINT_TORQUE]):
        out["peak_torque_nm"] = float(np.max(np.abs(data[JOINT_TORQUE])))
    pressures = [f"{JOINT}.{p}" for p in ("p_x_pa", "p_y_pa") if f"{JOINT}.{p}" in data]
    if pressures:                           # the joint's line pressures, where it has them
        out["peak_pressure_bar"] = max(float(np.max(data[p])) for p in pressures) / 1e5
    return out


def half_step(opts):
    """``opts`` at h/2, its trace sampled at the same times as at h (decimation × 2)."""
    return dataclasses.replace(opts, step_s=opts.step_s / 2, decimation=opts.decimation * 2)


def check_at_half(opts, run, tolerance: float = STEP_TOLERANCE) -> StepCheck:
    """The step check of the bus run ``run`` of ``opts``: the case again at h/2 (no files)."""
    from .verdict_run import run_with_verdict
    half = run_with_verdict(half_step(opts))
    return StepCheck(opts.step_s, coupling_order(opts.algorithm, opts.extrapolate),
                     numbers_of(run), numbers_of(half), run.word, half.word, tolerance)


def finest_step(opts) -> tuple[float | None, str]:
    """The finest step the FMUs of ``opts`` take, and which says so: a co-simulation FMU
    that cannot vary its communication step (canHandleVariableCommunicationStepSize false)
    and states a default step is stepped in multiples of it (None, '': no limit)."""
    from ..master import load_model_info
    finest, who = None, ""
    for path in (opts.joint_fmu, opts.vehicle_fmu):
        info = load_model_info(path)
        if info.interface == "co-simulation" and info.default_step_s and \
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
    from .verdict_run import run_with_verdict
    finest, who = finest_step(opts)
    checks, h = [], AUTO_BASE_S
    if not _allowed(h, finest):
        h = finest                     # the FMU's own step, checked against nothing finer
    coarse = run_with_verdict(dataclasses.replace(opts, step_s=h))
    for _ in range(AUTO_HALVINGS):
        if not _allowed(h / 2, finest):
            return h, checks, (f"{who} takes multiples of its own step {finest:g} s "
                               "(canHandleVariableCommunicationStepSize false): no finer step "
                               "to check against")
        fine = run_with_verdict(dataclasses.replace(opts, step_s=h / 2))
        check = StepCheck(h, coupling_order(opts.algorithm, opts.extrapolate),
                          numbers_of(coarse), numbers_of(fine), coarse.word, fine.word,
                          tolerance)
        checks.append(check)
        if check.fine:
            return h, checks, ""
        h, coarse = h / 2, fine
    return h, checks, f"no step down to {_ms(h)} passed"
