"""Modal identification of a free response: y(t) as a sum of damped modes (matrix pencil).

After the excitation, θ(t) of the bus is a sum of its modes, y(t) = Σ_k r_k e^{s_k t}, with
s_k = σ_k ± jω_k; the least-damped one (the largest σ) decides stability. The matrix pencil
method (Hua & Sarkar 1990) finds the s_k from the samples alone: the Hankel matrix of a sum
of M exponentials has rank M; its leading right singular vectors, shifted by one sample,
are related by a matrix whose eigenvalues are z_k = e^{s_k Δt}. The amplitudes follow by
least squares. A slowly decaying offset is a real mode like any other; a constant offset
(the equilibrium the bus settles to, e.g. held by seal friction) is a mode with σ ≈ 0 and
a small amplitude, told apart from a marginal mode by that amplitude.

The trace is block-averaged to a few hundred samples first: the mean over q samples of a
sum of exponentials is a sum of the same exponentials (each scaled by a constant), so the
poles are unchanged while the fast content (the hydraulics, the step's ripple) is filtered.

What is reported for each fit: every mode (σ, f, amplitude: its largest |contribution| over
the window, in the unit of y), the least-damped *significant* mode, the fit's residual, the
window's length in periods, the dominant amplitude over the numerical floor, and the
spread of σ between the whole window and its later part (the fit's own uncertainty, which
also holds the amplitude dependence of a nonlinear joint).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ..bus.metrics import GROWTH_RATE

#: the block-averaged trace holds at most this many samples (the SVD of its Hankel matrix
#: costs O(N³); 400 samples resolve 60 s at 6.7 Hz, ten samples per period at 0.67 Hz and
#: five at the fastest bus modes, 1.3 Hz; noise-free poles do not need more)
MAX_SAMPLES = 400
#: and at most this rate [Hz] (the bus's modes lie below 3 Hz)
MAX_RATE_HZ = 50.0
#: the fewest samples a window must hold to be identified
MIN_SAMPLES = 24
#: the most modes (a conjugate pair counts two) fitted to a window
MAX_ORDER = 12
#: singular values below this fraction of the largest are noise (the order's cut-off)
SINGULAR_TOL = 1e-7
#: a mode whose contribution's rms over the window is below this fraction of the window's
#: rms |y| is too small to decide anything (the least-damped mode is chosen among the
#: others): a growth that bends near the window's end (a nonlinear joint) adds a fast term
#: of 1 % of the peak at the very end, 0.8 % of the motion's rms (joint D,
#: front_empty_trailer_full, 80 km/h: +1.06 1/s beside the mode's +0.188)
SIGNIFICANT_FRACTION = 0.01
#: a non-oscillatory mode with |σ| below MARGINAL_PER_S and an amplitude below this
#: fraction of the peak is the constant offset the motion settles to (the new equilibrium),
#: not a marginal mode
OFFSET_FRACTION = 0.05
#: |σ| below this is "marginal" [1/s]: a 30 s window after the gust resolves about ±0.01 1/s
MARGINAL_PER_S = 0.01
#: oscillatory poles closer in frequency than this fraction of the window's resolution
#: (1/T) are one mode whose σ bends with its amplitude (:func:`_one_per_frequency`)
SAME_FREQUENCY_FRACTION = 0.1
#: an oscillatory mode needs at least this many periods in the window to be told from a
#: piece of a slower motion
MIN_PERIODS = 0.75
#: ... unless its amplitude changes by this factor within the window (decisive alone)
DECISIVE_CHANGE = 10.0
#: the dominant mode's amplitude must exceed the fit's rms residual this many times
FLOOR_MARGIN = 10.0
#: the slowest oscillation of interest [Hz] (the bus's modes: 0.1 … 1 Hz); a pair slower
#: than the window resolves, in a window long enough for this, is a drift
SLOWEST_MODE_HZ = 0.05
#: the largest relative rms residual of a fit that is trusted
MAX_RESIDUAL = 0.05


@dataclass(frozen=True)
class Mode:
    """One identified mode: e^{σt} (non-oscillatory) or e^{σt} cos(2πft + φ)."""

    growth_rate_per_s: float      # growth rate σ [1/s] (> 0 grows)
    frequency_hz: float     # f ≥ 0 [Hz]; 0 for a non-oscillatory mode
    amplitude: float        # its largest |contribution| over the window [unit of y]
    #: the rms of its contribution over the window's rms of y: how much of the motion it is
    share: float = 1.0

    @property
    def oscillatory(self) -> bool:
        return self.frequency_hz > 0

    def as_dict(self) -> dict:
        return {GROWTH_RATE.name: self.growth_rate_per_s, "frequency_hz": self.frequency_hz,
                "amplitude": self.amplitude, "share": self.share}


@dataclass(frozen=True)
class ModalFit:
    """The modes of one window and how far the fit can be trusted."""

    modes: tuple            # every identified Mode, least damped first
    dominant: Mode | None   # the least-damped significant mode; None: undetermined
    offset: Mode | None     # the constant offset the motion settles to, if any
    residual: float         # rms residual of the fit over the window's rms |y|
    t_start_s: float
    t_end_s: float
    peak: float             # the window's largest |y|
    floor: float            # the numerical floor: the residual's rms [unit of y]
    sigma_spread_per_s: float   # |σ(whole window) − σ(its later part)| of the dominant mode
    reason: str = ""        # why undetermined ('' when a dominant mode was found)

    @property
    def window_s(self) -> float:
        return self.t_end_s - self.t_start_s

    @property
    def periods(self) -> float | None:
        """The window's length in periods of the dominant mode (None: non-oscillatory)."""
        d = self.dominant
        return self.window_s * d.frequency_hz if d is not None and d.oscillatory else None

    @property
    def amplitude_over_floor(self) -> float:
        d = self.dominant
        if d is None:
            return 0.0
        return d.amplitude / self.floor if self.floor > 0 else math.inf

    def confidence(self) -> dict:
        """The numbers that say how far the dominant mode can be trusted."""
        return {"residual": self.residual, "window_s": self.window_s, "periods": self.periods,
                "amplitude_over_floor": (None if math.isinf(self.amplitude_over_floor)
                                         else self.amplitude_over_floor),
                "sigma_spread_per_s": self.sigma_spread_per_s}


