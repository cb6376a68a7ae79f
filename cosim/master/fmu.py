"""Safe loading of FMI 2.0 co-simulation FMUs and a thin slave wrapper over fmpy.

Before fmpy reads anything, the archive is checked (:mod:`cosim.master.archive`).
Then every problem of the model description is reported at once (fmpy's
validation plus ours: FMI 2.0, CoSimulation, a ``binaries/linux64`` library).
This is the only module that speaks FMI's camelCase.
"""
from __future__ import annotations

import ctypes
import hashlib
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from . import pythonfmu
from .archive import check_archive, extracted, refuse_entities
from .errors import ConfigError, FmuFileError, ModelError, UnsupportedFmuError

_STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}


@dataclass(frozen=True)
class Variable:
    """One scalar variable of a model description."""

    name: str
    value_reference: int
    type: str            # Real, Integer, Boolean, String, Enumeration
    causality: str       # input, output, parameter, calculatedParameter, local, independent
    variability: str
    start: object = None
    description: str = ""
    unit: str = ""
    no_feedthrough: bool = False    # an output that declares it depends on no input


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
    made_by_pythonfmu: bool = False           # see cosim.master.pythonfmu
    default_tolerance: float | None = None
    capabilities: dict = field(default_factory=dict, repr=False)   # CoSimulation flags

    @property
    def once_per_process(self) -> bool:
        """Only one instance per process (declared by the FMU, or a PythonFMU FMU)."""
        return pythonfmu.once_per_process(self)


CAPABILITIES = ("canHandleVariableCommunicationStepSize", "canInterpolateInputs",
                "maxOutputDerivativeOrder", "canRunAsynchronuously", "canBeInstantiatedOnlyOncePerProcess",
                "canNotUseMemoryManagementFunctions", "canGetAndSetFMUstate", "canSerializeFMUstate",
                "providesDirectionalDerivative", "needsExecutionTool")
_INFO_CACHE: dict = {}
#: [callable(instance, status, message)] that also receives every FMU log message (--verbose)
LOG_SINK: list = []


def load_model_info(path) -> ModelInfo:
    """Check ``path`` and read its model description; raise typed errors with all problems.

    A file is checked and read once per process while it is unchanged (same
    path, modification time and size).
    """
    path = Path(path)
    try:
        st = path.stat()
        key = (str(path), str(path.resolve()), st.st_mtime_ns, st.st_size)
    except OSError:
        key = None
    if key is not None and key in _INFO_CACHE:
        return _INFO_CACHE[key]
    info = _read_model_info(path)
    if key is not None:
        _INFO_CACHE[key] = info
    return info


def _read_model_info(path: Path) -> ModelInfo:
    import fmpy
    from fmpy.validation import validate_fmu
    infos = check_archive(path)
    names = {i.filename for i in infos}
    with zipfile.ZipFile(path) as zf:
        xml = zf.read("modelDescription.xml")
    refuse_entities(path, xml)
    try:
        md = fmpy.read_model_description(str(path), validate=False)
    except Exception as exc:
        raise FmuFileError(f"{path}: cannot read modelDescription.xml ({exc})") from None
    unsupported = []
    if md.fmiVersion != "2.0":
        unsupported.append(f"FMI version {md.fmiVersion} (need 2.0)")
    if md.coSimulation is None:
        unsupported.append("no CoSimulation interface (Model Exchange only)")
    else:
        lib = f"binaries/linux64/{md.coSimulation.modelIdentifier}.so"
        if lib not in names:
            unsupported.append(f"no {lib} (no binary for this platform)")
    if unsupported:
        raise UnsupportedFmuError(f"{path}: " + "; ".join(unsupported))
    problems = validate_fmu(str(path))
    if problems:
        raise FmuFileError(f"{path}: invalid model description: " + "; ".join(problems))
    return _model_info(path, md)


def _model_info(path: Path, md) -> ModelInfo:
    state_like = {u.variable.name for u in md.outputs if u.dependencies is not None
                  and not any(d.causality == "input" for d in u.dependencies)}
    variables = {}
    for v in md.modelVariables:
        unit = getattr(v, "unit", None) or (v.declaredType.unit if v.declaredType else None)
        variables[v.name] = Variable(v.name, v.valueReference, v.type, v.causality,
                                     v.variability, v.start, v.description or "", unit or "",
                                     v.name in state_like)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    de = md.defaultExperiment
    step = de.stepSize if de else None
    tol = de.tolerance if de else None
    tool = md.generationTool or ""
    cs = md.coSimulation
    caps = {name: getattr(cs, name) for name in CAPABILITIES if hasattr(cs, name)}
    return ModelInfo(path, md.modelName, cs.modelIdentifier, md.guid, tool,
                     bool(cs.canGetAndSetFMUstate), variables, digest,
                     float(step) if step else None, bool(cs.canBeInstantiatedOnlyOncePerProcess),
                     pythonfmu.made_by_pythonfmu(tool), float(tol) if tol else None, caps)


_INSTANTIATED: set = set()


