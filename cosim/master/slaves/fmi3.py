"""FMI 3.0 instances: typed access to every scalar type and array element, and the CS slave.

A slave reads and writes by *ref*: a value reference (scalar) or ``(vr, element)``
(one element of an array, :attr:`cosim.master.model.info.Variable.ref`). A batch of refs
is split by FMI type (Float32/64, Int8…UInt64, Boolean, String, Binary; Enumeration
through Int64, FMI 3.0 §2.2.6.1) into one call per type, each for the whole arrays of its
value references; writing one element of an array writes the whole array, the other
elements as last written (their start values at first: FMI 3.0 allows no get before
initialization). Binary
values travel as hex text (so that they can be connected and recorded like Strings).
Scalar Float64 batches, the master's hot path, use prebound ctypes calls.
"""
from __future__ import annotations

import ctypes

from cosim.master.errors import FmuFileError, ModelError
from .base import STATUS, SlaveBase
from .calls import CODE, STEP_CODE

SETREAL, GETREAL = CODE["SetReal"], CODE["GetReal"]

_CALL_TYPE = {"Enumeration": "Int64"}


class _Batch:
    """One FMI type's share of a batch of refs: whole value references and positions."""

    def __init__(self, fmi_type: str, vrs: list, sizes: dict):
        self.fmi_type, self.vrs = fmi_type, vrs
        self.offsets, n = {}, 0
        for vr in vrs:
            self.offsets[vr], n = n, n + sizes[vr]
        self.n_values = n