def identify_modes(t, y) -> ModalFit:
    """The modes of the samples ``y`` at times ``t`` [s] (any grid; resampled uniformly)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    peak = float(np.max(np.abs(y))) if len(y) else 0.0
    if len(y) < MIN_SAMPLES or not np.all(np.isfinite(y)):
        return _undetermined(t, y, peak, f"the window holds {len(y)} samples")
    if peak == 0.0:
        return _undetermined(t, y, peak, "nothing moved (|y| = 0 in the window)")
    tu, yu = _uniform(t, y)
    if len(yu) < MIN_SAMPLES:
        return _undetermined(t, y, peak, f"the window holds {len(yu)} samples")
    modes, residual_rms = _pencil(tu, yu)
    rms = float(np.sqrt(np.mean(yu ** 2)))
    offset = _offset(modes, peak)
    dominant = _dominant(modes, peak, offset, float(tu[-1] - tu[0]))
    dominant = _unresolved_as_drift(dominant, float(t[-1] - t[0]))
    spread = _spread(tu, yu, dominant)
    fit = ModalFit(tuple(modes), dominant, offset, residual_rms / rms if rms else 0.0,
                   float(t[0]), float(t[-1]), peak, residual_rms, spread)
    reason = _doubt(fit)
    if reason:
        return _replace(fit, dominant=None, reason=reason)
    return fit


def _undetermined(t, y, peak, reason) -> ModalFit:
    t0 = float(t[0]) if len(t) else 0.0
    t1 = float(t[-1]) if len(t) else 0.0
    return ModalFit((), None, None, math.nan, t0, t1, peak, 0.0, math.nan, reason)


def _replace(fit: ModalFit, **kw) -> ModalFit:
    import dataclasses
    return dataclasses.replace(fit, **kw)


def _uniform(t, y):
    """Block means of ``y`` on a uniform grid of at most MAX_SAMPLES samples."""
    dt = float(np.median(np.diff(t)))
    if dt <= 0:
        return t[:0], y[:0]
    if np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:      # not uniform: interpolate first
        n = int(math.floor((t[-1] - t[0]) / dt)) + 1
        tt = t[0] + dt * np.arange(n)
        y, t = np.interp(tt, t, y), tt
    span = t[-1] - t[0]
    rate = min(MAX_RATE_HZ, (MAX_SAMPLES - 1) / span) if span > 0 else MAX_RATE_HZ
    q = max(1, int(math.floor(1.0 / (rate * dt))))
    n = len(y) // q
    blocks = y[: n * q].reshape(n, q)
    return t[0] + dt * (q * np.arange(n) + (q - 1) / 2), blocks.mean(axis=1)


def _pencil(t, y):
    """The modes of uniformly sampled ``y`` (least damped first) and the fit's rms residual."""
    with _one_blas_thread():
        return _pencil_here(t, y)


