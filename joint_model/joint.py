"""Joint models with a co-simulation step interface: hydraulic designs and the linear reference.

Both classes follow the FMU's contract (../shared/specs/joint.md §1): inputs θ_k, s_k (and the
vehicle speed) are held over a communication step as θ(t_k + τ) = θ_k + s_k τ;
the reported torque belongs to t_k + Δt with θ_k + s_k Δt and s_k.
"""
from __future__ import annotations

import math

from .circuit import Circuit, Outputs, Settings
from .design import Design, load_design
from .integrator import Bdf2


def _check_inputs(theta: float, s: float, speed_mps: float, dt: float) -> None:
    for name, value in (("theta_rad", theta), ("theta_dot_radps", s), ("speed_mps", speed_mps)):
        if not math.isfinite(value):
            raise ValueError(f"input {name} = {value!r} is not finite")
    if not dt > 0:
        raise ValueError(f"step size {dt!r} s must be > 0")


class HydraulicJoint:
    """A valve design integrated with BDF2 at sub-steps of at most ``max_substep_s``.

    Parameters
    ----------
    design : Design or str
        A :class:`~joint_model.design.Design` or a design name/path.
    settings : Settings
    max_substep_s : float
        Largest internal step [s] (1 ms default; ≤ 5 ms is acceptable for smooth inputs).
    input_order : int
        1: inputs held as the spec's first-order hold; 2: the rate extrapolated
        linearly from the previous step (see :meth:`step`).
    """

    def __init__(self, design, settings: Settings = Settings(), max_substep_s: float = 1e-3,
                 input_order: int = 2):
        if input_order not in (1, 2):
            raise ValueError(f"input_order = {input_order!r} must be 1 or 2")
        self.input_order = input_order
        if not isinstance(design, Design):
            design = load_design(design)
        if not max_substep_s > 0:
            raise ValueError(f"max_substep_s = {max_substep_s!r} must be > 0")
        self.circuit = Circuit(design, settings)
        self.max_substep_s = max_substep_s
        c = self.circuit
        typical = [1e5, 1e5] + [1e-4] * c.n_acc + ([1e-10] if c.prop else [])
        self.solver = Bdf2(c.tolerances(), typical, positive=(0, 1))
        self.energy_dissipated_j = 0.0
        self.last = Outputs(0.0, c.p_charge, c.p_charge, 0.0)
        self.reset()

    def reset(self, theta0: float = 0.0, speed_mps: float = 0.0) -> None:
        """Trim state (or the quasi-static preload at ``theta0``) and zero dissipated energy."""
        self.solver.reset(self.circuit.trim_state(speed_mps, theta0))
        self.theta_int = None      # set by the first step's θ input
        self.s_prev, self.dt_prev = None, 0.0
        self.energy_dissipated_j = 0.0
        self.last = self.circuit.outputs(self.solver.x, theta0, 0.0, speed_mps)

    def outputs(self, theta: float, s: float, speed_mps: float = 0.0) -> Outputs:
        """Outputs at the current state with the given inputs (direct feedthrough)."""
        return self.circuit.outputs(self.solver.x, theta, s, speed_mps)

    def step(self, theta: float, s: float, speed_mps: float, dt: float) -> Outputs:
        """Advance by ``dt`` [s]; return the outputs at the step end.

        Input path inside the step (τ ∈ [0, Δt]), for ``input_order`` = 1 the
        spec's first-order hold θ_k + s_k τ, for 2 (default) with the rate's
        slope a = (s_k − s_{k−1})/Δt_{k−1} extrapolated from the previous step::

            θ(τ) = θ_k + s_k τ + ½ a τ² + (θ_int − θ_k)(1 − τ/Δt)

        θ_int is where the previous step's path ended, so the displaced oil
        volume is continuous; the last term spreads a mismatch over the step.
        Why: with s merely held, the displacement ∫s dt lags θ by s Δt/2 and
        BDF2 lags a piecewise-constant rate by another Δt/2; for the stiff
        design Bhi that is an apparent damping error of −k Δt/2 (8 % at 1 ms).
        """
        _check_inputs(theta, s, speed_mps, dt)
        c = self.circuit
        n = max(1, math.ceil(dt / self.max_substep_s - 1e-9))
        h = dt / n
        th_start = theta if self.theta_int is None else self.theta_int
        a = 0.0
        if self.input_order == 2 and self.s_prev is not None:
            a = (s - self.s_prev) / self.dt_prev
        mismatch = (theta - th_start) / dt

        def path(tau):
            return (theta + s * tau + 0.5 * a * tau * tau - mismatch * (dt - tau),
                    s + a * tau + mismatch)

        def make_f(tau):
            th, rate = path(tau)
            return lambda x: c.rhs(x, th, rate, speed_mps)
        # the previous step ended where this one starts: its end power opens the trapezoid
        p_start = self.last.power_dissipated_w if self.theta_int is not None else \
            c.outputs(self.solver.x, th_start, path(0.0)[1], speed_mps).power_dissipated_w
        for i in range(n):
            self.solver.advance(make_f, i * h, h)
            out = c.outputs_after_solve(self.solver.x, *path((i + 1) * h))
            self.energy_dissipated_j += 0.5 * h * (p_start + out.power_dissipated_w)
            p_start = out.power_dissipated_w
        self.theta_int = path(dt)[0]
        self.s_prev, self.dt_prev = s, dt
        self.last = out
        return out

    def get_state(self) -> dict:
        """Everything needed to resume exactly (JSON-serializable)."""
        return {"solver": self.solver.get_state(), "energy": self.energy_dissipated_j,
                "theta_int": self.theta_int, "s_prev": self.s_prev, "dt_prev": self.dt_prev,
                "last": list(self.last)}

    def set_state(self, state: dict) -> None:
        self.solver.set_state(state["solver"])
        self.theta_int = state["theta_int"]
        self.s_prev, self.dt_prev = state["s_prev"], float(state["dt_prev"])
        self.energy_dissipated_j = float(state["energy"])
        self.last = Outputs(*state["last"])