class Fmi3Access(SlaveBase):
    """Typed get/set of an FMI 3.0 instance (CS or ME); ``self._fmu`` is fmpy's object."""

    version_prefix = "fmi3"

    def _bind_access(self) -> None:
        from cosim.master.model.types import typed_start
        self._types, self._sizes, self._shadow = {}, {}, {}
        for v in self.info.variables.values():
            self._types[v.value_reference] = v.fmi_type
            self._sizes[v.value_reference] = v.size
            if v.element is not None:
                shadow = self._shadow.setdefault(v.value_reference, [None] * v.size)
                shadow[v.element] = typed_start(v)
        dll = self._fmu.dll
        self._c_get = dll._FuncPtr(("fmi3GetFloat64", dll))
        self._c_set = dll._FuncPtr(("fmi3SetFloat64", dll))
        self._c_instance = ctypes.c_void_p(self._fmu.component)
        self._plans: dict = {}

    def _plan(self, refs) -> tuple:
        key = tuple(refs)
        plan = self._plans.get(key)
        if plan is None:
            by_type: dict = {}
            for ref in key:
                vr = ref[0] if isinstance(ref, tuple) else ref
                vrs = by_type.setdefault(self._types.get(vr, "Float64"), [])
                if vr not in vrs:
                    vrs.append(vr)
            batches = {t: _Batch(t, vrs, self._sizes) for t, vrs in by_type.items()}
            where = []
            for ref in key:
                vr, i = ref if isinstance(ref, tuple) else (ref, 0)
                b = batches[self._types.get(vr, "Float64")]
                where.append((b, b.offsets[vr] + i))
            plan = self._plans[key] = (batches, where)
        return plan

    def _get_batch(self, b: _Batch) -> list:
        values = self._call("get" + _CALL_TYPE.get(b.fmi_type, b.fmi_type), b.vrs, b.n_values)
        if b.fmi_type == "Binary":
            return ["" if v is None else v.hex() for v in values]
        return values

    def _get(self, refs) -> list:
        batches, where = self._plan(refs)
        got = {t: self._get_batch(b) for t, b in batches.items()}
        return [got[b.fmi_type][pos] for b, pos in where]

    def _set(self, refs, values) -> None:
        batches, where = self._plan(refs)
        current = {}
        for t, b in batches.items():
            vals = []
            for vr in b.vrs:
                vals += self._shadow.get(vr, [None] * self._sizes[vr])
            current[t] = vals
        for (b, pos), value in zip(where, values):
            current[b.fmi_type][pos] = value
        for t, b in batches.items():
            for vr in b.vrs:
                if vr in self._shadow:
                    off = b.offsets[vr]
                    self._shadow[vr] = current[t][off:off + self._sizes[vr]]
        for t, b in batches.items():
            vals = current[t]
            if t == "Binary":
                vals = [bytes.fromhex(str(v)) for v in vals]
            elif t == "Boolean":
                vals = [bool(v) for v in vals]
            elif t == "String":
                vals = [str(v) for v in vals]
            elif t.startswith(("Int", "UInt")) or t == "Enumeration":
                vals = [int(round(float(v))) for v in vals]
            self._call("set" + _CALL_TYPE.get(t, t), b.vrs, vals)

    def _scalar_float64(self, refs) -> bool:
        return all(not isinstance(r, tuple) and self._types.get(r) == "Float64"
                   and self._sizes.get(r) == 1 for r in refs)

    def real_reader(self, refs):
        """``read() -> list`` of Float32/Float64 values (prebound for scalar Float64)."""
        refs = tuple(refs)
        if not self._scalar_float64(refs):
            return lambda: [float(v) for v in self._get(refs)]
        n = len(refs)
        vrs, out = (ctypes.c_uint * n)(*refs), (ctypes.c_double * n)()
        func, inst, size = self._c_get, self._c_instance, ctypes.c_size_t(n)
        cur = self._in_call

        def read():
            cur.call = GETREAL
            status = func(inst, vrs, size, out, size)
            cur.call = 0
            if status > 1:
                self.note_status(status)
                raise self.call_error("fmi3GetFloat64", STATUS.get(status, status))
            return out[:]
        return read

    def real_writer(self, refs):
        refs = tuple(refs)
        if not self._scalar_float64(refs):
            return lambda values: self._set(refs, values)
        n = len(refs)
        vrs, buf = (ctypes.c_uint * n)(*refs), (ctypes.c_double * n)()
        func, inst, size = self._c_set, self._c_instance, ctypes.c_size_t(n)
        cur = self._in_call

        def write(values):
            buf[:] = values
            cur.call = SETREAL
            status = func(inst, vrs, size, buf, size)
            cur.call = 0
            if status > 1:
                self.note_status(status)
                raise self.call_error("fmi3SetFloat64", STATUS.get(status, status))
        return write

    def get_real(self, refs) -> list:
        return self.real_reader(refs)()

    def set_real(self, refs, values) -> None:
        self.real_writer(refs)(values)

    def get_integer(self, refs) -> list:
        return [int(v) for v in self._get(refs)]

    def get_boolean(self, refs) -> list:
        return [bool(v) for v in self._get(refs)]

    def get_string(self, refs) -> list:
        return [v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v)
                for v in self._get(refs)]

    def get_binary(self, refs) -> list:
        return self._get(refs)

    set_integer = set_boolean = set_string = set_binary = _set

    def _instantiate(self, fmpy_class, **kwargs) -> None:
        """Load the library and instantiate (a refusal is an FMU error, exit 2)."""
        self._fmu = self._load_library(fmpy_class)

        def logger(env, status, category, message):
            self._log_message(status, message.decode("utf-8", "replace") if message else "")
        try:
            self._call("instantiate", loggingOn=True, logMessage=logger, **kwargs)
        except ModelError as exc:
            raise FmuFileError(f"{exc} -- the FMU refused to instantiate") from None
        self._instantiated = True
        self._bind_access()

    def setup(self, start_time: float, stop_time: float | None = None,
              tolerance: float | None = None) -> None:
        """FMI 3.0 has no setupExperiment: the values go to fmi3EnterInitializationMode."""
        self._experiment = (tolerance, start_time, stop_time)

    def enter_initialization(self) -> None:
        tol, start, stop = self._experiment
        self._call("enterInitializationMode", tolerance=tol, startTime=start, stopTime=stop)

    def get_state(self):
        return self._call("getFMUState")

    def set_state(self, state) -> None:
        self._call("setFMUState", state)

    def _free(self) -> None:
        self._fmu.fmi3FreeInstance(self._fmu.component)


