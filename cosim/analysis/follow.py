"""The following of θ after a kick (:mod:`cosim.analysis.periodic`): its upward crossings
of θ = 0, the cycle peaks between them, and why it ended (the crossings wanted, an escape,
the motion dying out or the time limit), from the steps' rows in chunks, as if step by step.
"""
from __future__ import annotations

import math

import numpy as np

#: |θ| beyond which a motion has escaped, 5° below the vehicle FMU's jackknife limit (60°),
#: so that cycles of up to ≈ 45° are still resolved [rad]
ESCAPE_RAD = math.radians(55.0)
MIN_RATE_RADPS = 1e-7       # a crossing slower than this: the motion has died out

#: steps advanced at a time while a kick is followed (a few past its end are not looked at)
FOLLOW_CHUNK = 1024
#: the shortest chunk once the last crossing is near (a chunk costs about 70 steps' time)
LAST_CHUNK = 64


class Follow:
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
                    self.th_prev = float(th[j])      # where rows[j + 1:] would go on from
                    return j + 1
                start = j + 1
            if stops.get(j) == "late":
                self.end = "died out"
                return j + 1
        if start < n:
            self.peak = max(self.peak, float(absth[start:].max()))
        self.th_prev = float(th[-1])
        return n

    def steps_to_end(self, time_s: float) -> int:
        """Steps to advance from ``time_s``: :data:`FOLLOW_CHUNK`, or fewer once two
        crossings give the period, up to just past the last crossing wanted at that period
        (the steps past it are not looked at; where they end changes no result)."""
        if len(self.times) < 2:
            return FOLLOW_CHUNK
        period = self.times[-1] - self.times[-2]
        last = self.times[-1] + (self.crossings - len(self.times)) * period
        ahead = math.ceil((last - time_s + 0.02 * period) / self.h) + 16
        return min(FOLLOW_CHUNK, max(LAST_CHUNK, ahead))

    def copy(self) -> "Follow":
        new = Follow(self.th_prev, self.t_end, self.crossings, self.h)
        new.times, new.rates, new.peaks = list(self.times), list(self.rates), list(self.peaks)
        new.peak, new.end = self.peak, self.end
        return new

    def carried_on(self, crossings: int) -> "Follow":
        """A copy that, stopped by its last crossing, follows on to ``crossings``: what a
        following of ``crossings`` would have been at that crossing (the slow-crossing check
        the stop came before)."""
        new = self.copy()
        new.crossings, new.end = crossings, None
        if new.rates[-1] < MIN_RATE_RADPS:
            new.end = "died out"
        return new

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
