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
from .follow import ESCAPE_RAD, Follow

SETTLE_S = 1.0              # straight running before the kicks (joint pressures settle) [s]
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
        self._kicks: dict = {}      # (gust, max_periods, period guess) -> _Followed
        self._resumable: list = []  # the keys of the kicks that keep their end state

    def __enter__(self):
        self._to_trim()
        return self

    def __exit__(self, *exc):
        for followed in self._kicks.values():   # the FMUs' states, before the instances
            self._drop_resume(followed)
        if self._trim is not None:
            self.session.free(self._trim)
        self.session.close()

    def _drop_resume(self, followed: "_Followed") -> None:
        if followed.resume is not None:
            self.session.free(followed.resume.snapshot)
            followed.resume = None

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
        before: its first ``crossings`` crossings if it was followed further, else the same
        following carried on from where it stopped (the saved state of the FMUs there).
        Every kick starts from the same saved straight running, so it is the same motion,
        step for step."""
        key = (float(gust_n), float(max_periods), float(period_guess_s))
        known = self._kicks.get(key) if self.restores_state else None
        if known is not None and (known.kick.end != "crossings"
                                  or len(known.kick.times_s) >= crossings):
            return _first_crossings(known.kick, crossings)
        followed = self._follow(gust_n, crossings, max_periods, period_guess_s,
                                known.resume if known is not None else None)
        if known is not None:                   # carried on: its state is used up
            self._drop_resume(known)
        if self.restores_state:
            self._kicks[key] = followed
            self._keep_resumable(key, followed)
        return followed.kick

    def _keep_resumable(self, key, followed: "_Followed") -> None:
        """At most :data:`RESUMABLE` kicks keep their end state (a hostile FMU's state can
        be large); the oldest gives its up."""
        if key in self._resumable:
            self._resumable.remove(key)
        if followed.resume is not None:
            self._resumable.append(key)
        if len(self._resumable) > RESUMABLE:
            self._drop_resume(self._kicks[self._resumable.pop(0)])

    def _begin(self, gust_n: float, crossings: int, limit_s: float, resume):
        """(the follower, the rows it has used) of a new kick (from straight running, the gust
        on) or of one carried on (from its saved end, the rows it had not looked at fed)."""
        s = self.session
        if resume is None:
            self._to_trim()
            s.set(VEHICLE_GUST_INPUT, float(gust_n))
            return Follow(self._theta(), s.time_s + limit_s, crossings, s.step_s), 0
        s.restore(resume.snapshot)
        follow, done = resume.follow.carried_on(crossings), resume.done
        if follow.end is None:
            done += follow.feed(resume.rest, s.execution.t0)
        return follow, done

    def _follow(self, gust_n: float, crossings: int, max_periods: float,
                period_guess_s: float, resume) -> "_Followed":
        s = self.session
        pulse = int(round(GUST_DURATION_S / s.step_s))
        n_max = int(max_periods * period_guess_s / s.step_s)
        try:
            follow, done = self._begin(gust_n, crossings, max_periods * period_guess_s, resume)
            while done < n_max and follow.end is None:
                on = pulse - (s.k - self._k_trim)
                if on == 0:
                    s.set(VEHICLE_GUST_INPUT, 0.0)
                n = min(n_max - done, on if on > 0 else follow.steps_to_end(s.time_s))
                rows, error = s.advance_recorded(n, (VEHICLE_THETA, f"{VEHICLE}.theta_dot_radps"))
                used = follow.feed(rows, s.execution.t0)
                done += used
                if error is not None and follow.end is None:
                    follow.end = "escaped"             # the vehicle jackknifed
                if follow.end == "crossings" and error is None and on <= 0 \
                        and self.restores_state:
                    kept = _Resume(s.save(), follow, rows[used:], done)   # carried_on copies it
                    break
            else:
                kept = None                 # it did not stop at its last crossing
        finally:
            s.set(VEHICLE_GUST_INPUT, 0.0)
        kick = Kick(float(gust_n), tuple(follow.times), tuple(follow.rates),
                    tuple(follow.peaks), follow.end or "died out")
        return _Followed(kick, kept if kick.end == "crossings" else None)


#: kicks of one shooter that keep the state where their following stopped
RESUMABLE = 64


@dataclass(frozen=True)
class _Resume:
    """Where a following stopped at its last crossing: the session's state after the steps
    advanced, the follower then, the recorded rows it had not looked at, the rows used."""

    snapshot: object
    follow: "Follow"
    rest: object
    done: int


@dataclass
class _Followed:
    """A kick and, while it is kept, where its following can be carried on."""

    kick: Kick
    resume: _Resume | None


def _first_crossings(kick: Kick, crossings: int) -> Kick:
    """The kick as a following stopped at its ``crossings``-th crossing would give it (the
    crossings before, the peaks between them; as it is if it ended before)."""
    if len(kick.times_s) < crossings:
        return kick
    return Kick(kick.gust_n, kick.times_s[:crossings], kick.rates_radps[:crossings],
                kick.peaks_rad[:crossings - 1], "crossings")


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
    (a strongly repelling cycle, multiplier ≫ 1, lies within the last per cent; the edge's
    bracket is given up where F jumps there, :func:`_root_kick`). A candidate counts only
    where its own kick returns with |F| < 1e-4 and the map's slope there is positive.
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
        k = _root_kick(shooter, a, b)
        if k is not None and len(k.peaks_rad) >= SKIPPED_CYCLES + 2 and abs(k.growth()) < 1e-4:
            orbit = _orbit_at(shooter, k)
            # the return map of a flow on a two-dimensional manifold increases: a slope ≤ 0
            # means the motion left the manifold (it turns on its way out, near the escape)
            if orbit.floquet > 0:
                orbits.append(orbit)
    return orbits, kicks


#: the escape edge is a jump of F, not a cycle, once the bracket is this narrow in ln g ...
JUMP_WIDTH = 1e-4
#: ... while F of the last kick that returns is still below minus this
JUMP_F = 0.5


class _Jump(Exception):
    """Brent's bracket closed on the escape edge with F far from 0 on its returning side."""