class Fmi3Slave(Fmi3Access):
    """One FMI 3.0 co-simulation instance (:class:`cosim.master.slaves.contract.Slave`).

    Instantiated without event mode and without early return (FMI 3.0 §4.1.2: the FMU
    handles its events inside fmi3DoStep); ``terminateSimulation`` ends the run at
    ``lastSuccessfulTime`` like FMI 2.0's fmi2Terminated.
    """

    def __init__(self, info, instance_name: str):
        from fmpy.fmi3 import FMU3Slave
        self._init_log(info, instance_name)
        self._terminate, self._last_time = False, None
        self._instantiate(FMU3Slave, eventModeUsed=False, earlyReturnAllowed=False)
        dll = self._fmu.dll
        self._c_step = dll._FuncPtr(("fmi3DoStep", dll))
        b, d = ctypes.c_bool, ctypes.c_double
        self._c_step.argtypes = (ctypes.c_void_p, d, d, b, ctypes.POINTER(b), ctypes.POINTER(b),
                                 ctypes.POINTER(b), ctypes.POINTER(d))
        self._flags = (b(), b(), b(), d())

    def exit_initialization(self) -> None:
        self._exit_initialization()

    def stepper(self):
        """``step(t, h) -> 'ok' | 'discard' | 'terminate'``; error and fatal raise."""
        func, inst = self._c_step, self._c_instance
        event, term, early, last = self._flags
        refs = tuple(ctypes.byref(x) for x in self._flags)
        cur = self._in_call

        def step(t, h):
            cur.t, cur.h, cur.call = t, h, STEP_CODE
            status = func(inst, t, h, True, *refs)
            cur.call = 0
            if status <= 1 and not term.value and not early.value:
                return "ok"
            return self._step_status(status, t, h, term.value, early.value, last.value)
        return step

    def do_step(self, t: float, h: float) -> str:
        return self.stepper()(t, h)

    def native_functions(self):
        """fmi3DoStep and fmi3Get/SetFloat64 for the stepping core, with the addresses of
        this slave's own step flags; None if the FMU has a Real that is not a scalar Float64
        (Float32, arrays: the core moves doubles only)."""
        from .contract import NativeFunctions
        if any(v.fmi_type in ("Float32", "Float64") and (v.fmi_type != "Float64" or v.size != 1)
               for v in self.info.variables.values()):
            return None

        def addr(x):
            return ctypes.cast(x, ctypes.c_void_p).value
        return NativeFunctions(self._c_instance.value, addr(self._c_step), addr(self._c_get),
                               addr(self._c_set), 3,
                               tuple(ctypes.addressof(f) for f in self._flags))

    def step_status(self, status: int, t: float, h: float) -> str:
        """A raw fmi3DoStep status (discard or worse) with the flags of that call."""
        event, term, early, last = self._flags
        return self._step_status(status, t, h, term.value, early.value, last.value)

    def _step_status(self, status, t, h, terminate, early, last) -> str:
        self.note_status(status)
        if status > 2:
            raise self.call_error(f"fmi3DoStep(t = {t:.6g} s, h = {h:.3g} s) returned "
                                  f"{STATUS.get(status, status)} (reported by the FMU; not "
                                  "retried)", STATUS.get(status, status))
        if terminate:
            self._terminate, self._last_time = True, last
            return "terminate"
        if early:
            raise self.call_error(f"fmi3DoStep(t = {t:.6g} s, h = {h:.3g} s)",
                                  f"the FMU returned early at t = {last:.6g} s although early "
                                  "return was not allowed")
        return "discard"

    def last_successful_time(self):
        return self._last_time
