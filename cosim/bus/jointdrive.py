"""Driving a joint FMU alone, as a black box, with standard-named inputs and outputs.

The names and joint maps are those of :mod:`cosim.bus.interface`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..master import (
    ModelError, ModelInfo, SystemStructureError, load_model_info, make_slave, name_problems,
    start_value_setter, typed_values)
from .interface import JOINT, OPTIONAL_INPUTS, OPTIONAL_OUTPUTS, REQUIRED_INPUTS, \
    REQUIRED_OUTPUTS, bind_joint, parse_joint_map


@dataclass
class JointDriver:
    """A joint FMU instance with standard-named inputs and outputs.

    Parameters
    ----------
    path : str, Path or ModelInfo
        The FMU (or its model info, already loaded).
    joint_map : dict
        From :func:`cosim.bus.interface.parse_joint_map`.
    parameters : dict
        FMU variable name → start value, set before initialization.
    """

    path: object
    joint_map: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)

    def __post_init__(self):
        self.info = self.path if isinstance(self.path, ModelInfo) else load_model_info(self.path)
        self.ports, self.notices = bind_joint(self.info, self.joint_map)
        problems = name_problems(self.info, self.parameters)
        if problems:
            raise SystemStructureError("; ".join(problems))
        self.slave = None
        self.time = 0.0
        self._in = [self.ports[n] for n in REQUIRED_INPUTS + OPTIONAL_INPUTS if n in self.ports]
        self._out = [self.ports[n] for n in REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS if n in self.ports]

    def start(self, theta_rad: float = 0.0, speed_mps: float = 0.0) -> dict:
        """Instantiate and initialize at ``theta_rad`` and ``speed_mps``; return the outputs.

        A driver is started once: several experiments on one instance follow each other
        (see :func:`cosim.analysis.linearize.settle`); where the FMU can get and set its state,
        :meth:`save_trim` / :meth:`restore_trim` return it to trim exactly.
        """
        self.close()
        self.slave = make_slave(self.info, JOINT)
        self.slave.setup(0.0)
        for name, value in self.parameters.items():
            start_value_setter(self.slave, self.info.variables[name], value)
        self.slave.enter_initialization()
        self._set_slow(theta_rad, 0.0, speed_mps)
        self.slave.exit_initialization()
        # the drive's inputs are samples of smooth signals (a sine, a ramp, a constant): a
        # Model Exchange joint keeps its solver's history across their changes
        self.slave.declare_smooth_inputs([p.value_reference for p in self._in])
        # prebound raw ctypes calls (the hot path of identification and characteristics)
        self._write = self.slave.real_writer([p.value_reference for p in self._in])
        self._read = self.slave.real_reader([p.value_reference for p in self._out])
        self._do_step = self.slave.stepper()
        from ..master import drive_for
        self._drive = drive_for(self.slave, [p.value_reference for p in self._in],
                                [p.value_reference for p in self._out])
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

    def step_many(self, theta_rad, theta_dot_radps, speed_mps, dt: float) -> dict:
        """:meth:`step` for each element of the input sequences (one value each step): the
        outputs of every step as arrays, the same numbers (the compiled core where the FMU
        runs in this process, else one :meth:`step` after the other)."""
        import numpy as np
        n = len(theta_rad)
        if self._drive is None or not n:
            rows = [self.step(a, b, c, dt) for a, b, c in zip(theta_rad, theta_dot_radps,
                                                               speed_mps)]
            return {name: np.array([r[name] for r in rows]) for name, _ in self._out_scale}
        args = (np.asarray(theta_rad, float), np.asarray(theta_dot_radps, float),
                np.asarray(speed_mps, float))
        inputs = np.column_stack([args[i] * inv for i, inv in self._in_scale])
        t_base, s0 = (self.time, 0) if dt != self._dt else (self._t_base, self._steps)
        times = t_base + np.arange(s0, s0 + n) * dt
        times[0] = self.time
        raw, done, why, status = self._drive.run(inputs, times, dt)
        steps = done if why != 3 else done + 1       # a failed get follows a finished step
        if steps:
            self._t_base, self._dt, self._steps = t_base, dt, s0 + steps
            self.time = self._t_base + self._steps * dt
        out = {name: raw[:, j] * scale for j, (name, scale) in enumerate(self._out_scale)}
        bad = ~np.isfinite(np.column_stack(list(out.values()))).all(axis=1) if out else []
        if not why and np.any(bad):     # finite from the FMU, not once scaled: as step() says
            row = int(np.argmax(bad))
            self.time = self._t_base + (s0 + row + 1) * dt
            raise ModelError(f"{self.info.path.name}: non-finite output at t = {self.time:.6g} "
                             f"s: { {k: float(v[row]) for k, v in out.items()} }")
        if why:
            self._raise(why, status, dt, {k: float(v[-1]) for k, v in out.items()} if done
                        else {})
        return out

    def _raise(self, why: int, status: int, dt: float, last: dict) -> None:
        """What :meth:`step` raises where the core stopped."""
        from ..master import STATUS
        if why in (1, 3):
            self.slave.note_status(status)
            raise self.slave.call_error("fmi2SetReal" if why == 1 else "fmi2GetReal",
                                        STATUS.get(status, status))
        if why == 2:
            word = self.slave.step_status(status, self.time, dt)    # raises on error, fatal
            raise ModelError(f"{self.info.path.name}: doStep at t = {self.time:.6g} s returned "
                             f"{word}; FMU log: {self.slave.log_tail()}")
        raise ModelError(f"{self.info.path.name}: non-finite output at t = {self.time:.6g} s: "
                         f"{last}")

    def close(self) -> None:
        if self.slave is not None:
            self.slave.close()
            self.slave = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@dataclass(frozen=True)
class JointSpec:
    """A joint FMU as a user names it: path, joint map and parameter assignments.

    ``params`` are ``NAME=VALUE`` (or ``joint.NAME=VALUE``) texts, values with
    optional units (:mod:`cosim.master.system.assignments`); ``option`` names their source
    in error messages.
    """

    fmu: str
    joint_map: str = ""
    params: tuple = ()
    option: str = "--param"

    def values(self, info: ModelInfo) -> dict:
        """The parameter values typed for the FMU of ``info`` (ConfigError naming each problem)."""
        return typed_values({JOINT: info}, self.params, self.option, default_instance=JOINT)[JOINT]

    def run_params(self) -> tuple:
        """The parameters as ``joint.NAME=VALUE`` texts for a bus run."""
        return tuple(p if p.strip().startswith(f"{JOINT}.") else f"{JOINT}.{p.strip()}"
                     for p in self.params)

    def driver(self) -> JointDriver:
        """A driver of this joint, everything checked before anything is instantiated."""
        info = load_model_info(self.fmu)
        return JointDriver(info, parse_joint_map(self.joint_map), self.values(info))
