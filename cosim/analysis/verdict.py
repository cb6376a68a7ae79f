"""Verdicts from traces: oscillatory / divergent / stable, with growth rate and frequency.

After the excitation, θ(t) of a linear(ised) bus is dominated by its least-stable
mode: A e^{σt} cos(ωt + φ) (oscillatory) or A e^{σt} (real). The extrema of θ
give ω (half a period between a maximum and the next minimum) and σ (slope of
ln|θ| at the extrema); without alternating extrema, σ is the slope of ln|θ|.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


#: extrema below this fraction of the window's largest |θ| are the numerical floor, not the
#: mode: a long decay ends there (fitting it would bend σ towards zero)
FLOOR_FRACTION = 1e-6
#: an extremum below this fraction of its predecessor ends the mode's sequence: what follows
#: is a decay's undershoot, not half a period (successive extrema of a mode with damping ratio
#: ζ fall by exp(-πζ/√(1-ζ²)): below 1 % means ζ > 0.83, reported non-oscillatory)
UNDERSHOOT_FRACTION = 0.01
#: a motion that crosses zero and comes back to at most this fraction of where the window
#: began has clearly decayed: stable, even if less than a period is in the window
DECAYED_FRACTION = 0.2
#: largest residual of a one-mode fit (a fraction of the window's largest |θ|) it is trusted
MODE_FIT_RESIDUAL = 0.05
#: |σ| below this is "marginal" [1/s]: a 30 s window after the gust resolves about ±0.01 1/s
MARGINAL_PER_S = 0.01


class Verdict(NamedTuple):
    kind: str                 # 'oscillatory', 'divergent', 'stable' or 'undetermined'
    growth_rate_per_s: float  # σ (> 0 grows)
    frequency_hz: float       # 0 for a non-oscillating motion
    n_extrema: int

    @property
    def mode(self) -> str | None:
        """'oscillatory' or 'non-oscillatory' (None when undetermined)."""
        if self.kind == "undetermined":
            return None
        return "oscillatory" if self.frequency_hz else "non-oscillatory"

    @property
    def marginal(self) -> bool:
        """|σ| < :data:`MARGINAL_PER_S`: the word holds, but the bus is near its limit."""
        return self.kind != "undetermined" and abs(self.growth_rate_per_s) < MARGINAL_PER_S


def _extrema(t, y):
    dy = np.diff(y)
    idx = np.nonzero((dy[:-1] > 0) & (dy[1:] <= 0) | (dy[:-1] < 0) & (dy[1:] >= 0))[0] + 1
    # refine each extremum with a parabola through its neighbours
    out = []
    for i in idx:
        y0, y1, y2 = y[i - 1], y[i], y[i + 1]
        den = y0 - 2 * y1 + y2
        off = 0.5 * (y0 - y2) / den if den else 0.0
        h = t[i + 1] - t[i]
        out.append((t[i] + off * h, y1 - 0.25 * (y0 - y2) * off))
    return out


def verdict(t, theta, t_from: float, growth_tol_per_s: float = 1e-3,
            amplitude_limit: float | None = None) -> Verdict:
    """Classify θ(t) for t ≥ ``t_from`` (after the gust and the fast transients).

    With ``amplitude_limit`` [rad] the window ends where |θ| first exceeds it (the
    linear regime of a growing motion), if at least three extrema lie before. The
    window also ends where the mode's sequence of extrema ends (:func:`_mode_extrema`:
    the numerical floor, or a decay's undershoot).
    """
    t, y = _window(np.asarray(t, float), np.asarray(theta, float), t_from, amplitude_limit)
    if len(t) < 5 or not np.all(np.isfinite(y)) or np.max(np.abs(y)) == 0:
        return Verdict("stable", 0.0, 0.0, 0)
    ext, t_end = _mode_extrema(t, y)
    if t_end is not None:
        t, y = t[t <= t_end], y[t <= t_end]
    alternating = all(np.sign(a[1]) != np.sign(b[1]) for a, b in zip(ext, ext[1:]))
    if len(ext) >= 3 and alternating:
        te = np.array([e[0] for e in ext])
        sigma = float(np.polyfit(te, np.log(np.abs([e[1] for e in ext])), 1)[0])
        kind = "oscillatory" if sigma > growth_tol_per_s else "stable"
        return Verdict(kind, sigma, float(1.0 / (2 * np.mean(np.diff(te)))), len(te))
    if len(ext) == 2 and alternating:                                  # half a period
        return _half_period(ext[0], ext[1], growth_tol_per_s)
    nonzero = y[np.abs(y) > 1e-9 * np.max(np.abs(y))]
    crossings = int(np.count_nonzero(np.sign(nonzero[1:]) != np.sign(nonzero[:-1])))
    if len(ext) <= 1 and crossings:
        return _less_than_a_period(t, y, ext, growth_tol_per_s)
    mag = np.abs(y)
    keep = mag > FLOOR_FRACTION * mag.max()
    sigma = float(np.polyfit(t[keep], np.log(mag[keep]), 1)[0])
    if sigma > growth_tol_per_s and crossings >= 2:
        # growing through zero again and again, extrema distorted (nonlinear near the limit)
        return Verdict("oscillatory", sigma, crossings / (2 * (t[-1] - t[0])), len(ext))
    kind = "divergent" if sigma > growth_tol_per_s else "stable"
    return Verdict(kind, sigma, 0.0, len(ext))


def _window(t, y, t_from, amplitude_limit):
    sel = t >= t_from
    t, y = t[sel], y[sel]
    if amplitude_limit is not None and len(y):
        over = np.nonzero(np.abs(y) > amplitude_limit)[0]
        if over.size and len(_extrema(t[: over[0]], y[: over[0]])) >= 3:
            t, y = t[: over[0]], y[: over[0]]
    return t, y


def _mode_extrema(t, y):
    """The extrema of the window's mode and the time its sequence ends (None: at the end).

    The sequence ends before the first extremum below :data:`FLOOR_FRACTION` of the largest
    |θ| before it (the noise a decay ends in; a growth from far below is no floor), and at
    the zero crossing before an extremum below
    :data:`UNDERSHOOT_FRACTION` of its predecessor (the window's first |θ| when it opens
    falling): a decay with a tiny undershoot stays one non-oscillatory decay.
    """
    peak_so_far = np.maximum.accumulate(np.abs(y))
    previous = abs(y[0]) if abs(y[1]) < abs(y[0]) else None
    kept = []
    for te, ye in _extrema(t, y):
        if ye == 0:
            continue
        if abs(ye) < FLOOR_FRACTION * peak_so_far[min(np.searchsorted(t, te), len(t) - 1)]:
            return kept, te
        if previous is not None and abs(ye) < UNDERSHOOT_FRACTION * previous:
            before = np.nonzero((t < te)[1:] & (np.sign(y[1:]) != np.sign(y[:-1])))[0]
            return kept, float(t[before[-1]]) if before.size else te
        kept.append((te, ye))
        previous = abs(ye)
    return kept, None


def _half_period(first, second, growth_tol_per_s) -> Verdict:
    (t1, y1), (t2, y2) = first, second
    sigma = float(np.log(abs(y2) / abs(y1)) / (t2 - t1))
    kind = "oscillatory" if sigma > growth_tol_per_s else "stable"
    return Verdict(kind, sigma, float(1.0 / (2 * (t2 - t1))), 2)


def _fit_one_mode(t, y, guess: Verdict) -> Verdict:
    """σ and f of A e^{σt} cos(ωt + φ) fitted to the window by least squares, from ``guess``
    (half a period from the window's start, biased when the window does not open on the
    peak); the guess stands when the fit fails or leaves more than :data:`MODE_FIT_RESIDUAL`."""
    from scipy.optimize import curve_fit

    def mode(tt, a, sigma, omega, phase):
        return a * np.exp(sigma * (tt - t[0])) * np.cos(omega * (tt - t[0]) + phase)
    scale = float(np.max(np.abs(y)))
    try:
        p, _ = curve_fit(mode, t, y / scale, p0=[y[0] / scale, guess.growth_rate_per_s,
                                                 2 * np.pi * guess.frequency_hz, 0.0])
    except (RuntimeError, ValueError):
        return guess
    worst = float(np.max(np.abs(mode(t, *p) - y / scale)))
    if not np.all(np.isfinite(p)) or worst > MODE_FIT_RESIDUAL or p[1] >= 0 or p[2] <= 0:
        return guess
    return Verdict(guess.kind, float(p[1]), float(p[2] / (2 * np.pi)), guess.n_extrema)


def _less_than_a_period(t, y, ext, growth_tol_per_s) -> Verdict:
    """θ crosses zero, but the window holds less than half a period between extrema."""
    n = max(1, len(y) // 10)
    early, late = np.max(np.abs(y[:n])), np.max(np.abs(y[-n:]))
    if late > 100 * early:                # only a growth by orders of magnitude is decisive
        return Verdict("divergent", float(np.log(late / early) / (t[-1] - t[0])), 0.0, len(ext))
    first = int(np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0][0]) + 1
    peak = int(np.argmax(np.abs(y[:first])))
    if peak < n and ext and ext[0][0] > t[first] and \
            abs(ext[0][1]) < DECAYED_FRACTION * abs(y[peak]):
        # the window opens on its largest |θ|, and the swing through zero comes back to a
        # fraction of it: a clearly damped return; σ and f of the one mode that fits it
        return _fit_one_mode(t, y, _half_period((t[peak], y[peak]), ext[0], growth_tol_per_s))
    if late < early / 100:
        # an (over)damped decay by two orders of magnitude that creeps through zero at
        # the end: stable; σ from ln|θ| before the first crossing
        mag = np.abs(y[:first])
        keep = mag > 1e-3 * mag.max()
        if np.count_nonzero(keep) >= 5:
            sigma = float(np.polyfit(t[:first][keep], np.log(mag[keep]), 1)[0])
            if sigma < 0:
                return Verdict("stable", sigma, 0.0, len(ext))
    return Verdict("undetermined", float("nan"), 0.0, len(ext))


def run_words(status: str, reason: str, v: Verdict | None, at_s: float | None) -> tuple[str, str]:
    """(word, sentence) of a bus run, the same in every output of every command.

    word: 'stable', 'unstable', 'jackknifed', 'undetermined' or 'failed'.
    """
    if status == "terminated" and "jackknif" in reason:
        return "jackknifed", f"jackknifed at t = {at_s:.2f} s (|theta| beyond the vehicle's limit)"
    if status == "interrupted":
        return "interrupted", f"interrupted at t = {at_s:.6g} s (the trace so far is written)"
    if status not in ("ok", "terminated"):
        return "failed", f"failed at t = {at_s:.6g} s: {reason}"
    if v is None or v.kind == "undetermined":
        return "undetermined", ("undetermined: the window after the excitation is too short "
                                "for the mode (or there was no excitation)")
    near = (f"; marginal: |σ| < {MARGINAL_PER_S:g} 1/s, close to the stability limit"
            if v.marginal else "")
    if v.kind == "stable":
        return "stable", ("stable" + ("" if v.frequency_hz else " (non-oscillatory)")
                          + f": decay rate {v.growth_rate_per_s:+.4f} 1/s"
                          + (f", frequency {v.frequency_hz:.3f} Hz" if v.frequency_hz else "")
                          + near)
    return "unstable", (f"unstable ({v.kind}): growth rate {v.growth_rate_per_s:+.4f} 1/s"
                        + (f", frequency {v.frequency_hz:.3f} Hz" if v.frequency_hz else "")
                        + near)


def describe(v: Verdict) -> str:
    if v.kind == "undetermined":
        return "undetermined: the window after the excitation is too short for the mode"
    near = "; marginal" if v.marginal else ""
    if v.kind == "oscillatory" or (v.kind == "stable" and v.frequency_hz):
        return (f"{v.kind}: growth rate {v.growth_rate_per_s:+.4f} 1/s, frequency "
                f"{v.frequency_hz:.3f} Hz{near}")
    return f"{v.kind}: growth rate {v.growth_rate_per_s:+.4f} 1/s{near}"