def _one_blas_thread():
    """A context of one BLAS thread: the matrices are small, and the processes of a study
    run side by side on every core (OpenBLAS's threads oversubscribed them 20-fold)."""
    global _CONTROLLER
    if _CONTROLLER is None:
        from threadpoolctl import ThreadpoolController
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")


_CONTROLLER = None


def right_factor(a):
    """The triangular R of ``a = QR`` (``a`` tall): the same singular values and right
    singular vectors as ``a``, without forming the left ones the pencil does not use (for
    400 samples 3.2 instead of 4.1 ms). LAPACK's SVD of so tall a matrix goes through this
    factor itself: with numpy's OpenBLAS the vectors are the same to the bit."""
    return np.linalg.qr(a, mode="r")


def _pencil_here(t, y):
    dt = t[1] - t[0]
    n = len(y)
    pencil = n // 3
    hankel = np.lib.stride_tricks.sliding_window_view(y, pencil + 1)
    _, sv, vh = np.linalg.svd(right_factor(hankel), full_matrices=False)
    order = int(min(MAX_ORDER, np.count_nonzero(sv > SINGULAR_TOL * sv[0])))
    v = vh[:order].conj().T
    z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:])
    z = z[np.abs(z) > 1e-12]
    s = np.log(z.astype(complex)) / dt
    basis = np.exp(np.outer(t - t[0], s))
    r, *_ = np.linalg.lstsq(basis, y.astype(complex), rcond=None)
    terms = basis * r
    residual = float(np.sqrt(np.mean(np.abs(terms.sum(axis=1) - y) ** 2)))
    rms = float(np.sqrt(np.mean(y ** 2))) or 1.0
    span = t[-1] - t[0]
    modes = []
    for sk, rk, term in zip(s, r, terms.T):
        if sk.imag < -1e-9 * max(1.0, abs(sk)):
            continue                          # the conjugate of a pair counted once
        pair = 2.0 if sk.imag > 1e-9 * max(1.0, abs(sk)) else 1.0
        largest = pair * abs(rk) * max(1.0, math.exp(sk.real * span))
        # a pair's real contribution 2 Re(r z^n) has the rms √2 |r z^n|
        share = math.sqrt(pair) * float(np.sqrt(np.mean(np.abs(term) ** 2))) / rms
        modes.append(Mode(float(sk.real), float(sk.imag / (2 * math.pi)), float(largest),
                          share))
    modes.sort(key=lambda m: -m.growth_rate_per_s)
    return modes, residual


def _offset(modes, peak) -> Mode | None:
    """The constant offset among ``modes``: non-oscillatory, |σ| marginal, small."""
    for m in modes:
        if not m.oscillatory and abs(m.growth_rate_per_s) < MARGINAL_PER_S \
                and m.amplitude < OFFSET_FRACTION * peak:
            return m
    return None


def _dominant(modes, peak, offset, span_s: float) -> Mode | None:
    """The least-damped significant mode, among the representatives of :func:`_one_per_frequency`."""
    for m in _one_per_frequency(modes, span_s):        # least damped first
        if m is not offset and m.share >= SIGNIFICANT_FRACTION:
            return m
    return None


