"""FMI 2.0 co-simulation shells (pythonfmu) over the joint physics.

Interface shared by every joint FMU (hydraulic designs and the linear joint):

=====================  =========  ==================================================
name                   causality  meaning
=====================  =========  ==================================================
theta_rad              input      articulation angle θ (trailer vs front, CCW +)
theta_dot_radps        input      articulation rate s = dθ/dt
speed_mps              input      vehicle speed (used by scheduled designs only)
torque_nm              output     joint reaction torque M, *resisting* (M ≈ c s + k θ)
p_x_pa, p_y_pa         output     line pressures [Pa abs] (0 for the linear joint)
power_dissipated_w     output     dissipated power at the step end
energy_dissipated_j    output     dissipated energy since the start
=====================  =========  ==================================================

A design FMU carries its design file as ``resources/design.toml``.
"""
from __future__ import annotations

import math
import os
import traceback

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from .circuit import Settings
from .design import load_design
from .joint import HydraulicJoint, LinearJoint

_OUTPUTS = (("torque_nm", "joint reaction torque [N m], resisting: M ~ c*s + k*theta"),
            ("p_x_pa", "pressure of line X [Pa abs]"), ("p_y_pa", "pressure of line Y [Pa abs]"),
            ("power_dissipated_w", "dissipated power [W]"),
            ("energy_dissipated_j", "dissipated energy since start [J]"))


class JointSlaveBase(Fmi2Slave):
    """Common variables, stepping and FMU state of the joint FMUs."""

    author = "buscosim"
    description = "Articulation joint of a pusher articulated bus"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.theta_rad = 0.0
        self.theta_dot_radps = 0.0
        self.speed_mps = 0.0
        self.torque_nm = self.p_x_pa = self.p_y_pa = 0.0
        self.power_dissipated_w = self.energy_dissipated_j = 0.0
        self.model = None
        for name, desc in (("theta_rad", "articulation angle [rad], CCW positive"),
                           ("theta_dot_radps", "articulation rate [rad/s]"),
                           ("speed_mps", "vehicle speed [m/s] (scheduled designs)")):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=desc))
        for name, desc in _OUTPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=desc))

    def _parameter(self, name, value, desc, integer=False):
        setattr(self, name, value)
        kind = Integer if integer else Real
        self.register_variable(kind(name, causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed, description=desc))

    def make_model(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def exit_initialization_mode(self):
        try:
            self.model = self.make_model()
            self.model.reset(self.theta_rad, self.speed_mps)
            self._publish(self.model.outputs(self.theta_rad, self.theta_dot_radps, self.speed_mps))
        except Exception as exc:   # reported through the FMU log, then fmi2Error
            self.log(f"initialization failed: {exc}", Fmi2Status.error, "logStatusError")
            raise
        return True

    def _publish(self, out):
        self.torque_nm, self.p_x_pa, self.p_y_pa, self.power_dissipated_w = out
        self.energy_dissipated_j = self.model.energy_dissipated_j

    def do_step(self, current_time, step_size):
        try:
            out = self.model.step(self.theta_rad, self.theta_dot_radps, self.speed_mps, step_size)
        except Exception as exc:
            self.log(f"doStep at t = {current_time:.6g} s failed: {exc}", Fmi2Status.error,
                     "logStatusError")
            if os.environ.get("BUSCOSIM_FMU_TRACEBACK"):
                self.log(traceback.format_exc(), Fmi2Status.error, "logStatusError")
            return False
        if not all(math.isfinite(v) for v in out):
            self.log(f"non-finite output at t = {current_time + step_size:.6g} s: {tuple(out)}",
                     Fmi2Status.error, "logStatusError")
            return False
        self._publish(out)
        return True

    # FMU state: the registered variables plus the model's internal state (JSON-able)
    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["__model__"] = None if self.model is None else self.model.get_state()
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        model_state = state.pop("__model__", None)
        super()._set_fmu_state(state)
        if model_state is not None:
            if self.model is None:
                self.model = self.make_model()
            self.model.set_state(model_state)


class HydraulicJointSlave(JointSlaveBase):
    """Hydraulic joint; the design comes from ``resources/design.toml``."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        design = load_design(os.path.join(self.resources, "design.toml"))
        self.design = design
        self.description = f"Hydraulic articulation joint, design {design.name}: {design.description}"
        self._parameter("temperature_c", design.temperature_c, "oil temperature [degC]")
        self._parameter("friction_scale", 1.0, "factor on seal friction (0 = off) [-]")
        self._parameter("k_mech_nm_per_rad", design.k_mech_nm_per_rad,
                        "mechanical centring spring [N m/rad]")
        self._parameter("max_substep_s", 1e-3, "largest internal BDF2 step [s]")
        self._parameter("input_order", 2, "input path in a step: 1 first-order hold, "
                        "2 rate extrapolated from the previous step", integer=True)

    def make_model(self):
        settings = Settings(self.temperature_c, self.friction_scale, self.k_mech_nm_per_rad)
        return HydraulicJoint(self.design, settings, self.max_substep_s, int(self.input_order))


class LinearJointSlave(JointSlaveBase):
    """Kelvin–Voigt reference joint M = c s + k θ (optional series stiffness on the damper)."""

    description = "Linear (Kelvin-Voigt) articulation joint M = c*s + k*theta"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._parameter("c_nms_per_rad", 0.0, "damping c [N m s/rad]")
        self._parameter("k_nm_per_rad", 0.0, "stiffness k [N m/rad]")
        self._parameter("k_series_nm_per_rad", 0.0,
                        "stiffness in series with the damper [N m/rad]; 0 = none (pure KV)")
        self._parameter("input_order", 2, "input path in a step: 1 first-order hold, "
                        "2 rate extrapolated from the previous step", integer=True)

    def make_model(self):
        ks = self.k_series_nm_per_rad if self.k_series_nm_per_rad > 0 else None
        return LinearJoint(self.c_nms_per_rad, self.k_nm_per_rad, ks, int(self.input_order))
