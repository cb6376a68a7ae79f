"""The FMI 2.0 co-simulation slave: a thin wrapper over fmpy with a prebound hot path.

Model infos come from :mod:`cosim.master.model.info` (re-exported here); FMI 3.0
co-simulation is :mod:`cosim.master.slaves.fmi3`, Model Exchange :mod:`cosim.master.slaves.model_exchange`,
and :func:`cosim.master.slaves.factory.make_slave` picks the one an FMU needs. These modules are the only ones
that speak FMI's camelCase.
"""
from __future__ import annotations

import ctypes

from cosim.master.model import pythonfmu_rules as pythonfmu
from cosim.master.errors import FmuFileError, ModelError
from cosim.master.model.info import ModelInfo, Variable
from .base import STATUS, SlaveBase
from .calls import CODE, STEP_CODE
from .contract import NativeFunctions

SETREAL, GETREAL = CODE["SetReal"], CODE["GetReal"]

_STATUS = STATUS


class Fmi2Access(SlaveBase):
    """Typed get/set of an FMI 2.0 instance (CS or ME): Reals through prebound ctypes calls."""

    def _instantiate(self, fmpy_class, unzip_dir: str | None = None) -> None:
        """Load the library and instantiate (FMU2Slave or FMU2Model); a refusal is an FMU
        error (exit 2) that names the tool when the FMU needs one."""
        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, defaultCallbacks
        info = self.info
        self._fmu = self._load_library(fmpy_class, unzip_dir)

        def logger(env, name, status, category, message):
            self._log_message(status, message.decode("utf-8", "replace") if message else "")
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
        self._bind_access()

    def _bind_access(self) -> None:
        """fmi2Get/SetReal as our own function objects: without argtypes, called with ready
        ctypes arguments (half the cost of fmpy's argtypes conversion per call)."""
        dll = self._fmu.dll
        self._c_set = dll._FuncPtr(("fmi2SetReal", dll))
        self._c_get = dll._FuncPtr(("fmi2GetReal", dll))
        self._c_component = ctypes.c_void_p(self._fmu.component)
        self._arrays: dict = {}

    def get_integer(self, refs) -> list:
        return self._call("getInteger", list(refs))

    def get_boolean(self, refs) -> list:
        return self._call("getBoolean", list(refs))

    def get_string(self, refs) -> list:
        return [s.decode("utf-8", "replace") if isinstance(s, bytes) else s
                for s in self._call("getString", list(refs))]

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
        buf, func, comp, err = vtype(), self._c_set, self._c_component, self.call_error
        note, cur = self.note_status, self._in_call

        def write(values):
            buf[:] = values
            cur.call = SETREAL
            status = func(comp, vrs, n, buf)
            cur.call = 0
            if status > 1:
                note(status)
                raise err("fmi2SetReal", _STATUS.get(status, status))
        return write

    def real_reader(self, refs):
        """A fast ``read() -> list`` for fixed value references (master hot path)."""
        vrs, n, _, out = self._refs(refs)
        func, comp, err = self._c_get, self._c_component, self.call_error
        note, cur = self.note_status, self._in_call

        def read():
            cur.call = GETREAL
            status = func(comp, vrs, n, out)
            cur.call = 0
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


    def _free(self) -> None:
        """fmi2FreeInstance, unless PythonFMU's rules forbid it."""
        # the library is never unloaded (fmpy keeps it); see cosim.master.model.pythonfmu_rules
        if pythonfmu.may_free_instance(self.info):
            self._fmu.fmi2FreeInstance(self._fmu.component)


class Fmi2Slave(Fmi2Access):
    """One FMU instance (FMI 2.0 CS) driven through fmpy, with its log collected.

    Errors: a call returning error/fatal raises :class:`ModelError` carrying
    the last log messages; ``do_step`` returns a step result instead of raising
    on discard so that the caller decides (FMI 2.0.2 §4.2.2); see
    :mod:`cosim.master.slaves.contract`.
    """

    def __init__(self, info: ModelInfo, instance_name: str, unzip_dir: str | None = None):
        from fmpy.fmi2 import FMU2Slave
        self._init_log(info, instance_name)
        self._instantiate(FMU2Slave, unzip_dir)
        dll = self._fmu.dll
        self._c_step = dll._FuncPtr(("fmi2DoStep", dll))
        self._c_step.argtypes = (ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)

    def setup(self, start_time: float, stop_time: float | None = None,
              tolerance: float | None = None) -> None:
        self._call("setupExperiment", tolerance=tolerance, startTime=start_time,
                   stopTime=stop_time)

    def _terminated(self) -> bool:
        """fmi2GetBooleanStatus(fmi2Terminated) after a discard; False if the FMU cannot say."""
        return self._status_query("GetBooleanStatus",
                                  lambda: bool(self._fmu.getBooleanStatus(3)), False)

    def last_successful_time(self):
        """fmi2GetRealStatus(fmi2LastSuccessfulTime), or None."""
        return self._status_query("GetRealStatus",
                                  lambda: float(self._fmu.getRealStatus(2)), None)

    def enter_initialization(self) -> None:
        self._call("enterInitializationMode")

    def exit_initialization(self) -> None:
        self._exit_initialization()

    def stepper(self):
        """A fast ``step(t, h) -> status name`` (master hot path); see :meth:`do_step`.

        A failed step is reported, never called again (FMI 2.0.2 §4.2.2: no retry).
        """
        func, comp, status_of = self._c_step, self._c_component, self.step_status
        cur = self._in_call

        def step(t, h):
            cur.t, cur.h, cur.call = t, h, STEP_CODE
            status = func(comp, t, h, 1)
            cur.call = 0
            return "ok" if status <= 1 else status_of(status, t, h)
        return step

    def step_status(self, status: int, t: float, h: float) -> str:
        """What fmi2DoStep's ``status`` (not OK or Warning) means: 'terminate' (a discard with
        fmi2Terminated), 'discard', or the ModelError of an error or fatal raised (with the
        status noted)."""
        self.note_status(status)
        if status == 2:
            return "terminate" if self._terminated() else "discard"
        raise self.call_error(f"fmi2DoStep(t = {t:.6g} s, h = {h:.3g} s) returned "
                              f"{_STATUS.get(status, status)} (reported by the FMU; not "
                              "retried)", _STATUS.get(status, status))

    def native_functions(self) -> NativeFunctions | None:
        """The instance's component and its fmi2DoStep, fmi2GetReal, fmi2SetReal as C
        addresses, for the stepping core (:mod:`cosim.master.execution.core`); valid while it
        lives. None for a PythonFMU FMU (its calls need the interpreter's rules)."""
        if pythonfmu.made_by_pythonfmu(self.info.generation_tool or ""):
            return None

        def addr(f):
            return ctypes.cast(f, ctypes.c_void_p).value
        return NativeFunctions(self._c_component.value, addr(self._c_step), addr(self._c_get),
                               addr(self._c_set))

    def do_step(self, t: float, h: float) -> str:
        """Advance from ``t`` by ``h``: 'ok', 'discard' or 'terminate'; raise on error/fatal."""
        return self.stepper()(t, h)

    def get_state(self):
        return self._call("getFMUState")

    def set_state(self, state) -> None:
        self._call("setFMUState", state)


def start_value_setter(slave, var: Variable, value) -> None:
    """Set a parameter or start value of the right FMI type."""
    setter = {"Real": slave.set_real, "Integer": slave.set_integer,
              "Enumeration": slave.set_integer, "Boolean": slave.set_boolean,
              "String": slave.set_string, "Binary": slave.set_binary}[var.type]
    setter([var.ref], [value])

