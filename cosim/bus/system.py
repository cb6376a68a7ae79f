"""The default bus system: the vehicle FMU and a joint FMU connected through the joint map."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from vehicle_model import interface as vehicle

from ..master import (
    ConfigError, Connection, Event, Experiment, FmuFileError, SandboxSettings, SystemSpec,
    load_model_info, typed_values)
from .interface import JOINT, OPTIONAL_INPUTS, OPTIONAL_OUTPUTS, VEHICLE, VEHICLE_RECORD, \
    bind_joint, parse_joint_map
from .scenario import GUST_AT_S, GUST_DURATION_S, GUST_FORCE_N

from .defaults import DEFAULT_JOINT_FMU, DEFAULT_VEHICLE_FMU  # noqa: F401 (re-exported)


@dataclass(frozen=True)
class RunOptions:
    """Options of a bus run (``buscosim run`` without ``--system``), SI units.

    ``params`` are ``INSTANCE.NAME=VALUE`` texts (instances ``vehicle``, ``joint``;
    values with optional units, see :mod:`cosim.master.system.assignments`).
    """

    joint_fmu: str = DEFAULT_JOINT_FMU
    vehicle_fmu: str = DEFAULT_VEHICLE_FMU
    joint_map: str = ""
    #: where the user wrote the map, for the messages that say how to fix it
    joint_map_option: str = "--joint-map"
    load: str = "empty"
    speed_mps: float = 40 / 3.6
    stop_s: float = 60.0
    step_s: float = 1e-3
    gust_n: float = GUST_FORCE_N
    gust_at_s: float = GUST_AT_S
    gust_duration_s: float = GUST_DURATION_S
    params: tuple = ()
    algorithm: str = "gauss-seidel"
    extrapolate: bool = False
    decimation: int = 1
    isolate: str = "auto"
    engine: str = "auto"             # the stepping loop: auto, core (compiled), python
    step_timeout_s: float | None = None
    tolerance: float | None = None
    #: the sandbox of the run's process (cosim.master.sandbox; README: Faults)
    sandbox: SandboxSettings = SandboxSettings()
    #: tell the FMUs the stop time (--tell-stop-time; cosim.master.system.spec.Experiment)
    stop_time_defined: bool = False

    def __post_init__(self):
        from vehicle_model.params import LOAD_CASES
        problems = _type_problems(self)
        if self.load not in LOAD_CASES:
            near = [c for c in LOAD_CASES if c.lower() == str(self.load).lower()]
            problems.append(f"--load {self.load!r}: no such load case"
                            + (f" (did you mean {near[0]!r}? names are lower case)" if near
                               else "") + f"; valid: {', '.join(LOAD_CASES)}")
        if problems:
            raise ConfigError("; ".join(problems))


#: the options that are numbers in SI units (a script's ``speed_mps="50"`` is said, not a
#: TypeError deep in the run), and those that are whole numbers
_NUMBERS = ("speed_mps", "stop_s", "step_s", "gust_n", "gust_at_s", "gust_duration_s")
_OPTIONAL_NUMBERS = ("step_timeout_s", "tolerance")


def _type_problems(opts) -> list[str]:
    """Every option of ``opts`` whose value is not of its kind, each named with a fix."""
    import numbers

    def real(x):
        return isinstance(x, numbers.Real) and not isinstance(x, bool)
    problems = [f"{name} = {getattr(opts, name)!r}: give a number (SI units: "
                f"{'m/s' if name == 'speed_mps' else 'N' if name == 'gust_n' else 's'})"
                for name in _NUMBERS if not real(getattr(opts, name))]
    problems += [f"{name} = {getattr(opts, name)!r}: give a number or None"
                 for name in _OPTIONAL_NUMBERS
                 if getattr(opts, name) is not None and not real(getattr(opts, name))]
    if not isinstance(opts.decimation, numbers.Integral) or isinstance(opts.decimation, bool) \
            or opts.decimation < 1:
        problems.append(f"decimation = {opts.decimation!r}: give a whole number >= 1")
    return problems


def bus_fmu_info(path, option: str):
    """The model info of a bus FMU; a missing default FMU says how to build it."""
    try:
        return load_model_info(path)
    except FmuFileError as exc:
        if "no such FMU file" in str(exc):
            raise FmuFileError(f"{exc} ({option}; build our FMUs with `buscosim build --out "
                               f"{Path(path).parent}` or give another {option})") from None
        raise


def joint_ports(opts: RunOptions) -> dict:
    """The joint FMU's variables bound to the standard interface (see cosim.bus.interface)."""
    return bind_joint(bus_fmu_info(opts.joint_fmu, "--joint"), parse_joint_map(opts.joint_map))[0]


def default_system(opts: RunOptions) -> tuple[SystemSpec, list[str]]:
    """Vehicle + joint system; returns (spec, notices about skipped optional joint variables)."""
    spec, notices, _ = bus_spec(opts)
    return spec, notices


def bus_spec(opts: RunOptions) -> tuple[SystemSpec, list[str], dict]:
    """:func:`default_system` and the joint's ports (bound once: the run's CSV derives the
    standard columns from them)."""
    joint_info = bus_fmu_info(opts.joint_fmu, "--joint")
    vehicle_info = bus_fmu_info(opts.vehicle_fmu, "--vehicle")
    ports, notices = bind_joint(joint_info, parse_joint_map(opts.joint_map))
    # the joint builds its own path from θ_k, s_k: never extrapolate those (cosim.master.execution.algorithm)
    conns = [Connection(f"{VEHICLE}.{std}", f"{JOINT}.{ports[std].variable}", 1.0 / ports[std].scale,
                        extrapolate=False)
             for std in ("theta_rad", "theta_dot_radps") + OPTIONAL_INPUTS if std in ports]
    torque = ports["torque_nm"]
    conns.append(Connection(f"{JOINT}.{torque.variable}", f"{VEHICLE}.{vehicle.TORQUE_INPUT}",
                            torque.scale))
    given = typed_values({VEHICLE: vehicle_info, JOINT: joint_info}, opts.params)
    starts = {VEHICLE: {"load_case": opts.load, "speed0_mps": opts.speed_mps, **given[VEHICLE]},
              JOINT: given[JOINT]}
    record = [f"{VEHICLE}.{v}" for v in VEHICLE_RECORD]
    record += [f"{JOINT}.{ports[s].variable}" for s in ("torque_nm",) + OPTIONAL_OUTPUTS
               if s in ports]
    # the joint's own θ, s inputs: the standard columns are computed from them
    record += [f"{JOINT}.{ports[s].variable}" for s in ("theta_rad", "theta_dot_radps")]
    spec = SystemSpec(
        components={VEHICLE: (opts.vehicle_fmu, starts[VEHICLE]),
                    JOINT: (opts.joint_fmu, starts[JOINT])},
        connections=tuple(conns),
        experiment=Experiment(0.0, opts.stop_s, opts.step_s, opts.algorithm, opts.extrapolate,
                              opts.decimation, tolerance=opts.tolerance, isolate=opts.isolate,
                              step_timeout_s=opts.step_timeout_s, engine=opts.engine,
                              stop_time_defined=opts.stop_time_defined, sandbox=opts.sandbox),
        record=tuple(record),
        events=(Event("gust", {"start_s": opts.gust_at_s, "duration_s": opts.gust_duration_s,
                               "force_n": opts.gust_n}),) if opts.gust_n else (),
    )
    return spec, notices, ports
