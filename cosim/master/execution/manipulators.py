"""Manipulators (libcosim's term): values imposed on any input during a run.

Each manipulator names its target input ``instance.variable`` and returns, for
the step starting at t_k = t0 + k h, the value to hold over that step (or None
to leave the input alone). Windows are counted in whole steps, so timing is
exact and deterministic. The master knows the generic kinds below; an
application (e.g. :mod:`cosim.bus.scenario`) adds named events built on them.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from cosim.master.errors import ConfigError
from cosim.master.system.spec import Event


def step_index(time_s: float, t0: float, h: float) -> int:
    """Index k of the step that starts at ``time_s`` (nearest whole step)."""
    return int(round((time_s - t0) / h))


@functools.lru_cache(maxsize=256)
def step_window(start_s: float, duration_s: float, t0: float, h: float) -> tuple[int, int]:
    """[k0, k1): the steps of a window of ``duration_s`` from ``start_s`` (at least one)."""
    k0 = step_index(start_s, t0, h)
    return k0, k0 + max(1, int(round(duration_s / h)))


@dataclass(frozen=True)
class Pulse:
    """``value`` during [start_s, start_s + duration_s) (at least one step), ``base`` otherwise."""

    target: str
    start_s: float
    duration_s: float
    value: float
    base: float = 0.0

    def value_at(self, k: int, t0: float, h: float):
        k0, k1 = step_window(self.start_s, self.duration_s, t0, h)
        return self.value if k0 <= k < k1 else self.base


@dataclass(frozen=True)
class StepChange:
    """``base`` before ``start_s``, ``value`` from then on."""

    target: str
    start_s: float
    value: float
    base: float = 0.0

    def value_at(self, k: int, t0: float, h: float):
        return self.value if k >= step_index(self.start_s, t0, h) else self.base


@dataclass(frozen=True)
class Ramp:
    """Linear from ``base`` at ``start_s`` to ``value`` at ``start_s + duration_s`` (step midpoint)."""

    target: str
    start_s: float
    duration_s: float
    value: float
    base: float = 0.0

    def value_at(self, k: int, t0: float, h: float):
        tau = t0 + (k + 0.5) * h - self.start_s
        if tau <= 0:
            return self.base
        frac = min(1.0, tau / self.duration_s) if self.duration_s > 0 else 1.0
        return self.base + (self.value - self.base) * frac


@dataclass(frozen=True)
class Sine:
    """``amplitude`` sin(2π f τ) for ``cycles`` periods from ``start_s`` (value at the step midpoint)."""

    target: str
    start_s: float
    amplitude: float
    frequency_hz: float
    cycles: float = 1.0

    def value_at(self, k: int, t0: float, h: float):
        tau = t0 + (k + 0.5) * h - self.start_s
        if tau < 0 or tau * self.frequency_hz > self.cycles:
            return 0.0
        return self.amplitude * math.sin(2 * math.pi * self.frequency_hz * tau)


@dataclass(frozen=True)
class SetValue:
    """Hold ``set_to`` on an input from ``time_s`` on; before that the input is left alone."""

    target: str
    time_s: float
    set_to: float

    @property
    def start_s(self) -> float:
        """When it first acts [s] (every manipulator has one)."""
        return self.time_s

    def value_at(self, k: int, t0: float, h: float):
        return self.set_to if k >= step_index(self.time_s, t0, h) else None


def _set_value(target: str, time_s: float, value: float) -> SetValue:
    return SetValue(target, float(time_s), float(value))


#: system-file event type -> factory called with the event's keys (keyword arguments):
#: its parameters are the keys the type accepts (``target`` names the input)
GENERIC_EVENTS = {
    "set": _set_value,
    "pulse": Pulse,
    "step": StepChange,
    "ramp": Ramp,
    "sine": Sine,
}


def from_event(event: Event, kinds: dict | None = None):
    """Build a manipulator from a system-file event (``type = "set"`` etc.).

    ``kinds`` maps event types to factories (default :data:`GENERIC_EVENTS`); an unknown or
    missing key is named with the keys the type takes (close matches first).
    """
    import difflib
    import inspect
    kinds = GENERIC_EVENTS if kinds is None else kinds
    if not event.kind:
        raise ConfigError(f"event without type: give type = \"…\"; allowed: "
                          f"{', '.join(sorted(kinds))}")
    if event.kind not in kinds:
        close = difflib.get_close_matches(event.kind, list(kinds), n=1)
        raise ConfigError(f"event type {event.kind!r}" + (f" (did you mean {close[0]!r}?)"
                                                          if close else "")
                          + f"; allowed: {', '.join(sorted(kinds))}")
    factory = kinds[event.kind]
    params = inspect.signature(factory).parameters
    keys = list(params)
    problems = [f"unknown key {k!r}" + (f" (did you mean {c[0]!r}?)" if (
        c := difflib.get_close_matches(k, keys, n=1)) else "") for k in event.params
        if k not in params]
    problems += [f"missing key {k!r}" for k, p in params.items()
                 if p.default is p.empty and k not in event.params]
    if problems:
        raise ConfigError(f"event {event.kind}: {'; '.join(problems)}; its keys: "
                          f"{', '.join(keys)}")
    try:
        return factory(**event.params)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"event {event.kind}: bad parameter ({exc})") from None
