"""The verdict of a free response: stable / unstable / undetermined, from its least-damped mode.

After the excitation, θ(t) of the bus is a sum of damped modes; :func:`verdict` identifies
them (:mod:`.modes`, the matrix pencil) on one window and judges the least-damped
significant one: unstable when it grows (σ > 0), stable when it decays, undetermined only
when the window or the amplitude cannot decide (the reason is given). The verdict word and
the mode word (oscillatory / non-oscillatory) are separate; "marginal" is a flag on a
verdict whose |σ| is below :data:`MARGINAL_PER_S`.

The window (one rule for every command): from ``t_from`` (the gust's forced part over)
to where |θ| first exceeds :data:`LINEAR_LIMIT_RAD` (a growing motion leaves the linear
regime there), when the part before holds at least :data:`MIN_LINEAR_WINDOW_S`; a motion
that decays below :data:`FLOOR_FRACTION` of its peak ends where it does (what follows is
round-off).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .modes import MARGINAL_PER_S, MIN_SAMPLES, ModalFit, identify_modes
from ..bus.metrics import GROWTH_RATE

__all__ = ["Verdict", "verdict", "run_words", "describe", "MARGINAL_PER_S",
           "LINEAR_LIMIT_RAD", "GROWTH_TOL_PER_S"]

#: |θ| [rad] beyond which the motion is no longer small (the linear regime's bound): the
#: verdict's window ends there, and the joint's convention check reads only below it
LINEAR_LIMIT_RAD = math.radians(1.0)
#: the part of the window below the linear limit must hold this long [s] to be used alone
MIN_LINEAR_WINDOW_S = 2.0
#: samples below this fraction of the window's peak |θ| after it are the numerical floor
FLOOR_FRACTION = 1e-6
#: σ above this is a growth [1/s]; between −this and this the verdict is still the sign's,
#: flagged marginal (|σ| < MARGINAL_PER_S)
GROWTH_TOL_PER_S = 1e-3


@dataclass(frozen=True)
class Verdict:
    """What a free response says: the word, the least-damped mode and the whole fit."""

    word: str                   # 'stable', 'unstable' or 'undetermined'
    growth_rate_per_s: float    # σ of the least-damped mode [1/s] (> 0 grows; NaN: none)
    frequency_hz: float         # its frequency [Hz]; 0 for a non-oscillatory mode
    amplitude_rad: float        # its largest contribution to θ over the window [rad]
    fit: ModalFit | None = None
    reason: str = ""            # why undetermined

    @property
    def mode(self) -> str | None:
        """'oscillatory' or 'non-oscillatory' (None when undetermined)."""
        if self.word == "undetermined":
            return None
        return "oscillatory" if self.frequency_hz else "non-oscillatory"

    @property
    def marginal(self) -> bool:
        """|σ| < :data:`MARGINAL_PER_S`: the word holds, but the bus is near its limit."""
        return self.word != "undetermined" and abs(self.growth_rate_per_s) < MARGINAL_PER_S

    @property
    def modes(self) -> tuple:
        return self.fit.modes if self.fit is not None else ()

    def as_dict(self) -> dict:
        """The verdict's numbers for a sidecar or a study's record (JSON types)."""
        fit = self.fit
        return {"word": self.word, "mode": self.mode, "marginal": self.marginal,
                GROWTH_RATE.name: _num(self.growth_rate_per_s),
                "frequency_hz": _num(self.frequency_hz) if self.word != "undetermined" else None,
                "amplitude_rad": _num(self.amplitude_rad), "reason": self.reason or None,
                "window_s": [fit.t_start_s, fit.t_end_s] if fit else None,
                "modes": [m.as_dict() for m in self.modes],
                "offset": fit.offset.as_dict() if fit and fit.offset else None,
                "confidence": ({k: _num(v) for k, v in fit.confidence().items()}
                               if fit else None)}


def _num(x):
    return None if x is None or not math.isfinite(x) else float(x)


def verdict(t, theta, t_from: float, growth_tol_per_s: float = GROWTH_TOL_PER_S,
            amplitude_limit: float | None = LINEAR_LIMIT_RAD) -> Verdict:
    """Judge θ(t) [rad] for t ≥ ``t_from`` [s] by its least-damped significant mode.

    ``amplitude_limit`` [rad]: the window ends where |θ| first exceeds it (None: no limit);
    see the module's docstring for the window's rule. θ must be the full-rate trace (or a
    uniform sampling fine enough for the modes: ten samples a period or more).
    """
    t, y = window(np.asarray(t, float), np.asarray(theta, float), t_from, amplitude_limit)
    fit = identify_modes(t, y)
    d = fit.dominant
    if d is None:
        reason = fit.reason
        if len(t) < MIN_SAMPLES:
            reason = (f"the window after the excitation (from {t_from:g} s) holds {len(t)} "
                      "samples: use a longer --stop-time")
        return Verdict("undetermined", math.nan, 0.0, math.nan, fit, reason)
    word = "unstable" if d.growth_rate_per_s > growth_tol_per_s else "stable"
    return Verdict(word, d.growth_rate_per_s, d.frequency_hz, d.amplitude, fit)


def window(t, y, t_from: float, amplitude_limit: float | None):
    """The samples the verdict reads (the module's rule)."""
    sel = t >= t_from
    t, y = t[sel], y[sel]
    if not len(y):
        return t, y
    mag = np.abs(y)
    if amplitude_limit is not None:
        over = np.nonzero(mag > amplitude_limit)[0]
        if over.size and t[over[0]] - t[0] >= MIN_LINEAR_WINDOW_S:
            t, y, mag = t[: over[0]], y[: over[0]], mag[: over[0]]
    peak_after = np.maximum.accumulate(mag[::-1])[::-1]     # the largest |θ| from i on
    above = np.nonzero(peak_after >= FLOOR_FRACTION * mag.max())[0]
    if above.size:
        end = above[-1] + 1
        t, y = t[:end], y[:end]
    return t, y


def _mode_words(v: Verdict) -> str:
    return (f"({v.mode}): {'growth' if v.growth_rate_per_s > 0 else 'decay'} rate "
            f"{v.growth_rate_per_s:+.4f} 1/s"
            + (f", frequency {v.frequency_hz:.3f} Hz" if v.frequency_hz else ""))


def run_words(status: str, reason: str, v: Verdict | None, at_s: float | None) -> tuple[str, str]:
    """(word, sentence) of a bus run, the same in every output of every command.

    word: 'stable', 'unstable', 'jackknifed', 'undetermined', 'interrupted' or 'failed'.
    """
    if status == "terminated" and "jackknif" in reason:
        return "jackknifed", f"jackknifed at t = {at_s:.2f} s (|theta| beyond the vehicle's limit)"
    if status == "interrupted":
        return "interrupted", f"interrupted at t = {at_s:.6g} s (the trace so far is written)"
    if status not in ("ok", "terminated"):
        return "failed", f"failed at t = {at_s:.6g} s: {reason}"
    if v is None:
        return "undetermined", "undetermined: there was no excitation to judge"
    return v.word, describe(v)


def describe(v: Verdict) -> str:
    """The verdict in one sentence: 'stable (oscillatory): decay rate -0.1490 1/s, …'."""
    if v.word == "undetermined":
        return f"undetermined: {v.reason}"
    near = (f"; marginal: |σ| < {MARGINAL_PER_S:g} 1/s, close to the stability limit"
            if v.marginal else "")
    return f"{v.word} {_mode_words(v)}{near}"


def judge_outcome(outcome, gust_at_s: float | None) -> tuple:
    """(verdict or None, word, sentence) of a finished bus run's outcome
    (:class:`cosim.bus.run.RunOutcome`; ``gust_at_s``: its gust, None: no gust to judge).

    A short run is judged too: the window then says why it cannot decide (its periods), the
    same words as compare's."""
    from ..bus.scenario import verdict_start_s
    from ..bus.interface import VEHICLE_THETA
    res, v = outcome.result, None
    if gust_at_s is not None and res.status in ("ok", "terminated"):
        data = outcome.data()
        v = verdict(data["time_s"], data[VEHICLE_THETA], verdict_start_s(gust_at_s))
    word, sentence = run_words(res.status, res.reason, v, res.failed_at_s)
    return v, word, sentence
