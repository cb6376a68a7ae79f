"""Trim and linearization of a black-box joint FMU: equivalent (c, k) for the stability maps.

1. **Trim**: the bus at straight-ahead trim has θ = s = 0 exactly (symmetric
   vehicle, constant speed held by traction), so the coupled trim reduces to the
   joint's internal states (pressures, accumulators, valve state) settled at
   θ = s = 0 and the vehicle speed. The joint FMU is run there until every
   output changes by less than a tolerance per second. The experiments then run
   one after the other on the same instance, each starting from trim: where the
   FMU can get and set its state, the trim state is saved and restored exactly;
   otherwise θ = s = 0 is held until the joint has settled again.
2. **Identification** (:mod:`cosim.analysis.identify`): θ = θ_a sin 2πft from trim, fit of
   M = k θ + c s + M0 after ≥ 3 periods → k(f, θ_a), c(f, θ_a) and the residual.
3. **Equivalent (c, k)**: the table entry at the frequency of the vehicle's
   critical mode (linear model with c = k = 0 at that speed and load) and the
   smallest amplitude.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..bus.jointdrive import JointSpec
from .cases import build_case
from .identify import Identification, default_step, identify
from .stability import MapCase, eigenvalues

DEFAULT_FREQS_HZ = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
DEFAULT_AMPS_DEG = (0.1, 0.5, 1.0, 2.0, 5.0)


@dataclass(frozen=True)
class TrimReport:
    """How well the joint settled at θ = s = 0."""

    settled: bool
    time_s: float
    max_rate: dict            # output -> |d(output)/dt| at the end [unit/s]
    outputs: dict             # output values at trim
    resettle_s: float = 0.0   # longest re-settling between experiments


def settle(driver, speed_mps: float, step_s: float = 1e-3, tol_per_s: float = 1e-3,
           max_time_s: float = 30.0, window_s: float = 1.0) -> TrimReport:
    """Hold θ = s = 0 until every output varies < ``tol_per_s`` × max(1, |y|) per second."""
    out = driver.start(0.0, speed_mps) if not driver.started else \
        driver.step(0.0, 0.0, speed_mps, step_s)
    n_win = max(1, int(round(window_s / step_s)))
    t, settled, rates = 0.0, False, {}
    while t < max_time_s:
        before = dict(out)
        if hasattr(driver, "step_many"):
            zeros = [0.0] * n_win
            out = {k: float(v[-1]) for k, v in
                   driver.step_many(zeros, zeros, [speed_mps] * n_win, step_s).items()}
        else:
            for _ in range(n_win):
                out = driver.step(0.0, 0.0, speed_mps, step_s)
        t += n_win * step_s
        rates = {k: abs(out[k] - before[k]) / (n_win * step_s) for k in out}
        if all(rates[k] <= tol_per_s * max(1.0, abs(out[k])) for k in out):
            settled = True
            break
    return TrimReport(settled, t, rates, dict(out))


def back_to_trim(driver, speed_mps: float, step_s: float = 1e-3) -> TrimReport | None:
    """Return to trim: restore the saved trim state, or re-settle; the re-settle report."""
    if driver.has_trim:
        driver.restore_trim()
        return None
    return settle(driver, speed_mps, step_s)


def critical_mode_frequency(case: MapCase, v_kmh: float) -> float:
    """Frequency [Hz] of the least-stable oscillatory mode of the linear model (c, k of ``case``)."""
    ev = [e for e in eigenvalues(case, v_kmh) if abs(e.imag) > 1e-9]
    if not ev:
        return 0.2
    return float(abs(max(ev, key=lambda e: e.real).imag) / (2 * math.pi))


@dataclass
class Linearization:
    trim: TrimReport
    table: list = field(default_factory=list)      # Identification rows
    frequency_hz: float = 0.0
    amplitude_rad: float = 0.0
    static: dict = field(default_factory=dict)

    def equivalent(self) -> Identification:
        rows = [r for r in self.table if r.amplitude_rad == self.amplitude_rad]
        return min(rows, key=lambda r: abs(r.frequency_hz - self.frequency_hz))

    def as_json(self, source: str) -> dict:
        eq = self.equivalent()
        return {"source": source, "c_nms_per_rad": eq.c_nms_per_rad, "k_nm_per_rad": eq.k_nm_per_rad,
                "frequency_hz": eq.frequency_hz, "amplitude_rad": eq.amplitude_rad,
                "trim": {"settled": self.trim.settled, "time_s": self.trim.time_s,
                         "restored_from_saved_state": self.static.get("from_saved_state", False),
                         "max_rate": self.trim.max_rate, "outputs": self.trim.outputs,
                         "longest_resettle_s": self.trim.resettle_s},
                "static": self.static,
                "table": [{"f": r.frequency_hz, "amp": r.amplitude_rad, "c": r.c_nms_per_rad,
                           "k": r.k_nm_per_rad, "residual": r.residual} for r in self.table]}


def static_derivatives(driver, speed_mps: float, step_s: float = 1e-3,
                       d_theta: float = 1e-5, d_rate: float = 1e-4) -> dict:
    """Central differences of the torque over one step from trim.

    Each perturbed step starts from trim (the saved trim state where the FMU
    supports state get/set, else re-settled). This is the response within one
    communication step: for a hydraulic joint the instantaneous (oil-spring)
    behaviour, not the low-frequency k and c.
    """
    out = {}
    for name, (th, s), delta in (("dM_dtheta_nm_per_rad", (d_theta, 0.0), d_theta),
                                 ("dM_ds_nms_per_rad", (0.0, d_rate), d_rate)):
        m = []
        for sign in (1, -1):
            back_to_trim(driver, speed_mps, step_s)
            m.append(driver.step(sign * th, sign * s, speed_mps, step_s)["torque_nm"])
        out[name] = (m[0] - m[1]) / (2 * delta)
    out["step_s"] = step_s
    out["from_saved_state"] = driver.has_trim
    out["note"] = ("torque change within one communication step from trim: for a hydraulic "
                   "joint the instantaneous oil-spring stiffness and damping, not the "
                   "low-frequency equivalent c, k (c_nms_per_rad, k_nm_per_rad) of the maps")
    back_to_trim(driver, speed_mps, step_s)
    return out


def linearize(driver, speed_mps: float, freqs_hz=DEFAULT_FREQS_HZ, amps_rad=None,
              f_equivalent_hz: float | None = None, progress=None) -> Linearization:
    """Trim, identify over ``freqs_hz`` × ``amps_rad`` and pick the equivalent (c, k)."""
    amps = sorted(amps_rad or [math.radians(a) for a in DEFAULT_AMPS_DEG])
    trim = settle(driver, speed_mps)
    driver.save_trim()
    lin = Linearization(trim)
    freqs = sorted(set(float(f) for f in freqs_hz))
    if f_equivalent_hz:       # the critical-mode frequency replaces a requested one within 1 %
        freqs = sorted({f for f in freqs if abs(f / f_equivalent_hz - 1) > 0.01} | {f_equivalent_hz})
    for a in amps:
        for f in freqs:
            if a != amps[0] and f not in (freqs[0], f_equivalent_hz, freqs[-1]) and len(freqs) > 3:
                continue      # amplitude sweep at a few frequencies only (cost)
            lin.table.append(identify(driver, f, a, speed_mps=speed_mps))
            back = back_to_trim(driver, speed_mps, default_step(f))
            if back is not None:
                lin.trim = TrimReport(lin.trim.settled and back.settled, lin.trim.time_s,
                                      lin.trim.max_rate, lin.trim.outputs,
                                      max(lin.trim.resettle_s, back.time_s))
            if progress:
                progress(f, a)
    lin.frequency_hz = f_equivalent_hz or freqs[len(freqs) // 2]
    lin.amplitude_rad = amps[0]
    lin.static = static_derivatives(driver, speed_mps)
    return lin


def plot(lin: Linearization, path, title: str) -> None:
    """Bode-like k(f), c(f) per amplitude."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..bus.plots import legend_outside, save_figure
    fig, (ax_k, ax_c) = plt.subplots(2, 1, figsize=(8, 7), sharex=True, dpi=100)
    amps = sorted({r.amplitude_rad for r in lin.table})
    for a in amps:
        rows = sorted((r for r in lin.table if r.amplitude_rad == a), key=lambda r: r.frequency_hz)
        f = np.array([r.frequency_hz for r in rows])
        # a line only through a full frequency sweep; a few points stay markers
        style = "o-" if len(rows) > 3 else "o"
        ax_k.semilogx(f, [r.k_nm_per_rad for r in rows], style, label=f"θ_a = {math.degrees(a):.2g}°")
        ax_c.semilogx(f, [r.c_nms_per_rad for r in rows], style)
    eq = lin.equivalent()
    for ax, y in ((ax_k, eq.k_nm_per_rad), (ax_c, eq.c_nms_per_rad)):
        ax.axvline(eq.frequency_hz, color="grey", ls="--", lw=1)
        ax.plot([eq.frequency_hz], [y], "k*", ms=12)
        ax.grid(alpha=0.3, which="both")
    ax_k.set_ylabel("k [N m/rad]")
    ax_c.set_ylabel("c [N m s/rad]")
    ax_c.set_xlabel("frequency [Hz]")
    ax_k.set_title(title + f"\nequivalent at {eq.frequency_hz:.3g} Hz (critical mode), "
                   f"{math.degrees(eq.amplitude_rad):.2g}°: c = {eq.c_nms_per_rad:.4g}, "
                   f"k = {eq.k_nm_per_rad:.4g}", fontsize=9)
    legend_outside(ax_k, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


class FmuLinearization(NamedTuple):
    """:func:`linearize_fmu`'s result: the linearization, the critical-mode frequency, notices."""

    linearization: Linearization
    critical_mode_hz: float
    notices: list


def linearize_fmu(joint: JointSpec, load: str = "empty", speed_kmh: float = 40.0,
                  freqs_hz=DEFAULT_FREQS_HZ, amps_deg=None, progress=None) -> FmuLinearization:
    """Linearize a joint FMU at the critical-mode frequency of ``load`` at ``speed_kmh``.

    ``progress(frequency_hz, amplitude_deg)`` is called after each experiment.
    """
    f_crit = critical_mode_frequency(build_case(load, 0, 0), speed_kmh)
    amps = [math.radians(a) for a in amps_deg] if amps_deg else None
    report = (lambda f, a: progress(f, math.degrees(a))) if progress else None
    with joint.driver() as drv:
        lin = linearize(drv, speed_kmh / 3.6, freqs_hz, amps, f_crit, report)
    return FmuLinearization(lin, f_crit, list(drv.notices))
