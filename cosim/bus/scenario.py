"""The bus scenario: the paper's wind gust (eq. 15), steering events and their constants.

Every bus event is a generic manipulator of :mod:`cosim.master.execution.manipulators`
on a vehicle input; :data:`BUS_EVENTS` adds them to the generic event types of
system files.
"""
from __future__ import annotations

from ..master import ConfigError, GENERIC_EVENTS, Pulse, Sine, StepChange
from .interface import VEHICLE_GUST_INPUT, VEHICLE_STEER_INPUT

GUST_AT_S = 5.0             # gust start of the default run and of every study [s]
GUST_DURATION_S = 0.2       # [s]
GUST_FORCE_N = 1000.0       # lateral force on the trailer's centre of mass [N]
VERDICT_DELAY_S = 3.0       # verdicts read θ(t) from GUST_AT_S + this on (forced part over)
RHO_AIR_KGPM3 = 1.225


def verdict_start_s(gust_at_s: float = GUST_AT_S) -> float:
    """Time from which a gust run's verdict reads θ(t) [s]."""
    return gust_at_s + VERDICT_DELAY_S


def gust(start_s: float = GUST_AT_S, duration_s: float = GUST_DURATION_S,
         force_n: float = GUST_FORCE_N, target: str = VEHICLE_GUST_INPUT) -> Pulse:
    """Lateral gust on the trailer: ``force_n`` for ``duration_s`` from ``start_s``."""
    return Pulse(target, start_s, duration_s, force_n)


def gust_event(start_s: float = GUST_AT_S, duration_s: float = GUST_DURATION_S,
               force_n: float | None = None, target: str = VEHICLE_GUST_INPUT,
               c_a: float | None = None, area_m2: float | None = None,
               wind_speed_mps: float | None = None, rho_kgpm3: float = RHO_AIR_KGPM3) -> Pulse:
    """A gust from system-file keys: ``force_n``, or ``c_a`` + ``area_m2`` + ``wind_speed_mps``.

    Paper eq. 15: F = ½ ρ C_A A v_w² (ρ = ``rho_kgpm3``, default 1.225 kg/m³).
    """
    aero = {"c_a": c_a, "area_m2": area_m2, "wind_speed_mps": wind_speed_mps}
    given = {k for k, v in aero.items() if v is not None}
    if given:
        missing = set(aero) - given
        if missing or force_n is not None:
            raise ConfigError(f"gust: give force_n or all of c_a, area_m2, wind_speed_mps "
                              f"(missing {sorted(missing)})")
        force_n = 0.5 * rho_kgpm3 * c_a * area_m2 * wind_speed_mps ** 2
    return gust(start_s, duration_s, GUST_FORCE_N if force_n is None else force_n, target)


def gust_from_params(p: dict) -> Pulse:
    """:func:`gust_event` from a dict of system-file keys."""
    return gust_event(**p)


def steer_step(start_s: float = 1.0, amplitude_rad: float = 0.01,
               target: str = VEHICLE_STEER_INPUT) -> StepChange:
    """Steering step of ``amplitude_rad`` from ``start_s`` on."""
    return StepChange(target, start_s, amplitude_rad)


def steer_sine(start_s: float = 1.0, amplitude_rad: float = 0.01, frequency_hz: float = 0.5,
               cycles: float = 1.0, target: str = VEHICLE_STEER_INPUT) -> Sine:
    """Sinusoidal steering for ``cycles`` periods from ``start_s``."""
    return Sine(target, start_s, amplitude_rad, frequency_hz, cycles)


def lane_change(start_s: float = 1.0, amplitude_rad: float = 0.02, duration_s: float = 4.0,
                target: str = VEHICLE_STEER_INPUT) -> Sine:
    """Single lane change approximated by one steering sine period of ``duration_s``."""
    return Sine(target, start_s, amplitude_rad, 1.0 / duration_s, 1.0)


#: event types of bus system files: the generic ones and the bus events
BUS_EVENTS = {**GENERIC_EVENTS, "gust": gust_event, "steer_step": steer_step,
              "steer_sine": steer_sine, "lane_change": lane_change}