def _root_kick(shooter: Shooter, a: Kick, b: Kick) -> Kick | None:
    """The kick at F's root between ``a`` and ``b`` (Brent's method in ln g to 1e-6), or
    None where ``b`` escaped and F jumps there: the bracket narrowed to :data:`JUMP_WIDTH`
    with F ≤ −:data:`JUMP_F` just below the edge. A cycle in that last sliver would have a
    slope dF/d ln g above 5000, which the |F| < 1e-4 test rejects at Brent's tolerance; the
    rule ends a bisection of the jump (about 10 of its 20 kicks) that cannot find one."""
    # the bracket's ends are kicks already followed: exp(log(g)) may differ from g in
    # its last bit, so Brent's first two evaluations are looked up by their logarithm
    seen: dict = {math.log(a.gust_n): a, math.log(b.gust_n): b}
    edge = [math.log(a.gust_n), math.log(b.gust_n)] if b.end == "escaped" else None

    def growth(lg: float) -> float:
        if lg not in seen:
            seen[lg] = shooter.kick(math.exp(lg))
        k = seen[lg]
        if edge is not None:
            if k.end == "escaped":
                edge[1] = min(edge[1], lg)
            elif k.growth() < 0:
                edge[0] = max(edge[0], lg)
            if edge[1] - edge[0] < JUMP_WIDTH and seen[edge[0]].growth() <= -JUMP_F:
                raise _Jump
        return k.growth()
    try:
        lg = brentq(growth, math.log(a.gust_n), math.log(b.gust_n), xtol=1e-6)
    except _Jump:
        return None
    return seen.get(lg) or shooter.kick(math.exp(lg))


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
