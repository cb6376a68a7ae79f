"""Observers: a time-series recorder into preallocated numpy buffers, and progress reports."""
from __future__ import annotations

import time

import numpy as np


class TimeSeriesRecorder:
    """Records variables at every ``decimation``-th step and at the last step.

    Parameters
    ----------
    columns : list of (label, instance index, "out" or "in", slot[, is_string])
        What to record; labels are ``instance.variable``. Numbers (Integer and
        Boolean as such) go to one float buffer, Strings to lists of their own.
    n_steps, decimation : int
        Buffers hold n_steps // decimation + 2 rows, allocated once.
    """

    def __init__(self, columns, n_steps: int, decimation: int, t0: float, h: float):
        self.labels = [c[0] for c in columns]
        self._cols = [c[1:4] for c in columns]
        self._strings = {j: [] for j, c in enumerate(columns) if len(c) > 4 and c[4]}
        self.decimation, self.n_steps, self.t0, self.h = decimation, n_steps, t0, h
        rows = n_steps // decimation + 2
        self.steps = np.zeros(rows, dtype=np.int64)
        self.values = np.full((rows, len(columns)), np.nan)
        # flat memoryviews of the buffers: element stores without numpy's per-call overhead
        self._flat = memoryview(self.values.reshape(-1))
        self._steps = memoryview(self.steps)
        self._width = len(columns)
        self.n = 0

    def sample(self, k: int, instances) -> None:
        if k % self.decimation and k != self.n_steps:
            return
        base, flat, strings = self.n * self._width, self._flat, self._strings
        for j, (i, kind, slot) in enumerate(self._cols):
            inst = instances[i]
            value = inst.out_values[slot] if kind == "out" else inst.in_values[slot]
            if strings and j in strings:
                strings[j].append(value)
            else:
                flat[base + j] = value
        self._steps[self.n] = k
        self.n += 1

    @property
    def time_s(self) -> np.ndarray:
        """t_k = t0 + k h of each recorded row (never accumulated)."""
        return self.t0 + self.steps[: self.n] * self.h

    def column(self, label: str) -> np.ndarray:
        return self.values[: self.n, self.labels.index(label)]

    def as_dict(self) -> dict:
        out = {"time_s": self.time_s}
        out.update({lab: (np.array(self._strings[j], dtype=object) if j in self._strings
                          else self.values[: self.n, j]) for j, lab in enumerate(self.labels)})
        return out


class ProgressObserver:
    """Calls ``report(fraction, elapsed_s)`` at most every ``interval_s`` of wall time."""

    def __init__(self, report, n_steps: int, interval_s: float = 1.0):
        self.report, self.n_steps, self.interval = report, n_steps, interval_s
        self.t_start = self.t_last = time.perf_counter()

    def sample(self, k: int, instances) -> None:
        if k % 256 and k != self.n_steps:
            return
        now = time.perf_counter()
        if now - self.t_last >= self.interval or k == self.n_steps:
            self.t_last = now
            self.report(k / self.n_steps, now - self.t_start)