class LinearJoint:
    """Kelvin–Voigt joint M = c s + k θ, optionally with a series stiffness on the damper.

    With ``k_series_nm_per_rad`` the damper c sits in series with a spring k_s
    (Maxwell branch, state M_d), the whole in parallel with k:
    M = k θ + M_d, dM_d/dt = k_s (s − M_d / c), integrated exactly for the input
    path of the step. The input path is that of :meth:`HydraulicJoint.step`:
    with ``input_order`` = 2 the rate is extrapolated linearly from the previous
    step, s(τ) = s_k + a τ, so the reported torque belongs to the step end.
    """

    def __init__(self, c_nms_per_rad: float, k_nm_per_rad: float,
                 k_series_nm_per_rad: float | None = None, input_order: int = 2):
        for name, v in (("c_nms_per_rad", c_nms_per_rad), ("k_nm_per_rad", k_nm_per_rad)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r} must be finite and >= 0")
        if k_series_nm_per_rad is not None and not k_series_nm_per_rad > 0:
            raise ValueError(f"k_series_nm_per_rad = {k_series_nm_per_rad!r} must be > 0")
        if input_order not in (1, 2):
            raise ValueError(f"input_order = {input_order!r} must be 1 or 2")
        self.c, self.k, self.k_s = c_nms_per_rad, k_nm_per_rad, k_series_nm_per_rad
        self.input_order = input_order
        self.reset()

    def reset(self, theta0: float = 0.0, speed_mps: float = 0.0) -> None:
        self.m_damper = 0.0
        self.energy_dissipated_j = 0.0
        self.s_prev, self.dt_prev = None, 0.0
        self.last = self.outputs(theta0, 0.0)

    def outputs(self, theta: float, s: float, speed_mps: float = 0.0) -> Outputs:
        if self.k_s is None:
            m_d, power = self.c * s, self.c * s * s
        else:
            m_d = self.m_damper
            power = m_d * m_d / self.c if self.c > 0 else 0.0
        return Outputs(self.k * theta + m_d, 0.0, 0.0, power)

    def _damper_at(self, m0: float, s0: float, a: float, tau: float) -> float:
        """Exact Maxwell damper torque after τ with s(τ) = s0 + a τ."""
        tm = self.c / self.k_s
        return self.c * (s0 + a * tau) - self.c * a * tm + \
            (m0 - self.c * s0 + self.c * a * tm) * math.exp(-tau / tm)

    def step(self, theta: float, s: float, speed_mps: float, dt: float) -> Outputs:
        _check_inputs(theta, s, speed_mps, dt)
        a = 0.0
        if self.input_order == 2 and self.s_prev is not None:
            a = (s - self.s_prev) / self.dt_prev
        s_end = s + a * dt
        theta_end = theta + s * dt + 0.5 * a * dt * dt
        if self.k_s is None:
            # ∫ c s(τ)² dτ for the linear rate
            self.energy_dissipated_j += self.c * (s * s * dt + s * a * dt * dt + a * a * dt ** 3 / 3)
        elif self.c > 0:
            m0 = self.m_damper
            mid = self._damper_at(m0, s, a, dt / 2)
            self.m_damper = self._damper_at(m0, s, a, dt)
            # Simpson's rule on M_d²/c (smooth over the step)
            self.energy_dissipated_j += dt / 6 * (m0 ** 2 + 4 * mid ** 2 + self.m_damper ** 2) / self.c
        else:
            self.m_damper = 0.0
        self.s_prev, self.dt_prev = s, dt
        self.last = self.outputs(theta_end, s_end)
        return self.last

    def get_state(self) -> dict:
        return {"m_damper": self.m_damper, "energy": self.energy_dissipated_j,
                "s_prev": self.s_prev, "dt_prev": self.dt_prev, "last": list(self.last)}

    def set_state(self, state: dict) -> None:
        self.m_damper = float(state["m_damper"])
        self.energy_dissipated_j = float(state["energy"])
        self.s_prev, self.dt_prev = state["s_prev"], float(state["dt_prev"])
        self.last = Outputs(*state["last"])
