"""Small-signal identification of a black-box joint: θ = θ_a sin ωt, fit M = k θ + c s + M0.

The regressors are the exact θ(t) and s(t) at the time each torque sample belongs
to (the end of its communication step), so that the identified (k, c) compare
directly with a continuous-time dynamic stiffness K(jω) = k + jωc.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..master import ConfigError


class Identification(NamedTuple):
    frequency_hz: float
    amplitude_rad: float
    k_nm_per_rad: float
    c_nms_per_rad: float
    offset_nm: float
    residual: float          # RMS residual / RMS of the torque's variation


def default_amplitude(frequency_hz: float) -> float:
    """θ_a = min(0.1°, 0.005 rad/s / ω) (../shared/specs/joint.md §7 recipe)."""
    return min(math.radians(0.1), 0.005 / (2 * math.pi * frequency_hz))


def default_step(frequency_hz: float, max_step_s: float = 1e-3) -> float:
    """Communication step: 1 ms, or finer so that a period has at least 100 steps."""
    period = 1.0 / frequency_hz
    return min(max_step_s, period / 100)


def identify(driver, frequency_hz: float, amplitude_rad: float | None = None,
             step_s: float | None = None, speed_mps: float = 0.0,
             settle_periods: float = 3, fit_periods: float = 2) -> Identification:
    """Drive ``driver`` (a :class:`~cosim.bus.jointdrive.JointDriver`) from trim and fit k, c.

    A driver not started yet starts at trim; a started one continues from its current
    state, which should be settled at θ = s = 0 (:func:`cosim.analysis.linearize.settle`).
    """
    if not frequency_hz > 0:
        raise ConfigError(f"frequency {frequency_hz!r} Hz must be > 0")
    amp = default_amplitude(frequency_hz) if amplitude_rad is None else float(amplitude_rad)
    if not amp > 0:
        raise ConfigError(f"amplitude {amp!r} rad must be > 0")
    dt = step_s or default_step(frequency_hz)
    w = 2 * math.pi * frequency_hz
    n_settle = int(round(settle_periods / frequency_hz / dt))
    n_total = n_settle + int(round(fit_periods / frequency_hz / dt))
    if not driver.started:
        driver.start(0.0, speed_mps)
    theta, rate = _sinusoid(amp, w, dt, n_total + 1)
    torque = _torques(driver, theta[:-1], rate[:-1], speed_mps, dt)
    data = np.column_stack([theta[n_settle + 1:], rate[n_settle + 1:], torque[n_settle:]])
    design = np.column_stack([data[:, 0], data[:, 1], np.ones(len(data))])
    coef, *_ = np.linalg.lstsq(design, data[:, 2], rcond=None)
    resid = data[:, 2] - design @ coef
    spread = np.std(data[:, 2]) or 1.0
    return Identification(frequency_hz, amp, float(coef[0]), float(coef[1]), float(coef[2]),
                          float(np.sqrt(np.mean(resid ** 2)) / spread))


def _sinusoid(amp: float, w: float, dt: float, n: int) -> tuple:
    """θ_k = amp sin(w t_k) and s_k = (amp w) cos(w t_k) at t_k = k dt, k < n.

    The phase time is from the start of the experiment. The sines are math.sin's (libm's),
    not numpy's, whose own vectorised sin may differ in the last bit: the same numbers
    whichever way the driver steps. The products are numpy's, the same IEEE products."""
    wt = (np.arange(n, dtype=float) * dt * w).tolist()
    return (amp * np.fromiter(map(math.sin, wt), float, n),
            amp * w * np.fromiter(map(math.cos, wt), float, n))


def _torques(driver, theta, rate, speed_mps: float, dt: float) -> np.ndarray:
    """The torque after each step (a driver's ``step_many`` where it has one)."""
    if hasattr(driver, "step_many"):
        return driver.step_many(theta, rate, [speed_mps] * len(theta), dt)["torque_nm"]
    return np.array([driver.step(a, b, speed_mps, dt)["torque_nm"] for a, b in zip(theta, rate)])
