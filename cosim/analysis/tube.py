"""Does a signal stay within a tube around its reference? The comparison of two traces.

The tube is the one of Modelica's csv-compare and fmpy's ``validate_signal``. At every time t
the allowed band is

    [min y_ref(s) − w, max y_ref(s) + w]   for s in [t − dt, t + dt],

with y_ref interpolated linearly between its samples and w = max(rel · R, abs). R is the
reference's range (max − min over the common time span). A constant reference uses |y_ref|
instead, and a reference that is zero throughout uses 1 (one unit of the signal). The value
tolerance ``rel``/``abs`` allows small differences in level; the time tolerance ``dt`` allows a
shift, e.g. an event one step later. As in both of those tools the run is checked at its own
sample times in the common span: the tube is the reference's, and the run's values are what
it recorded, never interpolated. Within dt of the reference's first and last sample the
reference is continued linearly, so that a run delayed by less than dt passes at the ends.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..master import ConfigError
from .tolerance import DEFAULT_ABS, DEFAULT_DT_S, DEFAULT_REL, Tolerance  # noqa: F401

@dataclass(frozen=True)
class SignalDiff:
    """One signal's comparison. Times in s, deviations in the signal's (reference's) unit.

    ``passed`` is True when every checked point lies in the tube. ``first_violation_s`` is the
    first time outside it (None if there is none). ``max_deviation`` is the largest |y − y_ref|
    at the same instant, at ``max_deviation_at_s``. ``max_excess`` is the furthest a point
    lies outside the tube (0 if none). ``outside_fraction`` is the share of checked points
    outside.
    """

    name: str
    unit: str
    passed: bool
    first_violation_s: float | None
    max_deviation: float
    max_deviation_at_s: float
    max_excess: float
    outside_fraction: float
    band: float
    reference_range: float
    span_s: tuple[float, float]
    points: int

    def as_dict(self) -> dict:
        return {"signal": self.name, "unit": self.unit,
                "result": "pass" if self.passed else "fail",
                "first_violation_s": self.first_violation_s,
                "max_deviation": self.max_deviation,
                "max_deviation_at_s": self.max_deviation_at_s,
                "max_excess": self.max_excess, "outside_fraction": self.outside_fraction,
                "band": self.band, "reference_range": self.reference_range,
                "span_s": list(self.span_s), "points": self.points}


@dataclass(frozen=True)
class Tube:
    """The evaluated tube of one signal: check times, the band and the run there."""

    time_s: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    reference: np.ndarray
    run: np.ndarray
    band: float
    reference_range: float

    @property
    def outside(self) -> np.ndarray:
        """Points not in the band; a run value that is no number (NaN) is outside."""
        return ~((self.run >= self.lower) & (self.run <= self.upper))


def band_width(y_ref: np.ndarray, tol: Tolerance) -> tuple[float, float]:
    """(w, R): the value half-width of the tube and the range it is relative to."""
    lo, hi = float(np.min(y_ref)), float(np.max(y_ref))
    span = hi - lo
    if span == 0.0:
        span = abs(lo) or 1.0
    return max(tol.rel * span, tol.abs), span


def common_span(t_ref, t_run) -> tuple[float, float] | None:
    """The time span both traces cover, or None."""
    start, stop = max(t_ref[0], t_run[0]), min(t_ref[-1], t_run[-1])
    return (float(start), float(stop)) if stop >= start else None


def evaluate(t_ref, y_ref, t_run, y_run, tol: Tolerance) -> Tube:
    """The tube around (t_ref, y_ref) at the run's samples in the common span. Both time
    arrays must be non-decreasing (a repeated time is an event: both values count). Reference
    samples that are no number (an empty CSV cell) are left out: the reference is
    interpolated over them."""
    finite = np.isfinite(y_ref)
    if not finite.all():
        t_ref, y_ref = t_ref[finite], y_ref[finite]
    if len(t_ref) == 0:
        raise ValueError("the reference holds no number")
    start, stop = common_span(t_ref, t_run)
    in_ref = (t_ref >= start) & (t_ref <= stop)
    keep = (t_run >= start) & (t_run <= stop)
    t = t_run[keep]
    w, span = band_width(y_ref[in_ref], tol)
    t_ext, y_ext = _continued(t_ref, y_ref, tol.dt_s)
    lower, upper = _window_extrema(t_ext, y_ext, t, tol.dt_s)
    return Tube(t, lower - w, upper + w, np.interp(t, t_ref, y_ref), y_run[keep], w, span)


def compare_signal(name: str, unit: str, ref: tuple, run: tuple, tol: Tolerance) -> SignalDiff:
    """The verdict of one signal: ``ref`` and ``run`` are (time_s, values) pairs. A run
    value that is no number is outside, its deviation infinite."""
    return judge(name, unit, signal_tube(name, ref, run, tol))


def signal_tube(name: str, ref: tuple, run: tuple, tol: Tolerance) -> Tube:
    """:func:`evaluate` of one named signal; a reference without a number is a
    :class:`ConfigError` naming it."""
    try:
        return evaluate(*ref, *run, tol)
    except ValueError as exc:
        raise ConfigError(f"signal '{name}': {exc}; leave it out with --signals") from None


def judge(name: str, unit: str, tube: Tube) -> SignalDiff:
    """The verdict of one signal from its evaluated tube."""
    out = tube.outside
    dev = np.abs(tube.run - tube.reference)
    dev[~np.isfinite(dev)] = np.inf
    i_max = int(np.argmax(dev))
    excess = np.nan_to_num(np.maximum(tube.lower - tube.run, tube.run - tube.upper),
                           nan=np.inf)
    return SignalDiff(
        name, unit, passed=not out.any(),
        first_violation_s=float(tube.time_s[np.argmax(out)]) if out.any() else None,
        max_deviation=float(dev[i_max]), max_deviation_at_s=float(tube.time_s[i_max]),
        max_excess=float(max(excess.max(), 0.0)), outside_fraction=float(out.mean()),
        band=tube.band, reference_range=tube.reference_range,
        span_s=(float(tube.time_s[0]), float(tube.time_s[-1])), points=len(tube.time_s))


def _continued(t_ref, y_ref, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference with one sample dt before its first and after its last, on the line
    through its first (last) two samples of distinct times."""
    if dt_s <= 0 or len(t_ref) < 2 or t_ref[-1] == t_ref[0]:
        return t_ref, y_ref
    i = int(np.argmax(t_ref > t_ref[0]))
    j = len(t_ref) - 1 - int(np.argmax(t_ref[::-1] < t_ref[-1]))
    head = y_ref[0] - dt_s * (y_ref[i] - y_ref[0]) / (t_ref[i] - t_ref[0])
    tail = y_ref[-1] + dt_s * (y_ref[-1] - y_ref[j]) / (t_ref[-1] - t_ref[j])
    return (np.concatenate(([t_ref[0] - dt_s], t_ref, [t_ref[-1] + dt_s])),
            np.concatenate(([head], y_ref, [tail])))


def _window_extrema(t_ref, y_ref, t, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """min and max of the linearly interpolated reference over [t − dt, t + dt], exact:
    the interpolated values at the window's ends and every sample inside it."""
    a, b = t - dt_s, t + dt_s
    ya, yb = np.interp(a, t_ref, y_ref), np.interp(b, t_ref, y_ref)
    lo, hi = np.minimum(ya, yb), np.maximum(ya, yb)
    i0 = np.searchsorted(t_ref, a, side="left")
    i1 = np.searchsorted(t_ref, b, side="right")
    inside = i1 > i0
    if inside.any():
        mins, maxs = _RangeExtrema(y_ref).query(i0[inside], i1[inside])
        lo[inside] = np.minimum(lo[inside], mins)
        hi[inside] = np.maximum(hi[inside], maxs)
    return lo, hi


class _RangeExtrema:
    """min and max of y[i0:i1] for many ranges at once (a sparse table: O(n log n) to build,
    O(1) a query)."""

    def __init__(self, y: np.ndarray):
        self._min, self._max = [np.asarray(y, float)], [np.asarray(y, float)]
        k = 1
        while 2 * k <= len(y):
            m, x = self._min[-1], self._max[-1]
            self._min.append(np.minimum(m[:-k], m[k:]))
            self._max.append(np.maximum(x[:-k], x[k:]))
            k *= 2

    def query(self, i0: np.ndarray, i1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        length = i1 - i0
        level = np.floor(np.log2(length)).astype(int)
        mins, maxs = np.empty(len(i0)), np.empty(len(i0))
        for k in np.unique(level):
            sel = level == k
            a, b = i0[sel], i1[sel] - (1 << int(k))
            mins[sel] = np.minimum(self._min[k][a], self._min[k][b])
            maxs[sel] = np.maximum(self._max[k][a], self._max[k][b])
        return mins, maxs
