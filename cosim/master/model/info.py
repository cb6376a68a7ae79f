"""Safe loading of FMUs (FMI 2.0 and 3.0, Co-Simulation and Model Exchange): :class:`ModelInfo`.

Before fmpy reads anything, the archive is checked (:mod:`cosim.master.model.archive`).
Then every problem of the model description is reported at once (fmpy's
validation plus ours: the interface to use, a library for this platform, no clocks).
The interface is Co-Simulation when the FMU offers it, else Model Exchange (run by
:class:`cosim.master.slaves.model_exchange.ModelExchangeSlave`); ``interface=`` chooses.

Variables carry the FMI 2.0 type family in ``type`` (Real, Integer, Enumeration,
Boolean, String, Binary) and the declared type in ``fmi_type`` (FMI 3.0: Float32,
Int8, UInt64 …). An FMI 3.0 array is one :class:`Variable` per element,
``name[1]`` / ``name[2,1]`` (1-based, row-major as the standard serializes them),
each with its flat ``element`` index in the array of its value reference.
"""
from __future__ import annotations

import dataclasses

import hashlib
import itertools
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from cosim.master.model import pythonfmu_rules as pythonfmu
from .archive import check_archive, refuse_entities
from cosim.master.errors import FmuFileError, UnsupportedFmuError
from .units import UnitDef

#: FMI 3.0 type -> FMI 2.0 type family (the master's connection and recording rules)
FMI3_FAMILY = {"Float64": "Real", "Float32": "Real", "Boolean": "Boolean", "String": "String",
               "Binary": "Binary", "Enumeration": "Enumeration",
               **{f"{s}Int{b}": "Integer" for s in ("", "U") for b in (8, 16, 32, 64)}}
INTERFACES = ("co-simulation", "model-exchange")
PLATFORM_DIRS = {"2.0": "linux64", "3.0": "x86_64-linux"}


@dataclass(frozen=True)
class Variable:
    """One scalar variable (or one element of an FMI 3.0 array) of a model description."""

    name: str
    value_reference: int
    type: str            # Real, Integer, Boolean, String, Enumeration, Binary (family)
    causality: str       # input, output, parameter, calculatedParameter, local, independent
    variability: str
    start: object = None
    description: str = ""
    unit: str = ""
    no_feedthrough: bool = False    # an output that declares it depends on no input
    unit_def: UnitDef | None = None  # the FMU's BaseUnit of ``unit``, if it defines one
    display_unit: str = ""
    fmi_type: str = ""              # the declared FMI type (Float32, Int8 …); "" = ``type``
    element: int | None = None      # flat index in an FMI 3.0 array, None for a scalar
    size: int = 1                   # elements of the array this variable belongs to
    minimum: float | None = None    # the declared min/max (its own, else its type's)
    maximum: float | None = None

    @property
    def ref(self):
        """What a slave reads and writes: the value reference, or (vr, element)."""
        return self.value_reference if self.element is None else (self.value_reference,
                                                                  self.element)


@dataclass(frozen=True)
class ModelInfo:
    """What we need to know of an FMU, read once and checked."""

    path: Path
    model_name: str
    model_identifier: str
    guid: str
    generation_tool: str
    can_get_set_state: bool
    variables: dict = field(repr=False)    # name -> Variable
    sha256: str = ""
    default_step_s: float | None = None
    once_per_process_declared: bool = False   # canBeInstantiatedOnlyOncePerProcess
    made_by_pythonfmu: bool = False           # see cosim.master.model.pythonfmu_rules
    default_tolerance: float | None = None
    capabilities: dict = field(default_factory=dict, repr=False)   # of the interface used
    fmi_version: str = "2.0"
    interface: str = "co-simulation"          # the one used: co-simulation, model-exchange
    interfaces: tuple = ("co-simulation",)    # every one the FMU offers
    n_states: int = 0                         # Model Exchange: continuous states
    n_event_indicators: int = 0
    default_stop_s: float | None = None
    problems: tuple = ()                      # validation problems accepted (accept_problems)

    @property
    def once_per_process(self) -> bool:
        """Only one instance per process (declared by the FMU, or a PythonFMU FMU)."""
        return pythonfmu.once_per_process(self)

    @property
    def kind(self) -> str:
        """``FMI 3.0 model-exchange`` and the like, for messages."""
        return f"FMI {self.fmi_version} {self.interface}"

    # The interface kind, decided here once: every caller asks these, never the strings.
    @property
    def model_exchange(self) -> bool:
        """Run through Model Exchange (the master integrates), not co-simulation."""
        return self.interface == "model-exchange"

    @property
    def fmi3(self) -> bool:
        """An FMI 3.0 FMU (else FMI 2.0)."""
        return self.fmi_version.startswith("3")