def _one_per_frequency(modes, span_s: float) -> list:
    """The modes with oscillatory ones of one frequency merged into the largest of them.

    A window of T seconds resolves frequencies 1/T apart; two oscillatory poles much closer
    than that (:data:`SAME_FREQUENCY_FRACTION` / T) are one mode whose growth rate changes
    with its amplitude (a nonlinear joint: the pencil writes e^{σ(A) t} as a sum of
    e^{σ_i t} of one frequency); the largest term is the mode, the others its bending.
    """
    tol_hz = SAME_FREQUENCY_FRACTION / span_s if span_s > 0 else 0.0
    kept: list = []
    for m in sorted(modes, key=lambda m: -m.amplitude):
        if m.oscillatory and any(k.oscillatory and abs(k.frequency_hz - m.frequency_hz) < tol_hz
                                 for k in kept):
            continue
        kept.append(m)
    return sorted(kept, key=lambda m: -m.growth_rate_per_s)


def _unresolved_as_drift(d: Mode | None, window_s: float) -> Mode | None:
    """A pair far slower than any mode of the bus, in a window long enough for those: a drift.

    A window that holds MIN_PERIODS of the slowest oscillation of interest
    (:data:`SLOWEST_MODE_HZ`) and still finds a pair of fewer periods has found a motion that
    does not turn within it: a creep (a real mode, often beside the equilibrium's offset),
    whose fitted frequency only shapes the creep. It is non-oscillatory at its σ (joint Bhi,
    full, 80 km/h: +0.0029 1/s where the linear model's real eigenvalue is +0.0058).
    """
    if d is None or not d.oscillatory or d.frequency_hz * window_s >= MIN_PERIODS \
            or window_s < MIN_PERIODS / SLOWEST_MODE_HZ \
            or abs(d.growth_rate_per_s) * window_s >= math.log(DECISIVE_CHANGE):
        return d        # (a pair that decays or grows by orders within the window is resolved)
    return Mode(d.growth_rate_per_s, 0.0, d.amplitude, d.share)


def _spread(t, y, dominant) -> float:
    """|σ| difference of the dominant mode between the window and its later two thirds."""
    if dominant is None:
        return math.nan
    cut = len(y) // 3
    if len(y) - cut < MIN_SAMPLES:
        return math.nan
    later, _ = _pencil(t[cut:], y[cut:])
    candidates = [m for m in later if m.share >= SIGNIFICANT_FRACTION] or later
    if not candidates:
        return math.nan
    best = min(candidates, key=lambda m: abs(complex(m.growth_rate_per_s, 2 * math.pi * m.frequency_hz)
                                             - complex(dominant.growth_rate_per_s,
                                                       2 * math.pi * dominant.frequency_hz)))
    return abs(best.growth_rate_per_s - dominant.growth_rate_per_s)


def _doubt(fit: ModalFit) -> str:
    """Why the dominant mode of ``fit`` cannot decide ('' when it can)."""
    d = fit.dominant
    if d is None:
        return "no mode carries 1 % of the motion (rms)"
    if fit.residual > MAX_RESIDUAL:
        return (f"the modes fit the window only to {fit.residual:.0%} (rms): not a free "
                "response of a few modes")
    if d.amplitude < FLOOR_MARGIN * fit.floor:
        return (f"the least-damped mode ({d.amplitude:.3g}) is within {FLOOR_MARGIN:g}× the "
                f"fit's residual ({fit.floor:.3g}): the motion is too small to decide")
    grew = abs(d.growth_rate_per_s) * fit.window_s          # ln of its change over the window
    if d.oscillatory and fit.periods < MIN_PERIODS and grew < math.log(DECISIVE_CHANGE):
        return (f"the window holds {fit.periods:.2f} periods of the {d.frequency_hz:.3g} Hz "
                f"mode (at least {MIN_PERIODS:g} needed: use a longer --stop-time)")
    spread = fit.sigma_spread_per_s
    if math.isfinite(spread) and spread > MARGINAL_PER_S and abs(d.growth_rate_per_s) < spread:
        return (f"σ = {d.growth_rate_per_s:+.4f} 1/s changes by {spread:.4f} 1/s within the window: "
                "its sign is not decided")
    return ""
