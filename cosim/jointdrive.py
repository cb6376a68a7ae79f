"""Driving a joint FMU alone, as a black box, through fmpy.

The standard joint interface is ``theta_rad``, ``theta_dot_radps``, ``speed_mps``
(inputs) and ``torque_nm`` (output, resisting). A *joint map* renames it for
FMUs from other tools: ``theta_rad=phi,torque_nm=Mz*-1`` means the FMU's ``phi``
carries θ and θ_std = phi × 1, and torque_nm = Mz × (−1). Only ``theta_rad``,
``theta_dot_radps`` and ``torque_nm`` are required; ``speed_mps`` and the extra
outputs are used when present.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field

from .errors import ConfigError, ModelError, SystemStructureError
from .fmu import ModelInfo, Slave, load_model_info, start_value_setter

REQUIRED_INPUTS = ("theta_rad", "theta_dot_radps")
OPTIONAL_INPUTS = ("speed_mps",)
REQUIRED_OUTPUTS = ("torque_nm",)
OPTIONAL_OUTPUTS = ("p_x_pa", "p_y_pa", "power_dissipated_w", "energy_dissipated_j")
STANDARD = REQUIRED_INPUTS + OPTIONAL_INPUTS + REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS


@dataclass(frozen=True)
class Port:
    """A standard quantity bound to an FMU variable: standard = variable × scale."""

    standard: str
    variable: str
    value_reference: int
    scale: float = 1.0


def parse_joint_map(text: str | None) -> dict:
    """``"theta_rad=phi,torque_nm=Mz*-1"`` → {standard: (variable, scale)}."""
    mapping = {}
    for item in filter(None, (x.strip() for x in (text or "").split(","))):
        std, sep, target = item.partition("=")
        std, target = std.strip(), target.strip()
        if not sep or not target:
            raise ConfigError(f"--joint-map item {item!r}: expected STANDARD=NAME or STANDARD=NAME*SCALE")
        if std not in STANDARD:
            raise ConfigError(f"--joint-map: unknown standard name {std!r}; valid: {', '.join(STANDARD)}")
        name, _, scale = target.partition("*")
        try:
            mapping[std] = (name.strip(), float(scale) if scale else 1.0)
        except ValueError:
            raise ConfigError(f"--joint-map item {item!r}: scale {scale!r} is not a number") from None
        if mapping[std][1] == 0:
            raise ConfigError(f"--joint-map item {item!r}: scale must not be 0")
    return mapping


def bind_joint(info: ModelInfo, joint_map: dict | None = None) -> tuple[dict, list[str]]:
    """Bind the standard names to variables of ``info``; return (ports, notices).

    Raises :class:`SystemStructureError` listing every missing or mis-typed
    required variable, with close-match suggestions.
    """
    joint_map = joint_map or {}
    ports, problems, notices = {}, [], []
    want = {n: "input" for n in REQUIRED_INPUTS + OPTIONAL_INPUTS}
    want.update({n: "output" for n in REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS})
    for std, causality in want.items():
        name, scale = joint_map.get(std, (std, 1.0))
        var = info.variables.get(name)
        required = std in REQUIRED_INPUTS + REQUIRED_OUTPUTS
        if var is None:
            if required or std in joint_map:
                close = difflib.get_close_matches(name, list(info.variables), n=3)
                problems.append(f"{info.path.name} has no variable {name!r} for {std}"
                                + (f" (close: {', '.join(close)})" if close else "")
                                + f"; map it with --joint-map {std}=NAME")
            else:
                notices.append(f"{info.path.name}: no {std}; skipped")
            continue
        if var.causality != causality or var.type != "Real":
            problems.append(f"{info.path.name}: {name} is a {var.type} {var.causality}, "
                            f"{std} needs a Real {causality}")
            continue
        ports[std] = Port(std, name, var.value_reference, scale)
    if problems:
        raise SystemStructureError("; ".join(problems))
    return ports, notices


@dataclass
class JointDriver:
    """A joint FMU instance with standard-named inputs and outputs.

    Parameters
    ----------
    path : str or Path
        The FMU.
    joint_map : dict
        From :func:`parse_joint_map`.
    parameters : dict
        FMU variable name → start value, set before initialization.
    """

    path: object
    joint_map: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)

    def __post_init__(self):
        self.info = load_model_info(self.path)
        self.ports, self.notices = bind_joint(self.info, self.joint_map)
        unknown = [n for n in self.parameters if n not in self.info.variables]
        if unknown:
            raise SystemStructureError(f"{self.info.path.name}: unknown parameter(s) {unknown}; "
                                       f"variables: {', '.join(self.info.variables)}")
        self.slave = None
        self.time = 0.0
        self._in = [self.ports[n] for n in REQUIRED_INPUTS + OPTIONAL_INPUTS if n in self.ports]
        self._out = [self.ports[n] for n in REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS if n in self.ports]

    def start(self, theta_rad: float = 0.0, speed_mps: float = 0.0) -> dict:
        """Instantiate and initialize at ``theta_rad`` and ``speed_mps``; return the outputs.

        A driver is started once: several experiments on one instance follow each other
        (see :func:`cosim.linearize.settle`); where the FMU can get and set its state,
        :meth:`save_trim` / :meth:`restore_trim` return it to trim exactly.
        """
        self.close()
        self.slave = Slave(self.info, "joint")
        self.slave.setup(0.0)
        for name, value in self.parameters.items():
            start_value_setter(self.slave, self.info.variables[name], value)
        self.slave.enter_initialization()
        self._set_slow(theta_rad, 0.0, speed_mps)
        self.slave.exit_initialization()
        # prebound raw ctypes calls (the hot path of identification and characteristics)
        self._write = self.slave.real_writer([p.value_reference for p in self._in])
        self._read = self.slave.real_reader([p.value_reference for p in self._out])
        self._do_step = self.slave.stepper()
        order = REQUIRED_INPUTS + OPTIONAL_INPUTS       # the argument order of step()
        self._in_scale = [(order.index(p.standard), 1.0 / p.scale) for p in self._in]
        self._out_scale = [(p.standard, p.scale) for p in self._out]
        self.time = 0.0
        self._steps = 0
        self._dt = None
        return self._get()

    @property
    def can_save_state(self) -> bool:
        """True if the FMU declares ``canGetAndSetFMUstate``."""
        return bool(self.info.can_get_set_state)

    def save_trim(self) -> bool:
        """Save the current FMU state as the trim (if supported); return whether it was saved.

        The saved state is kept for the driver's life and not freed: PythonFMU 0.7.0
        binaries over-release it in ``fmi2FreeFMUstate`` and crash the process.
        """
        self._trim = None
        if self.can_save_state:
            self._trim = (self.slave.get_state(), self.time)
        return self._trim is not None

    @property
    def has_trim(self) -> bool:
        return getattr(self, "_trim", None) is not None

    def restore_trim(self) -> None:
        """Set the FMU back to the state saved by :meth:`save_trim` (time included)."""
        state, time_s = self._trim
        self.slave.set_state(state)
        self.time, self._dt = time_s, None

    @property
    def started(self) -> bool:
        return self.slave is not None

    def _set_slow(self, theta, s, speed):
        values = {"theta_rad": theta, "theta_dot_radps": s, "speed_mps": speed}
        self.slave.set_real([p.value_reference for p in self._in],
                            [values[p.standard] / p.scale for p in self._in])

    def _get(self) -> dict:
        return {name: v * scale for (name, scale), v in zip(self._out_scale, self._read())}

    def step(self, theta_rad: float, theta_dot_radps: float, speed_mps: float, dt: float) -> dict:
        """Set inputs at the current time, advance by ``dt``; return the outputs at its end."""
        args = (theta_rad, theta_dot_radps, speed_mps)
        self._write([args[i] * inv for i, inv in self._in_scale])
        status = self._do_step(self.time, dt)
        if status != "ok":
            raise ModelError(f"{self.info.path.name}: doStep at t = {self.time:.6g} s returned "
                             f"{status}; FMU log: {self.slave.log_tail()}")
        if dt != self._dt:                 # time = t_base + k dt for each run of equal steps
            self._t_base, self._steps, self._dt = self.time, 0, dt
        self._steps += 1
        self.time = self._t_base + self._steps * dt
        out = self._get()
        if not all(math.isfinite(v) for v in out.values()):
            raise ModelError(f"{self.info.path.name}: non-finite output at t = {self.time:.6g} s: {out}")
        return out

    def close(self) -> None:
        if self.slave is not None:
            self.slave.close()
            self.slave = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