CAPABILITIES = ("canHandleVariableCommunicationStepSize", "canInterpolateInputs",
                "maxOutputDerivativeOrder", "canRunAsynchronuously", "canBeInstantiatedOnlyOncePerProcess",
                "canNotUseMemoryManagementFunctions", "canGetAndSetFMUstate", "canSerializeFMUstate",
                "providesDirectionalDerivative", "needsExecutionTool", "hasEventMode",
                "canReturnEarlyAfterIntermediateUpdate", "needsCompletedIntegratorStep",
                "providesAdjointDerivatives", "completedIntegratorStepNotNeeded")
_INFO_CACHE: dict = {}


#: set (to "1") by ``--accept-problems``; inherited by worker processes
ACCEPT_ENV = "BUSCOSIM_ACCEPT_PROBLEMS"


def load_model_info(path, interface: str | None = None,
                    accept_problems: bool | None = None,
                    require_binary: bool = True) -> ModelInfo:
    """Check ``path`` and read its model description; raise typed errors with all problems.

    ``interface`` (``co-simulation`` or ``model-exchange``) chooses the interface; by
    default Co-Simulation if the FMU offers it. ``accept_problems`` (default: the
    environment variable :data:`ACCEPT_ENV`) returns an FMU whose model description fails
    validation with the problems in ``problems``; what the master cannot live with (no
    binary, an unsupported interface or version, clocks) stays an error; ``require_binary``
    False reads an FMU without a binary for this platform too (``inspect``). A file is checked
    and read once per process while it is unchanged (same path, modification time and size).
    """
    import os
    path = Path(path)
    accept = os.environ.get(ACCEPT_ENV) == "1" if accept_problems is None else accept_problems
    if interface is not None and interface not in INTERFACES:
        raise UnsupportedFmuError(f"{path}: interface {interface!r}; use "
                                  f"{' or '.join(INTERFACES)}")
    try:
        st = path.stat()
        key = (str(path), str(path.resolve()), st.st_mtime_ns, st.st_size, interface, accept,
               require_binary)
    except OSError:
        key = None
    if key is not None and key in _INFO_CACHE:
        return _INFO_CACHE[key]
    info = _read_model_info(path, interface, accept, require_binary)
    if key is not None:
        _INFO_CACHE[key] = info
    return info


def _interface(path: Path, md, names: set, wanted: str | None,
               require_binary: bool = True) -> tuple[str, object]:
    """The interface to use and its element; UnsupportedFmuError listing every reason."""
    offered = {"co-simulation": md.coSimulation, "model-exchange": md.modelExchange}
    problems = []
    if md.fmiVersion not in PLATFORM_DIRS:
        problems.append(f"FMI version {md.fmiVersion} (FMI 2.0 and 3.0 are supported)")
    available = [k for k in INTERFACES if offered[k] is not None]
    if wanted is not None and offered[wanted] is None:
        problems.append(f"no {wanted} interface (it offers {', '.join(available) or 'none'})")
    if not available and not problems:
        problems.append("neither Co-Simulation nor Model Exchange (Scheduled Execution only "
                        "is not supported)")
    chosen = wanted or (available[0] if available else None)
    if not problems:
        ident = offered[chosen].modelIdentifier
        lib = f"binaries/{PLATFORM_DIRS[md.fmiVersion]}/{ident}.so"
        if lib not in names and require_binary:
            has = platforms(names)
            fix = ""
            if "sources" in has:       # what it carries can be compiled here
                p = Path(path)
                fix = (f"; it carries its C sources: compile them for this machine with "
                       f"`buscosim build-fmu {p} --out {p.with_name(p.stem + '_linux64.fmu')}`"
                       " and run that")
            problems.append(f"no {lib} (no binary for this platform; the FMU has: "
                            f"{', '.join(has) or 'no binaries, no sources'}){fix}")
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if clocks:
        problems.append(f"clocks ({', '.join(clocks[:5])}): clocked FMI 3.0 partitions need "
                        "Scheduled Execution or clock handling, which this master does not do")
    if problems:
        raise UnsupportedFmuError(f"{path}: " + "; ".join(problems))
    return chosen, offered[chosen]


def platforms(names) -> list[str]:
    """The platforms an FMU's archive (its member ``names``) has binaries for, and
    ``sources`` if it carries its C sources."""
    found = sorted({n.split("/")[1] for n in names if n.startswith("binaries/")
                    and n.count("/") >= 2 and n.split("/")[2]})
    return found + (["sources"] if any(n.startswith("sources/") and not n.endswith("/")
                                       for n in names) else [])


