"""System description: components (FMUs), connections, experiment, recording and events.

A system is read from TOML (see docs/system-files.md), or built in code, and
validated completely before anything is instantiated: every problem is
collected and reported at once (unknown variables with close matches,
causality, types, fan-in, step and stop times). Unconnected inputs keep their
start values; that is reported as a notice, not an error.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

from .connections import connection_problems, unit_link
from cosim.master.errors import ConfigError, FmuFileError, SystemStructureError, UnsupportedFmuError
from cosim.master.model.info import ModelInfo, load_model_info
from cosim.master.sandbox.policy import SandboxSettings

ALGORITHMS = ("gauss-seidel", "jacobi")
MAX_STEPS = 2 ** 53                # t_k = t0 + k h needs k exact in a float


@dataclass(frozen=True)
class Connection:
    """``target = source × scale + offset`` (unit conversion and sign are explicit).

    ``unit = "deg->rad"`` sets scale and offset from the unit parser; ``convert``
    allows Real ↔ Integer (rounded to the nearest integer); ``explicit`` says that
    scale/offset were given on purpose (a unit mismatch is then accepted).
    """

    source: str          # "instance.variable" (an output)
    target: str          # "instance.variable" (an input)
    scale: float = 1.0
    offset: float = 0.0
    extrapolate: bool | None = None   # None: the experiment's setting
    unit: str | None = None
    convert: bool = False
    explicit: bool = False

    def __post_init__(self):
        if self.scale != 1.0 or self.offset != 0.0:
            object.__setattr__(self, "explicit", True)


@dataclass(frozen=True)
class Event:
    """A scenario event (manipulator): ``kind`` and its parameters (see cosim.master.execution.manipulators)."""

    kind: str
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Experiment:
    start_s: float = 0.0
    stop_s: float = 10.0
    step_s: float = 1e-3
    algorithm: str = "gauss-seidel"
    extrapolate: bool = False
    decimation: int = 1
    order: tuple = ()            # Gauss–Seidel order override (instance names)
    tolerance: float | None = None   # fmi2SetupExperiment; None: each FMU's default experiment
    isolate: str = "auto"            # always, never, auto (FMUs we did not build): remote.py
    step_timeout_s: float | None = None   # deadline of an isolated FMU's calls (default 60 s)
    engine: str = "auto"             # auto, core (compiled stepping core), python: core/
    # Tell the FMUs the stop time (stopTimeDefined)? Not unless asked. The standard allows
    # either (FMI 2.0.2 §2.1.6: told, an FMU may refuse a step beyond stopTime); telling it
    # gains a well-behaved FMU nothing in co-simulation, while some tools' CS FMUs then
    # integrate straight to the stop time in their first step (every output frozen at its
    # first value, status OK) and strict ones refuse a last step whose t + h exceeds stopTime
    # by rounding. libcosim leaves it undefined too; fmpy's simulate_fmu tells it. A system
    # file's component table may override it (SystemSpec.stop_time_defined).
    stop_time_defined: bool = False
    #: who confines the process that runs the FMUs: cosim.master.sandbox
    sandbox: SandboxSettings = SandboxSettings()


@dataclass(frozen=True)
class SystemSpec:
    """Everything needed to run a co-simulation; paths are absolute or relative to ``base``."""

    components: dict             # name -> (fmu path, {start values})
    connections: tuple = ()
    experiment: Experiment = Experiment()
    record: tuple = ()           # "inst.var"; empty = every output of every instance
    events: tuple = ()
    base: Path = Path(".")
    interfaces: dict = field(default_factory=dict)   # name -> co-simulation | model-exchange
    accept_problems: frozenset = frozenset()         # names whose validation problems are accepted
    stop_time_defined: dict = field(default_factory=dict)   # name -> bool, over the experiment's
    notes: tuple = ()                # what reading the file decided (an SSP's step source…)
    origins: dict = field(default_factory=dict)   # name -> where its FMU came from (archive:member)

    def tells_stop_time(self, name: str) -> bool:
        """Whether component ``name`` is told the stop time (its own setting, else the
        experiment's)."""
        return bool(self.stop_time_defined.get(name, self.experiment.stop_time_defined))


def split_name(text: str, what: str) -> tuple[str, str]:
    """``"vehicle.theta_rad"`` → ("vehicle", "theta_rad")."""
    inst, sep, var = str(text).strip().partition(".")
    if not sep or not inst or not var:
        raise ConfigError(f"{what} {text!r}: expected INSTANCE.VARIABLE")
    return inst, var


def experiment_problems(exp: Experiment) -> list[str]:
    """Step/stop/algorithm checks; the number of steps must be an integer."""
    out = []
    if exp.algorithm not in ALGORITHMS:
        out.append(f"experiment.algorithm = {exp.algorithm!r}; allowed: {', '.join(ALGORITHMS)}")
    if not (math.isfinite(exp.step_s) and exp.step_s > 0):
        out.append(f"experiment.step_s = {exp.step_s!r} must be > 0")
    if not (math.isfinite(exp.start_s) and math.isfinite(exp.stop_s)):
        out.append(f"experiment start_s = {exp.start_s!r}, stop_s = {exp.stop_s!r} must be finite")
        return out
    if exp.step_s > 0 and (exp.stop_s - exp.start_s) / exp.step_s > MAX_STEPS:
        out.append(f"(stop_s - start_s) / step_s = {(exp.stop_s - exp.start_s) / exp.step_s:.3g} "
                   f"steps: more than 2^53 steps cannot be counted exactly")
        return out
    if not exp.stop_s > exp.start_s:
        out.append(f"experiment.stop_s = {exp.stop_s!r} must be > start_s = {exp.start_s!r}")
    elif exp.step_s > 0:
        n = (exp.stop_s - exp.start_s) / exp.step_s
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            out.append(f"stop_s - start_s = {exp.stop_s - exp.start_s!r} s is not a multiple of "
                       f"step_s = {exp.step_s!r} s ({n:.6g} steps)")
    if exp.decimation < 1:
        out.append(f"experiment.decimation = {exp.decimation} must be >= 1")
    if exp.isolate not in ("auto", "always", "never"):
        out.append(f"experiment.isolate = {exp.isolate!r}; use auto, always or never")
    out += exp.sandbox.problems()
    if exp.engine not in ("auto", "core", "python"):
        out.append(f"experiment.engine = {exp.engine!r}; use auto, core or python")
    if exp.step_timeout_s is not None and not (math.isfinite(exp.step_timeout_s)
                                               and exp.step_timeout_s > 0):
        out.append(f"experiment.step_timeout_s = {exp.step_timeout_s!r} must be > 0")
    if exp.tolerance is not None and not (math.isfinite(exp.tolerance) and exp.tolerance > 0):
        out.append(f"experiment.tolerance = {exp.tolerance!r} must be > 0")
    return out


def n_steps(exp: Experiment) -> int:
    return int(round((exp.stop_s - exp.start_s) / exp.step_s))


def _fmu_notices(inst: str, info) -> list[str]:
    """What a user must know of one FMU, one line each: its accepted problems (how many, the
    first; ``inspect`` lists them), and that it has no outputs to record."""
    out = []
    name = info.path.name
    if info.problems:
        n = len(info.problems)
        out.append(f"{inst} ({name}): {n} model description problem{'s' * (n > 1)} accepted"
                   + (f" (first: {info.problems[0]}; `buscosim inspect {name}` lists them all)"
                      if n > 1 else f": {info.problems[0]}"))
    if not any(v.causality == "output" for v in info.variables.values()):
        local = next((v.name for v in info.variables.values() if v.causality == "local"), None)
        out.append(f"{inst} ({name}) has no outputs (its tool made them local): nothing of it "
                   "is recorded unless a system file names it in record"
                   + (f", e.g. record = [\"{inst}.{local}\"]" if local else ""))
    return out


def _named(exc, path: Path, origin: str | None) -> str:
    """An FMU error as the user knows the FMU: an SSP's ``archive.ssp:member``, not the
    folder it was extracted to."""
    return str(exc).replace(str(path), origin) if origin else str(exc)


@dataclass
class System:
    """A validated system: model infos loaded, names resolved, notices collected."""

    spec: SystemSpec
    infos: dict = field(default_factory=dict)          # instance -> ModelInfo
    notices: list = field(default_factory=list)
    unit_links: dict = field(default_factory=dict)     # (source, target) -> (scale, offset)

    def __post_init__(self):
        problems = experiment_problems(self.spec.experiment)
        self.notices[:0] = list(self.spec.notes)
        unloadable = []
        for name, (fmu, _) in self.spec.components.items():
            if name in self.infos:          # given by the caller (tests, SSP import)
                continue
            path = Path(fmu)
            if not path.is_absolute():
                path = self.spec.base / path
            origin = self.spec.origins.get(name)
            try:
                self.infos[name] = load_model_info(
                    path, self.spec.interfaces.get(name),
                    True if name in self.spec.accept_problems else None)
            except UnsupportedFmuError as exc:     # every component's reasons at once
                unloadable.append(f"components.{name}: {_named(exc, path, origin)}")
            except FmuFileError as exc:
                raise FmuFileError(f"components.{name}: {_named(exc, path, origin)}") from None
        if unloadable:
            raise SystemStructureError("invalid system: " + "; ".join(problems + unloadable))
        problems += self._start_value_problems()
        problems += connection_problems(self)
        problems += self._name_problems(self.spec.record, "record", None)
        if problems:
            raise SystemStructureError("invalid system: " + "; ".join(problems))
        self.unit_links = {}                 # (source, target) -> (scale, offset)
        for c in self.spec.connections:
            link = unit_link(c, self._lookup(c.source, "")[1], self._lookup(c.target, "")[1])
            if link is not None:
                self.unit_links[(c.source, c.target)] = link[:2]
                self.notices.append(link[2])
        connected = {c.target for c in self.spec.connections}
        for inst, info in self.infos.items():
            self.notices += _fmu_notices(inst, info)
            if info.capabilities.get("needsExecutionTool"):
                self.notices.append(f"{inst} ({info.path.name}) declares needsExecutionTool: "
                                    f"{info.generation_tool or 'the tool that exported it'} "
                                    "must be installed (and licensed) on this machine and on "
                                    "every sweep worker")
            starts = self.spec.components[inst][1]
            for v in info.variables.values():
                if v.causality == "input" and f"{inst}.{v.name}" not in connected:
                    given = starts.get(v.name, v.start)
                    self.notices.append(f"{inst}.{v.name} is not connected: start value "
                                        f"{given} is used")

    def _lookup(self, ref: str, what: str) -> tuple[str | None, object]:
        try:
            inst, var = split_name(ref, what)
        except ConfigError as exc:
            return str(exc), None
        if inst not in self.infos:
            close = difflib.get_close_matches(inst, list(self.infos), n=3)
            return (f"{what} {ref!r}: no instance {inst!r}"
                    + (f" (did you mean {', '.join(close)}?)" if close else "")), None
        info: ModelInfo = self.infos[inst]
        if var not in info.variables:
            close = difflib.get_close_matches(var, list(info.variables), n=3)
            return (f"{what} {ref!r}: {info.path.name} has no variable {var!r}"
                    + (f" (did you mean {', '.join(close)}?)" if close else "")), None
        return None, info.variables[var]

    def _name_problems(self, refs, what, causality):
        out = []
        for ref in refs:
            err, v = self._lookup(ref, what)
            if err:
                out.append(err)
            elif causality and v.causality not in causality:
                out.append(f"{what} {ref!r} is a {v.causality}, needs {' or '.join(causality)}")
        return out

    def _start_value_problems(self):
        out = []
        for inst, (_, starts) in self.spec.components.items():
            for name in starts:
                err, v = self._lookup(f"{inst}.{name}", f"components.{inst}.start")
                if err:
                    out.append(err)
                elif v.causality not in ("parameter", "input") or v.variability == "constant":
                    out.append(f"components.{inst}.start.{name}: a {v.variability} "
                               f"{v.causality} cannot be set")
        return out

    def recorded(self) -> list[str]:
        """Recorded variables: the spec's list, or every output that is not a String."""
        if self.spec.record:
            return list(self.spec.record)
        return [f"{inst}.{v.name}" for inst, info in self.infos.items()
                for v in info.variables.values() if v.causality == "output" and v.type not in ("String", "Binary")]

    def gauss_seidel_order(self) -> list[str]:
        """Instance order: the spec's, else a topological sort of the connection graph.

        Edges from outputs that declare no dependency on inputs (states, no direct
        feedthrough) do not constrain the order: their value at t_k is already
        final, so the consumers of such outputs are stepped first and receive
        them at the start of their step. Remaining cycles keep file order.
        """
        names = list(self.infos)
        if self.spec.experiment.order:
            return list(self.spec.experiment.order)
        after = {n: set() for n in names}     # n must run after the instances in after[n]
        for c in self.spec.connections:
            si, sv = split_name(c.source, "source")
            ti, _ = split_name(c.target, "target")
            if si != ti and not self.infos[si].variables[sv].no_feedthrough:
                after[ti].add(si)
        order, placed = [], set()
        while len(order) < len(names):
            ready = [n for n in names if n not in placed and after[n] <= placed]
            pick = ready[0] if ready else next(n for n in names if n not in placed)
            order.append(pick)
            placed.add(pick)
        return order
