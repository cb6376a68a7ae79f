"""FMI 2.0 co-simulation shell (pythonfmu) over the nonlinear single-track model.

Inputs are held over a communication step; the model is integrated with
classical RK4 at sub-steps of at most ``max_substep_s``. The speed is held by
the traction force (straight-ahead running at constant speed, as the paper's
manoeuvres). Outputs belong to the end of the step.
"""
from __future__ import annotations

import math
import os
import traceback

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from . import params as vp
from .interface import INPUTS, OUTPUTS, PARAMETERS, TYRE_DESCRIPTION, TYRE_PARAMETER
from .physics import Inputs, evaluate, rk4_step, trailer_lateral_acceleration

_FROM_LOAD = ("m_F", "m_R", "J_F", "J_R")


class VehicleSlave(Fmi2Slave):
    """Pusher articulated bus, 4-dof single-track model with constant speed."""

    author = "buscosim"
    description = "Nonlinear 4-dof single-track model of a pusher articulated bus (held speed)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, desc in INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=desc))
        for name, desc in OUTPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=desc))
        default = vp.VehicleParams()
        for name, (field_name, desc) in PARAMETERS.items():
            setattr(self, name, 0.0 if field_name in _FROM_LOAD else getattr(default, field_name))
            self._param(Real(name, causality=Fmi2Causality.parameter,
                             variability=Fmi2Variability.fixed, description=desc))
        self.load_case = "empty"
        self._param(String("load_case", causality=Fmi2Causality.parameter,
                           variability=Fmi2Variability.fixed,
                           description="empty, full, front_empty_trailer_full, front_full_trailer_empty"))
        self.tyre = "linear"
        self._param(String(TYRE_PARAMETER, causality=Fmi2Causality.parameter,
                           variability=Fmi2Variability.fixed, description=TYRE_DESCRIPTION))
        self.speed0_mps = 40 / 3.6
        self._param(Real("speed0_mps", causality=Fmi2Causality.parameter,
                         variability=Fmi2Variability.fixed, description="initial (held) speed [m/s]"))
        self.theta0_rad = 0.0
        self._param(Real("theta0_rad", causality=Fmi2Causality.parameter,
                         variability=Fmi2Variability.fixed, description="initial articulation [rad]"))
        self.max_substep_s = 1e-3
        self._param(Real("max_substep_s", causality=Fmi2Causality.parameter,
                         variability=Fmi2Variability.fixed, description="largest RK4 step [s]"))
        self.theta_limit_deg = 60.0    # joints end-stop at 50–55 deg; past it: jackknifed
        self._param(Real("theta_limit_deg", causality=Fmi2Causality.parameter,
                         variability=Fmi2Variability.fixed,
                         description="|articulation| beyond which the bus has jackknifed and "
                                     "doStep fails (model validity) [deg]"))
        self.held_speed = 1
        self._param(Integer("held_speed", causality=Fmi2Causality.parameter,
                            variability=Fmi2Variability.fixed,
                            description="1: traction holds the speed (default); 0: free, no traction"))
        self.p = None
        self.state = None

    def _param(self, var):
        self.register_variable(var)

    def _build_params(self) -> vp.VehicleParams:
        base = vp.load_case(self.load_case)
        changes = {}
        for name, (field_name, _) in PARAMETERS.items():
            value = float(getattr(self, name))
            if field_name in _FROM_LOAD and value == 0.0:
                continue
            changes[field_name] = value
        return base.replace(tyre=str(self.tyre), **changes)

    def exit_initialization_mode(self):
        try:
            self.p = self._build_params()
            vp.validate_speed(self.speed0_mps, "speed0_mps")
            if not self.max_substep_s > 0:
                raise ValueError(f"max_substep_s = {self.max_substep_s} must be > 0")
            if not 0 < self.theta_limit_deg <= 180:
                raise ValueError(f"theta_limit_deg = {self.theta_limit_deg} must be in (0, 180]")
        except ValueError as exc:
            self.log(f"invalid parameters: {exc}", Fmi2Status.error, "logStatusError")
            raise
        self.state = (0.0, 0.0, 0.0, float(self.theta0_rad), float(self.speed0_mps), 0.0, 0.0, 0.0)
        self._publish()
        return True

    def _inputs(self) -> Inputs:
        return Inputs(self.steer_rad, self.joint_torque_nm, self.gust_force_n)

    def _publish(self):
        held = bool(self.held_speed)
        ev = evaluate(self.state, self._inputs(), self.p, held)
        X, Y, psi, th, u, v, r, s = self.state
        d = ev.derivative
        (self.x_m, self.y_m, self.psi_rad, self.theta_rad, self.speed_mps, self.v_mps,
         self.yaw_rate_radps, self.theta_dot_radps) = X, Y, psi, th, u, v, r, s
        self.trailer_yaw_rate_radps = r - s
        self.ay_front_mps2 = d[5] + u * r
        self.ay_trailer_mps2 = trailer_lateral_acceleration(self.state, d, self.p)
        ax = ev.axles
        self.alpha1_rad, self.alpha2_rad, self.alpha3_rad = ax.alpha1, ax.alpha2, ax.alpha3
        self.fy1_n, self.fy2_n, self.fy3_n = ax.Fy1, ax.Fy2, ax.Fy3
        self.traction_n = ev.traction_n

    def do_step(self, current_time, step_size):
        try:
            inputs = self._inputs()
            if not all(math.isfinite(v) for v in inputs):
                raise ValueError(f"non-finite input {inputs}")
            n = max(1, math.ceil(step_size / self.max_substep_s - 1e-9))
            h = step_size / n
            x = self.state
            for _ in range(n):
                x = rk4_step(x, inputs, self.p, h, bool(self.held_speed))
            if not all(math.isfinite(v) for v in x):
                raise ArithmeticError(f"state became non-finite: {x}")
            if abs(x[3]) > math.radians(self.theta_limit_deg):
                raise ArithmeticError(f"jackknifed: |theta| = {math.degrees(abs(x[3])):.1f} deg "
                                      f"beyond theta_limit_deg = {self.theta_limit_deg:g}")
            if not x[4] > vp.MIN_SPEED_MPS:
                raise ArithmeticError(f"speed {x[4]:.3g} m/s fell below {vp.MIN_SPEED_MPS} m/s")
            self.state = x
            self._publish()
        except Exception as exc:
            self.log(f"doStep at t = {current_time:.6g} s failed: {exc}", Fmi2Status.error,
                     "logStatusError")
            if os.environ.get("BUSCOSIM_FMU_TRACEBACK"):
                self.log(traceback.format_exc(), Fmi2Status.error, "logStatusError")
            return False
        return True

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["__state__"] = None if self.state is None else list(self.state)
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        x = state.pop("__state__", None)
        super()._set_fmu_state(state)
        if x is not None:
            self.state = tuple(x)
            if self.p is None:
                self.p = self._build_params()
