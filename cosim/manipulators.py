"""Scenario events (libcosim's manipulators): values imposed on inputs during a run.

Each manipulator names its target input ``instance.variable`` and returns, for
the step starting at t_k = t0 + k h, the value to hold over that step (or None).
Windows are counted in whole steps, so timing is exact and deterministic.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ConfigError
from .system import Event

RHO_AIR = 1.225


def _window(start_s: float, duration_s: float, t0: float, h: float) -> tuple[int, int]:
    k0 = int(round((start_s - t0) / h))
    return k0, k0 + max(1, int(round(duration_s / h)))


@dataclass(frozen=True)
class WindGust:
    """Lateral wind gust on the trailer (paper eq. 15): F = ½ ρ C_A A v_w² for a duration.

    Give ``force_n`` directly or ``c_a``, ``area_m2`` and ``wind_speed_mps``
    (ρ = 1.225 kg/m³ unless given). Default: 1000 N for 0.2 s.
    """

    target: str = "vehicle.gust_force_n"
    start_s: float = 5.0
    duration_s: float = 0.2
    force_n: float = 1000.0

    @classmethod
    def from_params(cls, p: dict) -> "WindGust":
        p = dict(p)
        aero = {k: p.pop(k) for k in ("rho_kgpm3", "c_a", "area_m2", "wind_speed_mps") if k in p}
        if aero:
            missing = {"c_a", "area_m2", "wind_speed_mps"} - set(aero)
            if missing or "force_n" in p:
                raise ConfigError(f"gust: give force_n or all of c_a, area_m2, wind_speed_mps "
                                  f"(missing {sorted(missing)})")
            p["force_n"] = 0.5 * aero.get("rho_kgpm3", RHO_AIR) * aero["c_a"] * aero["area_m2"] \
                * aero["wind_speed_mps"] ** 2
        return cls(**p)

    def value(self, k: int, t0: float, h: float):
        k0, k1 = _window(self.start_s, self.duration_s, t0, h)
        return self.force_n if k0 <= k < k1 else 0.0


@dataclass(frozen=True)
class SteerStep:
    """Steering step of ``amplitude_rad`` from ``start_s`` on."""

    target: str = "vehicle.steer_rad"
    start_s: float = 1.0
    amplitude_rad: float = 0.01

    def value(self, k: int, t0: float, h: float):
        return self.amplitude_rad if k >= int(round((self.start_s - t0) / h)) else 0.0


@dataclass(frozen=True)
class SteerSine:
    """Sinusoidal steering for ``cycles`` periods from ``start_s`` (value at the step midpoint)."""

    target: str = "vehicle.steer_rad"
    start_s: float = 1.0
    amplitude_rad: float = 0.01
    frequency_hz: float = 0.5
    cycles: float = 1.0

    def value(self, k: int, t0: float, h: float):
        tau = t0 + (k + 0.5) * h - self.start_s
        if tau < 0 or tau * self.frequency_hz > self.cycles:
            return 0.0
        return self.amplitude_rad * math.sin(2 * math.pi * self.frequency_hz * tau)


def lane_change(target="vehicle.steer_rad", start_s=1.0, amplitude_rad=0.02, duration_s=4.0):
    """ISO-style single lane change approximated by one steering sine period of ``duration_s``."""
    return SteerSine(target, start_s, amplitude_rad, 1.0 / duration_s, 1.0)


@dataclass(frozen=True)
class SetValue:
    """Hold ``set_to`` on an input from ``time_s`` on (e.g. a torque offset or a steer angle)."""

    target: str
    time_s: float
    set_to: float

    def value(self, k: int, t0: float, h: float):
        return self.set_to if k >= int(round((self.time_s - t0) / h)) else None


_KINDS = {"gust": WindGust.from_params, "steer_step": lambda p: SteerStep(**p),
          "steer_sine": lambda p: SteerSine(**p), "lane_change": lambda p: lane_change(**p),
          "set": lambda p: _set_value(p)}


def _set_value(p: dict) -> SetValue:
    return SetValue(p["target"], float(p["time_s"]), float(p["value"]))


def from_event(event: Event):
    """Build a manipulator from a system-file event (``type = "gust"`` etc.)."""
    if event.kind not in _KINDS:
        raise ConfigError(f"event type {event.kind!r}; allowed: {', '.join(sorted(_KINDS))}")
    try:
        return _KINDS[event.kind](dict(event.params))
    except (TypeError, KeyError) as exc:
        raise ConfigError(f"event {event.kind}: bad or missing parameter ({exc})") from None
