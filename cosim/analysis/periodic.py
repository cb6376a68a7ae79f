"""Periodic orbits (limit cycles) of the co-simulated bus by shooting on a Poincaré section.

The section θ = 0 crossed upwards (θ' > 0) cuts the motion into cycles; the map's coordinate
is a cycle's amplitude A_n = max|θ| between the n-th and the next crossing. Near straight
running the motion that outlives the first period lies on the two-dimensional (centre-like)
manifold of the least-damped mode, so the return map is one-dimensional: A_{n+1} = P(A_n).
The manifold is reached by a kick: from straight running (saved once with the FMUs' state
get/set) the paper's gust pulse of force g, then the cycles that follow. Skipping the first
cycle (transient of the well-damped modes), a kick g gives the map sample (A_2, A_3): a
periodic orbit is a root g* of F(g) = ln(A_3 / A_2) (bracketed on a log grid of g, refined
by Brent's method), its critical Floquet multiplier the slope dA_3/dA_2 at g* (central
difference), the other multipliers those of well-damped modes (≪ 1, not computed). (The
crossing rate θ' would serve near the Hopf point too, but at large amplitude it can fall
while the amplitude grows.)

Every evaluation is the co-simulation itself (:class:`cosim.master.execution.session.Session`: the
same connections, coupling and step as ``buscosim run``), so what it finds is the limit
cycle of the co-simulated bus. Assumptions: straight running, held speed, a one-dimensional
return map (the least-damped mode dominates after a period).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..bus.interface import JOINT, VEHICLE, VEHICLE_GUST_INPUT, VEHICLE_THETA
from ..bus.scenario import GUST_DURATION_S
from ..bus.system import RunOptions, default_system
from ..master import ModelError, Session, System

#: |θ| beyond which a motion has escaped, 5° below the vehicle FMU's jackknife limit (60°),
#: so that cycles of up to ≈ 45° are still resolved [rad]
ESCAPE_RAD = math.radians(55.0)
SETTLE_S = 1.0              # straight running before the kicks (joint pressures settle) [s]
MIN_RATE_RADPS = 1e-7       # a crossing slower than this: the motion has died out
_CLIP = 5.0                 # |F| beyond this is clipped (escape = +, died out = −)
SKIPPED_CYCLES = 1          # cycles after the kick left out of the map (damped modes)
CROSSINGS = SKIPPED_CYCLES + 3                # crossings that close the two cycles of F


@dataclass(frozen=True)
class Kick:
    """The motion after a gust ``gust_n``: crossings (t [s], θ' [rad/s]), the peak |θ| [rad]
    between consecutive crossings, and how it ended: 'crossings', 'escaped', 'died out'."""

    gust_n: float
    times_s: tuple
    rates_radps: tuple
    peaks_rad: tuple
    end: str

    def growth(self) -> float:
        """ln(A_3 / A_2) of the cycles after the skipped one, clipped: the return map's F."""
        n = SKIPPED_CYCLES
        if len(self.peaks_rad) > n + 1:
            return float(np.clip(math.log(self.peaks_rad[n + 1] / self.peaks_rad[n]),
                                 -_CLIP, _CLIP))
        return _CLIP if self.end == "escaped" else -_CLIP


@dataclass(frozen=True)
class Orbit:
    """A periodic orbit at ``speed_kmh``: the kick that lands on it, its amplitude max|θ|,
    period, critical Floquet multiplier and section rate."""

    speed_kmh: float
    gust_n: float
    amplitude_deg: float
    period_s: float
    floquet: float
    rate_radps: float

    @property
    def stable(self) -> bool:
        return abs(self.floquet) < 1.0


class Shooter:
    """The bus of ``opts`` (its gust ignored) as a return map: kick, follow, restore.

    Use as a context manager; every :meth:`kick` starts from the same saved straight running.
    """

    def __init__(self, opts: RunOptions):
        opts = dataclasses.replace(opts, gust_n=0.0, stop_s=3600.0, isolate="never")
        spec, self.notices = default_system(opts)
        self.opts = opts
        self.session = Session(System(spec), driven=(VEHICLE_GUST_INPUT,))
        self._trim = None
        self._kicks: dict = {}      # (gust, max_periods, period guess) -> the Kick followed

    def __enter__(self):
        self._to_trim()
        return self

    def __exit__(self, *exc):
        self.session.close()

    @property
    def restores_state(self) -> bool:
        """True if kicks restore the saved straight running; False: each kick starts a new
        instance of every FMU (an FMU without state get/set; slower, same results)."""
        return self.session.can_save

    def _to_trim(self) -> None:
        s = self.session
        if self._trim is not None:
            s.restore(self._trim)
            return
        s.close()
        s.k = 0
        s.__enter__()
        self._theta = s.reader(VEHICLE_THETA)
        self._rate = s.reader(f"{VEHICLE}.theta_dot_radps")
        s.advance(int(round(SETTLE_S / s.step_s)))
        self._k_trim = s.k
        if s.can_save:
            self._trim = s.save()

    @property
    def speed_kmh(self) -> float:
        return self.opts.speed_mps * 3.6

    def kick(self, gust_n: float, crossings: int = CROSSINGS, max_periods: float = 12.0,
             period_guess_s: float = 6.0) -> Kick:
        """Restore straight running, apply the gust pulse, follow ``crossings`` crossings.

        A kick asked for again (the same gust and time limit; Brent's method evaluates the
        ends of its bracket, the safe-gust search the grid's gusts) is the one followed
        before, or its first ``crossings`` crossings if it was followed further: every kick
        starts from the same saved straight running, so it is the same motion."""
        key = (float(gust_n), float(max_periods), float(period_guess_s))
        known = self._kicks.get(key) if self.restores_state else None
        if known is not None and (known.end != "crossings" or len(known.times_s) >= crossings):
            return _first_crossings(known, crossings)
        kick = self._follow(gust_n, crossings, max_periods, period_guess_s)
        if self.restores_state:
            self._kicks[key] = kick
        return kick

    def _follow(self, gust_n: float, crossings: int, max_periods: float,
                period_guess_s: float) -> Kick:
        s = self.session
        self._to_trim()
        h = s.step_s
        pulse = int(round(GUST_DURATION_S / h))
        s.set(VEHICLE_GUST_INPUT, float(gust_n))
        follow = _Follow(self._theta(), s.time_s + max_periods * period_guess_s, crossings, h)
        n_max, done = int(max_periods * period_guess_s / h), 0
        try:
            while done < n_max and follow.end is None:
                on = pulse - (s.k - self._k_trim)
                if on == 0:
                    s.set(VEHICLE_GUST_INPUT, 0.0)
                n = min(n_max - done, on if on > 0 else FOLLOW_CHUNK)
                rows, error = s.advance_recorded(n, (VEHICLE_THETA, f"{VEHICLE}.theta_dot_radps"))
                done += follow.feed(rows, s.execution.t0)
                if error is not None and follow.end is None:
                    follow.end = "escaped"             # the vehicle jackknifed
        finally:
            s.set(VEHICLE_GUST_INPUT, 0.0)
        return Kick(float(gust_n), tuple(follow.times), tuple(follow.rates),
                    tuple(follow.peaks), follow.end or "died out")


def _first_crossings(kick: Kick, crossings: int) -> Kick:
    """The kick as a following stopped at its ``crossings``-th crossing would give it (the
    crossings before, the peaks between them; as it is if it ended before)."""
    if len(kick.times_s) < crossings:
        return kick
    return Kick(kick.gust_n, kick.times_s[:crossings], kick.rates_radps[:crossings],
                kick.peaks_rad[:crossings - 1], "crossings")


#: steps advanced at a time while a kick is followed (a few past its end are not looked at)
FOLLOW_CHUNK = 1024


class _Follow:
    """The return map's samples from θ after each step: crossings of θ = 0 upwards (times,
    rates), the cycle peaks between them, and why the following ended (``end``)."""

    def __init__(self, th_prev: float, t_end: float, crossings: int, h: float):
        self.th_prev, self.t_end, self.crossings, self.h = th_prev, t_end, crossings, h
        self.times, self.rates, self.peaks = [], [], []
        self.peak, self.end = 0.0, None

    def feed(self, rows, t0: float) -> int:
        """Steps (k, θ, rate after step k) in order, as if followed one by one: crossings,
        peaks, escape and the time limit; returns how many rows were used (all, or up to
        the one that ended the following)."""
        k, th, rate = rows[:, 0], rows[:, 1], rows[:, 2]
        n = len(th)
        if not n:
            return 0
        prev = np.concatenate(([self.th_prev], th[:-1]))
        absth = np.abs(th)
        events = set(np.nonzero((prev < 0.0) & (th >= 0.0))[0].tolist())
        escape = np.nonzero(absth > ESCAPE_RAD)[0]
        late = np.nonzero(t0 + k * self.h > self.t_end)[0]
        stops = {int(escape[0]): "escaped"} if escape.size else {}
        if late.size and (not stops or late[0] < next(iter(stops))):
            stops.setdefault(int(late[0]), "late")
        start = 0
        for j in sorted(events | set(stops)):
            if stops.get(j) == "escaped":
                self.end = "escaped"
                return j + 1
            if j in events:
                self.peak = max(self.peak, float(absth[start:j + 1].max()))
                if self._crossing(float(prev[j]), float(th[j]), float(rate[j]),
                                  t0 + int(k[j]) * self.h):
                    return j + 1
                start = j + 1
            if stops.get(j) == "late":
                self.end = "died out"
                return j + 1
        if start < n:
            self.peak = max(self.peak, float(absth[start:].max()))
        self.th_prev = float(th[-1])
        return n

    def _crossing(self, th_prev: float, th: float, rate: float, time_s: float) -> bool:
        """An upward crossing of θ = 0 in the step ending at ``time_s``; True: stop."""
        frac = -th_prev / (th - th_prev)
        self.times.append(time_s - self.h + frac * self.h)
        self.rates.append(rate)
        if len(self.times) > 1:
            self.peaks.append(self.peak)
        self.peak = 0.0
        if len(self.times) >= self.crossings:
            self.end = "crossings"
            return True
        if self.rates[-1] < MIN_RATE_RADPS:
            self.end = "died out"
            return True
        return False


def _orbit_at(shooter: Shooter, k: Kick) -> Orbit:
    """The orbit through the kick ``k`` with its multiplier (central difference)."""
    g_star, n = k.gust_n, SKIPPED_CYCLES
    floquet = float("nan")
    for step in (1e-4, 1e-5):          # a strongly repelling orbit escapes a wider step
        lo, hi = shooter.kick(g_star * (1 - step)), shooter.kick(g_star * (1 + step))
        if len(lo.peaks_rad) > n + 1 and len(hi.peaks_rad) > n + 1:
            d = hi.peaks_rad[n] - lo.peaks_rad[n]
            if d != 0:
                floquet = (hi.peaks_rad[n + 1] - lo.peaks_rad[n + 1]) / d
            break
    if len(k.peaks_rad) < n + 2:
        raise ModelError(f"the orbit at gust {g_star:.4g} N did not return to the section "
                         f"({k.end})")
    return Orbit(shooter.speed_kmh, g_star, math.degrees(k.peaks_rad[n]),
                 k.times_s[n + 1] - k.times_s[n], floquet, k.rates_radps[n])


def find_orbits(shooter: Shooter, gusts_n) -> tuple[list[Orbit], list[Kick]]:
    """Every orbit whose kick lies between two grid gusts of opposite F sign.

    F jumps to +clip where the motion escapes: a bracket whose upper end escaped is narrowed
    to the escape edge (bisection to 5 %) and sampled at two more kicks below it; each sign
    change of F among them is refined, and so is the edge itself where F < 0 just below it
    (a strongly repelling cycle, multiplier ≫ 1, lies within the last per cent). A candidate counts only where its own kick returns
    with |F| < 1e-4 and the map's slope there is positive.
    """
    kicks = [shooter.kick(g) for g in sorted(gusts_n)]
    brackets = []
    for a, b in zip(kicks, kicks[1:]):
        if a.end == "escaped":
            continue
        if b.end == "escaped":                 # finer kicks up to the last that returns
            edge, first_out = _escape_edge(shooter, a, b)
            sub = [a] + [shooter.kick(g) for g in np.geomspace(a.gust_n, edge.gust_n, 4)[1:-1]]
            brackets += [(x, y) for x, y in zip(sub, sub[1:] + [edge])
                         if x.growth() * y.growth() < 0]
            if edge.growth() < 0:              # a strongly repelling cycle just below escape
                brackets.append((edge, first_out))
        elif a.growth() * b.growth() < 0:
            brackets.append((a, b))
    orbits = []
    for a, b in brackets:
        seen: dict = {}

        def growth(lg: float) -> float:
            seen[lg] = shooter.kick(math.exp(lg))
            return seen[lg].growth()
        lg = brentq(growth, math.log(a.gust_n), math.log(b.gust_n), xtol=1e-6)
        k = seen.get(lg) or shooter.kick(math.exp(lg))
        if len(k.peaks_rad) >= SKIPPED_CYCLES + 2 and abs(k.growth()) < 1e-4:
            orbit = _orbit_at(shooter, k)
            # the return map of a flow on a two-dimensional manifold increases: a slope ≤ 0
            # means the motion left the manifold (it turns on its way out, near the escape)
            if orbit.floquet > 0:
                orbits.append(orbit)
    return orbits, kicks


def _escape_edge(shooter: Shooter, lo: Kick, hi: Kick, rtol: float = 0.05):
    """(the largest kick found that returns, the smallest that escapes) in [lo, hi]."""
    while hi.gust_n / lo.gust_n > 1 + rtol:
        mid = shooter.kick(math.sqrt(lo.gust_n * hi.gust_n))
        if mid.end == "escaped":
            hi = mid
        else:
            lo = mid
    return lo, hi


def gust_grid(n: int = 16, low_n: float = 30.0, high_n: float = 3e5) -> np.ndarray:
    """Log-spaced kicks from ``low_n`` to ``high_n`` [N]."""
    return np.geomspace(low_n, high_n, n)


__all__ = ["Kick", "Orbit", "Shooter", "find_orbits", "gust_grid", "ESCAPE_RAD", "JOINT"]