def log_tail(log, n: int = 3) -> str:
    """The last ``n`` distinct messages of ``log``, oldest first, joined by `` | ``."""
    tail: list[str] = []
    for msg in reversed(log):
        if msg not in tail:
            tail.insert(0, msg)
            if len(tail) == n:
                break
    return " | ".join(tail)


class Slave:
    """One FMU instance (FMI 2.0 CS) driven through fmpy, with its log collected.

    Errors: a call returning error/fatal raises :class:`ModelError` carrying
    the last log messages; ``do_step`` returns the status name instead of
    raising on discard so that the caller decides (FMI 2.0.2 §4.2.2).
    """

    def __init__(self, info: ModelInfo, instance_name: str, unzip_dir: str | None = None):
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \
            defaultCallbacks
        self.info, self.name = info, instance_name
        self.log: list[str] = []
        self.health = "ok"           # worst status seen: ok, discard, error, fatal
        key = (info.model_identifier, info.sha256)
        if info.once_per_process and key in _INSTANTIATED:
            raise UnsupportedFmuError(
                f"{info.path}: this FMU can be instantiated only once per process "
                f"({'PythonFMU' if info.made_by_pythonfmu else 'canBeInstantiatedOnlyOncePerProcess'}"
                "); run it in a new process")
        _INSTANTIATED.add(key)
        pythonfmu.before_instantiate(info)
        unzip_dir = unzip_dir or extracted(info)
        try:
            self._fmu = FMU2Slave(guid=info.guid, unzipDirectory=unzip_dir,
                                  modelIdentifier=info.model_identifier, instanceName=instance_name)
        except Exception as exc:                # not a loadable library for this platform
            raise FmuFileError(f"{info.path}: cannot load binaries/linux64/"
                               f"{info.model_identifier}.so ({exc})") from None

        def logger(env, name, status, category, message):
            text = message.decode("utf-8", "replace") if message else ""
            self.log.append(f"[{_STATUS.get(status, status)}] {text}")
            del self.log[:-200]
            if LOG_SINK:
                LOG_SINK[0](self.name, _STATUS.get(status, status), text)
        self._logger = fmi2CallbackLoggerTYPE(logger)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory, cb.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
        self._callbacks = cb
        # logging on: PythonFMU binaries drop even error messages without it, and an
        # error's reason is what the user needs
        try:
            self._call("instantiate", callbacks=cb, loggingOn=True)
        except ModelError as exc:               # the FMU refuses: GUID, resources, licence…
            tool = (f"; it declares needsExecutionTool: is {info.generation_tool or 'its tool'}"
                    " installed and licensed here?"
                    if info.capabilities.get("needsExecutionTool") else "")
            raise FmuFileError(f"{exc} -- the FMU refused to instantiate{tool}") from None
        self._instantiated = True
        # fmi2Get/SetReal and fmi2DoStep as our own function objects: get/set without
        # argtypes, called with ready ctypes arguments (half the cost of fmpy's argtypes
        # conversion per call); the same objects serve the hot path and the slow path
        dll = self._fmu.dll
        self._c_set = dll._FuncPtr(("fmi2SetReal", dll))
        self._c_get = dll._FuncPtr(("fmi2GetReal", dll))
        self._c_step = dll._FuncPtr(("fmi2DoStep", dll))
        self._c_step.argtypes = (ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)
        self._c_component = ctypes.c_void_p(self._fmu.component)
        self._arrays: dict = {}

    def _error(self, what: str, exc) -> ModelError:
        tail = self.log_tail(5)
        return ModelError(f"{self.name} ({self.info.path.name}): {what} failed: {exc}"
                          + (f"; FMU log: {tail}" if tail else ""))

    def log_tail(self, n: int = 3) -> str:
        """The last ``n`` distinct FMU log messages, oldest first, joined by `` | ``."""
        return log_tail(self.log, n)

    def _call(self, method: str, *args, **kwargs):
        try:
            return getattr(self._fmu, method)(*args, **kwargs)
        except Exception as exc:
            self._note_status(getattr(exc, "status", 3))
            raise self._error(method, exc) from None

    def _note_status(self, status: int) -> None:
        """Remember the worst status: after error only freeing, after fatal nothing is allowed."""
        rank = {2: "discard", 3: "error", 4: "fatal"}
        order = ("ok", "discard", "error", "fatal")
        if status in rank and order.index(rank[status]) > order.index(self.health):
            self.health = rank[status]

    def setup(self, start_time: float, stop_time: float | None = None,
              tolerance: float | None = None) -> None:
        self._call("setupExperiment", tolerance=tolerance, startTime=start_time,
                   stopTime=stop_time)

    def get_integer(self, refs) -> list:
        return self._call("getInteger", list(refs))

    def get_boolean(self, refs) -> list:
        return self._call("getBoolean", list(refs))

    def get_string(self, refs) -> list:
        return [s.decode("utf-8", "replace") if isinstance(s, bytes) else s
                for s in self._call("getString", list(refs))]

    def terminated(self) -> bool:
        """fmi2GetBooleanStatus(fmi2Terminated) after a discard; False if the FMU cannot say."""
        try:
            return bool(self._fmu.getBooleanStatus(3))
        except Exception:
            return False

    def last_successful_time(self):
        """fmi2GetRealStatus(fmi2LastSuccessfulTime), or None."""
        try:
            return float(self._fmu.getRealStatus(2))
        except Exception:
            return None

    def enter_initialization(self) -> None:
        self._call("enterInitializationMode")

    def exit_initialization(self) -> None:
        """Leave initialization; an FMU that refuses here rejects its start values (ConfigError)."""
        try:
            self._call("exitInitializationMode")
        except ModelError as exc:
            raise ConfigError(f"{exc} -- check the start values and parameters given to "
                              f"{self.name}") from None

    def _refs(self, refs):
        """Cached (value references, count, value array type, output array) for ``refs``."""
        key = tuple(refs)
        arrays = self._arrays.get(key)
        if arrays is None:
            n = len(key)
            arrays = self._arrays[key] = ((ctypes.c_uint * n)(*key), ctypes.c_size_t(n),
                                          ctypes.c_double * n, (ctypes.c_double * n)())
        return arrays

    def real_writer(self, refs):
        """A fast ``write(values)`` for fixed value references (master hot path)."""
        vrs, n, vtype, _ = self._refs(refs)
        buf, func, comp, err = vtype(), self._c_set, self._c_component, self._error
        note = self._note_status

        def write(values):
            buf[:] = values
            status = func(comp, vrs, n, buf)
            if status > 1:
                note(status)
                raise err("fmi2SetReal", _STATUS.get(status, status))
        return write

    def stepper(self):
        """A fast ``step(t, h) -> status name`` (master hot path); see :meth:`do_step`.

        A failed step is reported, never called again (FMI 2.0.2 §4.2.2: no retry).
        """
        func, comp, status_of = self._c_step, self._c_component, self._step_status

        def step(t, h):
            status = func(comp, t, h, 1)
            return "ok" if status <= 1 else status_of(status, t, h)
        return step

    def _step_status(self, status: int, t: float, h: float) -> str:
        self._note_status(status)
        if status == 2:
            return "discard"
        raise self._error(f"fmi2DoStep(t = {t:.6g} s, h = {h:.3g} s) returned "
                          f"{_STATUS.get(status, status)} (reported by the FMU; not retried)",
                          _STATUS.get(status, status))

    def real_reader(self, refs):
        """A fast ``read() -> list`` for fixed value references (master hot path)."""
        vrs, n, _, out = self._refs(refs)
        func, comp, err = self._c_get, self._c_component, self._error
        note = self._note_status

        def read():
            status = func(comp, vrs, n, out)
            if status > 1:
                note(status)
                raise err("fmi2GetReal", _STATUS.get(status, status))
            return out[:]
        return read

    def set_real(self, refs, values) -> None:
        self.real_writer(refs)(values)

    def get_real(self, refs) -> list:
        return self.real_reader(refs)()

    def set_integer(self, refs, values) -> None:
        self._call("setInteger", list(refs), [int(v) for v in values])

    def set_boolean(self, refs, values) -> None:
        self._call("setBoolean", list(refs), [bool(v) for v in values])

    def set_string(self, refs, values) -> None:
        self._call("setString", list(refs), [str(v) for v in values])

    def do_step(self, t: float, h: float, rewind_possible: bool = False) -> str:
        """Advance from ``t`` by ``h``; return 'ok' or 'discard', raise on error/fatal.

        ``rewind_possible`` tells the FMU that a state before ``t`` may be restored
        (noSetFMUStatePriorToCurrentPoint = false).
        """
        status = self._c_step(self._c_component, t, h, 0 if rewind_possible else 1)
        return "ok" if status <= 1 else self._step_status(status, t, h)

    def get_state(self):
        return self._call("getFMUState")

    def set_state(self, state) -> None:
        self._call("setFMUState", state)

    def close(self) -> None:
        """Terminate and free the instance as its state allows (FMI 2.0.2 §4.2.4).

        After fatal nothing more is called; after error the instance is freed without
        fmi2Terminate; otherwise terminated, then freed. Errors are logged, not raised.
        """
        if getattr(self, "_instantiated", False):
            self._instantiated = False
            if self.health == "fatal":
                return
            try:
                if self.health != "error":
                    self._fmu.terminate()
            except Exception as exc:   # an instance that failed may refuse to terminate
                self.log.append(f"[close] terminate: {exc}")
            # the library is never unloaded (fmpy keeps it); see cosim.master.pythonfmu
            if pythonfmu.may_free_instance(self.info):
                self._fmu.fmi2FreeInstance(self._fmu.component)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def start_value_setter(slave: Slave, var: Variable, value) -> None:
    """Set a parameter or start value of the right FMI type."""
    setter = {"Real": slave.set_real, "Integer": slave.set_integer,
              "Enumeration": slave.set_integer, "Boolean": slave.set_boolean,
              "String": slave.set_string}[var.type]
    setter([var.value_reference], [value])