def _read_model_info(path: Path, wanted: str | None, accept: bool,
                     require_binary: bool = True) -> ModelInfo:
    import fmpy

    from .validation import validation_problems
    infos = check_archive(path)
    names = {i.filename for i in infos}
    with zipfile.ZipFile(path) as zf:
        xml = zf.read("modelDescription.xml")
    refuse_entities(path, xml)
    version = re.search(rb'fmiVersion\s*=\s*"([^"]*)"', xml)
    if version and version.group(1).decode("ascii", "replace") not in PLATFORM_DIRS:
        raise UnsupportedFmuError(f"{path}: FMI version {version.group(1).decode('ascii', 'replace')}"
                                  " (FMI 2.0 and 3.0 are supported)")
    try:
        md = fmpy.read_model_description(str(path), validate=False)
    except Exception as exc:
        raise FmuFileError(f"{path}: cannot read modelDescription.xml ({exc})") from None
    interface, element = _interface(path, md, names, wanted, require_binary)
    try:
        problems = validation_problems(path, md)
    except Exception as exc:                  # fmpy's validator itself failed
        problems = [f"the validator failed ({exc})"]
    if problems and not accept:
        raise FmuFileError(f"{path}: invalid model description: " + "; ".join(problems)
                           + " (if the master can live with that: --accept-problems, or "
                           "accept_problems = true in the system file's component)")
    info = _model_info(path, md, interface, element)
    return dataclasses.replace(info, problems=tuple(problems)) if problems else info


def _unit_defs(md) -> dict:
    """Unit name -> (UnitDef or None, {display unit: (factor, offset)})."""
    out = {}
    for u in md.unitDefinitions or ():
        b = u.baseUnit
        d = None if b is None else UnitDef(float(b.factor), float(b.offset),
                                           (b.kg, b.m, b.s, b.A, b.K, b.mol, b.cd, b.rad))
        out[u.name] = (d, {du.name: (du.factor, du.offset) for du in u.displayUnits})
    return out


def _elements(shape) -> list[str]:
    """Index suffixes of an array of ``shape``, row-major: ``[1,1]``, ``[1,2]`` …"""
    return ["[" + ",".join(str(i + 1) for i in idx) + "]"
            for idx in itertools.product(*(range(n) for n in shape))]


def _starts(v, n: int) -> list:
    if v.start is None:
        return [None] * n
    if n == 1 and v.type in ("String", "Binary"):
        return [v.start]
    parts = str(v.start).split()
    return parts if len(parts) == n else [v.start] * n


def _bound(v, which: str) -> float | None:
    """A numeric variable's declared ``min`` or ``max`` (its own, else its declared type's)."""
    raw = getattr(v, which, None)
    if raw is None and v.declaredType is not None:
        raw = getattr(v.declaredType, which, None)
    try:
        return None if raw is None else float(raw)
    except (TypeError, ValueError):
        return None


def _variables(md, state_like: set) -> dict:
    units = _unit_defs(md)
    out = {}
    for v in md.modelVariables:
        unit = getattr(v, "unit", None) or (v.declaredType.unit if v.declaredType else None)
        display = getattr(v, "displayUnit", None) or (
            getattr(v.declaredType, "displayUnit", None) if v.declaredType else None)
        family = FMI3_FAMILY.get(v.type, v.type)
        common = dict(description=v.description or "", unit=unit or "",
                      no_feedthrough=v.name in state_like,
                      unit_def=units.get(unit, (None, {}))[0] if unit else None,
                      display_unit=display or "", fmi_type=v.type,
                      minimum=_bound(v, "min"), maximum=_bound(v, "max"))
        shape = tuple(v.shape or ())
        if not shape:
            out[v.name] = Variable(v.name, v.valueReference, family, v.causality,
                                   v.variability, v.start, **common)
            continue
        n = 1
        for s in shape:
            n *= s
        for i, (suffix, start) in enumerate(zip(_elements(shape), _starts(v, n))):
            name = v.name + suffix
            out[name] = Variable(name, v.valueReference, family, v.causality, v.variability,
                                 start, element=i, size=n, **common)
    return out


def _model_info(path: Path, md, interface: str, element) -> ModelInfo:
    state_like = {u.variable.name for u in md.outputs if u.dependencies is not None
                  and not any(d.causality == "input" for d in u.dependencies)}
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    de = md.defaultExperiment
    step, tol, stop = ((de.stepSize, de.tolerance, de.stopTime) if de else (None, None, None))
    tool = md.generationTool or ""
    caps = {name: getattr(element, name) for name in CAPABILITIES if hasattr(element, name)}
    offered = tuple(k for k, e in (("co-simulation", md.coSimulation),
                                   ("model-exchange", md.modelExchange)) if e is not None)
    return ModelInfo(path, md.modelName, element.modelIdentifier, md.guid, tool,
                     bool(element.canGetAndSetFMUstate), _variables(md, state_like), digest,
                     float(step) if step else None,
                     bool(getattr(element, "canBeInstantiatedOnlyOncePerProcess", False)),
                     pythonfmu.made_by_pythonfmu(tool), float(tol) if tol else None, caps,
                     md.fmiVersion, interface, offered, int(md.numberOfContinuousStates or 0),
                     int(md.numberOfEventIndicators or 0), float(stop) if stop else None)
