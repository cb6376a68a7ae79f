"""Characteristic curves M(θ) at constant articulation rate (paper Figs. 3 and 4).

Protocol (../shared/specs/joint.md §8, P2): from trim, a periodic triangle θ between ±θ_max at
rate |s|; the second cycle's ascending branch gives M(θ) at +|s| and its
descending branch M(θ) at −|s|. Any joint FMU works (through a joint map).
"""
from __future__ import annotations

import io
import math

import numpy as np

from ..master import ConfigError
from ..bus.plots import legend_outside, save_figure
from ..master import atomic_write_text

CSV_HEADER = "s_radps,theta_rad,torque_nm"


def sweep(driver, rates_radps, theta_max_rad: float, step_s: float = 1e-3,
          speed_mps: float = 0.0, record_every: int = 10) -> list[tuple]:
    """(s, θ, M) rows of the settled triangle cycle for each rate in ``rates_radps`` (> 0).

    One continuous run from trim: up to +θ_max at the first rate, then per rate one
    settling cycle and one recorded cycle (descending at −s, ascending at +s), so
    the FMU is instantiated once and needs no state save/restore.
    """
    rates = [float(r) for r in rates_radps]
    if not rates or min(rates) <= 0 or not 0 < theta_max_rad < math.pi / 2:
        raise ConfigError(f"need rates > 0 and 0 < theta_max < 90 deg, got s = {rates}, "
                          f"theta_max = {theta_max_rad} rad")
    driver.start(0.0, speed_mps)
    theta, rows = 0.0, []

    def ramp(s, n, record):
        nonlocal theta
        for k in range(n):
            out = driver.step(theta, s, speed_mps, step_s)
            theta += s * step_s
            if record and (k % record_every == 0 or k == n - 1):
                rows.append((s, theta, out["torque_nm"]))
    for i, rate in enumerate(rates):
        quarter = int(round(theta_max_rad / rate / step_s))
        if i == 0:
            ramp(rate, quarter, False)
        theta = theta_max_rad      # the ramps end at ±θ_max up to rounding; pin it
        for record in (False, True):
            ramp(-rate, 2 * quarter, record)
            ramp(+rate, 2 * quarter, record)
    return rows


def _ramp_case(args) -> list[tuple]:
    """One P1 ramp in a fresh process: from trim, θ = s t up to ±θ_max."""
    from ..bus.jointdrive import JointDriver, parse_joint_map
    fmu, joint_map, s, theta_max_rad, step_s, speed_mps, record_every = args
    rows = []
    with JointDriver(fmu, parse_joint_map(joint_map)) as drv:
        drv.start(0.0, speed_mps)
        theta, n = 0.0, int(round(theta_max_rad / abs(s) / step_s))
        for k in range(n):
            out = drv.step(theta, s, speed_mps, step_s)
            theta += s * step_s
            if k % record_every == 0 or k == n - 1:
                rows.append((s, theta, out["torque_nm"]))
    return rows


def ramps(fmu, joint_map: str, rates_radps, theta_max_rad: float, step_s: float = 1e-3,
          speed_mps: float = 0.0, record_every: int = 10) -> list[tuple]:
    """Protocol P1: from trim, θ = ±s t up to ±θ_max, each ramp in its own process.

    Shows the small-angle behaviour (slope k of mode 2, plateau of mode 1)
    without the history of a large cycle; every ramp starts from a fresh trim.
    """
    from ..master import needs_fresh_process, run_cases
    rates = [float(r) for r in rates_radps]
    if not rates or min(rates) <= 0 or not 0 < theta_max_rad < math.pi / 2:
        raise ConfigError(f"need rates > 0 and 0 < theta_max < 90 deg, got s = {rates}")
    cases = [(str(fmu), joint_map, sign * r, theta_max_rad, step_s, speed_mps, record_every)
             for r in rates for sign in (1, -1)]
    rows = []
    for res in run_cases(_ramp_case, cases, fresh=needs_fresh_process([fmu])):
        if isinstance(res, Exception):
            raise res
        rows.extend(res)
    return rows


def csv_text(rows) -> str:
    out = io.StringIO()
    out.write(CSV_HEADER + "\n")
    for s, th, m in rows:
        out.write(f"{s:.6g},{th:.8g},{m:.8g}\n")
    return out.getvalue()


def write_csv(rows, path) -> None:
    atomic_write_text(path, csv_text(rows))


def plot(rows, path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    data = np.array(rows)
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=110)
    rates = sorted(set(data[:, 0]), key=lambda r: (abs(r), r))
    colors = plt.cm.viridis(np.linspace(0, 0.85, max(len(rates) // 2, 1)))
    for r in rates:
        sel = data[:, 0] == r
        color = colors[sorted({abs(x) for x in rates}).index(abs(r)) % len(colors)]
        ax.plot(np.degrees(data[sel, 1]), data[sel, 2] / 1e3, color=color,
                ls="-" if r > 0 else "--", label=f"s = {r:+.3g} rad/s")
    ax.axhline(0, color="grey", lw=0.5)
    ax.axvline(0, color="grey", lw=0.5)
    ax.set_xlabel("θ [deg]")
    ax.set_ylabel("M [kN m] (resisting)")
    ax.set_title(title, fontsize=10)
    legend_outside(ax, fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def characteristic(joint, protocol: str, rates_radps, theta_max_rad: float, step_s: float = 1e-3,
                   speed_mps: float = 0.0) -> tuple[list[tuple], list[str]]:
    """M(θ) rows of a joint (:class:`cosim.bus.jointdrive.JointSpec`) and the binding notices.

    ``protocol`` is ``"cycle"`` (:func:`sweep`, one instance) or ``"ramp"`` (:func:`ramps`).
    """
    if protocol not in ("cycle", "ramp"):
        raise ConfigError(f"--protocol {protocol!r}: use 'cycle' or 'ramp'")
    with joint.driver() as drv:       # checks the FMU, map and parameters in every protocol
        notices = list(drv.notices)
        if protocol == "cycle":
            return sweep(drv, rates_radps, theta_max_rad, step_s, speed_mps), notices
    return ramps(joint.fmu, joint.joint_map, rates_radps, theta_max_rad, step_s, speed_mps), notices
