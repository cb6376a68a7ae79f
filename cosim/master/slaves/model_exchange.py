"""Model Exchange FMUs (FMI 2.0 and 3.0) as co-simulation slaves, integrated by CVODE.

Between communication points the FMU's continuous states are integrated by SUNDIALS
CVODE (BDF, dense direct solver) through fmpy's binding — the solver and the settings
``fmpy.simulate_fmu(..., solver='CVode')`` uses: relative tolerance from the experiment
(else the FMU's default experiment, else 1e-5), absolute tolerances the states'
nominals × the relative one, maximum step (stop − start)/50, 500 steps per call. Events
follow FMI 2.0.2 §3.2.2 / FMI 3.0 §3.2.3: time events (``nextEventTime``) end an
integration interval, state events are roots of the event indicators, step events come
from ``completedIntegratorStep``; each is handled in event mode with event iteration
until no discrete state changes, then the solver restarts.

Inputs: once a continuous input has been written after initialization, CVODE stops at every
communication point (``CVodeSetStopTime``; it never integrates past one with the inputs of
the step before) and keeps its history across it (the input's jump is a kink of the states,
left to its error test; a restart per step cost 9x the co-simulation joint's time in
``linearize``); a discrete input (Integer, Boolean, String, a Real of
discrete variability) may only change in event mode, so it is queued and applied in an
event at the start of the next step. Statistics (steps, right-hand sides, events,
restarts) are :meth:`ModelExchangeBase.stats`, which the run's sidecar reports.
"""
from __future__ import annotations

import ctypes

from cosim.master.errors import ModelError
from .base import STATUS
from .calls import STEP_CODE
from .fmi2 import Fmi2Access
from .fmi3 import Fmi3Access
from .me_python import PythonIntegration

_DISCRETE_FAMILIES = ("Integer", "Enumeration", "Boolean", "String", "Binary")


def _state_field(name: str, none_unless: str | None = None):
    """A slave attribute kept in the integration's state record (shared with the C one);
    ``none_unless``: the record's flag without which the attribute is None."""
    def get(self):
        if none_unless is not None and not getattr(self._st, none_unless):
            return None
        return getattr(self._st, name)

    def put(self, value):
        if none_unless is not None:
            setattr(self._st, none_unless, int(value is not None))
        setattr(self._st, name, 0.0 if value is None else value)
    return property(get, put)


class ModelExchangeBase(PythonIntegration):
    """The slave interface over a Model Exchange instance (version specifics in subclasses).

    The integration between communication points runs in C (:mod:`.me_native`) when the
    integrator is built and the engine is not "python"; else in Python (:mod:`.me_python`),
    call for call the same (tests/cosim/master/test_me_native.py compares the two to the
    last bit)."""

    time = _state_field("time")
    _next_event = _state_field("next_event", none_unless="has_next_event")
    _terminate = _state_field("terminate")

    def _me_init(self) -> None:
        from .me_native import MeState
        self._st = MeState()
        self._st.failed_fn = -1
        self._solver, self._native = None, None
        self._queued: list = []          # (setter, refs, values) for the next event
        self._discrete_refs = {v.ref for v in self.info.variables.values()
                               if v.causality == "input" and (v.variability == "discrete"
                                                              or v.type in _DISCRETE_FAMILIES)}

    def _count(self, key: str, n: int = 1) -> None:
        from .me_native import COUNTS
        self._st.counts[COUNTS.index(key)] += n

    # ------------------------------------------------------------------ initialization
    def setup(self, start_time, stop_time=None, tolerance=None) -> None:
        self._experiment = (tolerance, start_time, stop_time)
        self.time = start_time

    def exit_initialization(self) -> None:
        self._exit_initialization()
        self._event_iteration()
        self._call("enterContinuousTimeMode")
        if self._terminate:
            raise ModelError(f"{self.name} ({self.info.path.name}): the FMU requested "
                             "termination during its initial event update")
        self._make_solver()

    def _make_solver(self) -> None:
        tol, start, stop = self._experiment
        max_step = (stop - start) / 50.0 if stop is not None else float("inf")
        reltol = tol if tol is not None else 1e-5
        self._needs_completed = self.info.capabilities.get("needsCompletedIntegratorStep", True)
        st = self._st
        st.comp, st.version = self._fmu.component, int(self.version_prefix[-1])
        st.nx, st.nz = self.info.n_states, self.info.n_event_indicators
        st.discrete, st.needs_completed = int(st.nx == 0), int(bool(self._needs_completed))
        from .me_native import NativeCvode, bind, library
        from cosim.master.clib import engine
        lib = library() if engine() != "python" else "engine python"
        if not isinstance(lib, str):
            bind(st, self._fmu.dll, st.version)
            self._native, self._solver = lib, NativeCvode(lib, st, start, max_step, reltol)
            return
        self._python_solver(start, max_step, reltol)

    # ------------------------------------------------------------------ events
    def _event_iteration(self) -> None:
        """Update discrete states until none changes (FMI 2.0.2 §3.2.2, FMI 3.0 §3.2.3)."""
        while True:
            need, terminate, _, _, defined, t_next = self._update_discrete_states()
            if terminate:
                self._terminate, self._st.last_time = True, self.time
                return
            if not need:
                break
        self._next_event = t_next if defined else None

    def _handle_event(self, apply_queued: bool = False) -> None:
        self._call("enterEventMode")
        if apply_queued:
            for setter, refs, values in self._queued:
                setter(refs, values)
            self._queued.clear()
        self._event_iteration()
        if self._terminate:
            return
        self._call("enterContinuousTimeMode")
        self._reset_solver()

    # ------------------------------------------------------------------ inputs
    def _in_continuous_mode(self) -> bool:
        return self._solver is not None

    def _write(self, setter, refs, values) -> None:
        """Integer, Boolean, String, Binary inputs: direct before the run, else queued."""
        if not self._in_continuous_mode():
            setter(refs, values)
        else:
            self._queued.append((setter, list(refs), list(values)))

    def declare_smooth_inputs(self, refs) -> None:
        """These inputs' changes are no jumps: CVODE keeps its history across them."""
        st = self._st
        for ref in refs:
            if ref not in st.smooth_vr[:st.n_smooth] and st.n_smooth < len(st.smooth_vr):
                st.smooth_vr[st.n_smooth], st.n_smooth = ref, st.n_smooth + 1

    def _changed(self, refs, values) -> bool:
        """me_set_real's rule: a value that differs from the last one written to its input
        (or the first) is passed on; remembered per input; a change of an input that is not
        smooth (:meth:`declare_smooth_inputs`) is a jump: CVODE restarts before the step."""
        st, changed, jump = self._st, False, False
        known = list(st.known_vr[:st.n_known])
        smooth = set(st.smooth_vr[:st.n_smooth])
        for ref, value in zip(refs, values):
            if ref not in known:
                changed = True
                jump |= ref not in smooth
                if st.n_known >= len(st.known_vr):
                    continue
                j = st.n_known
                st.known_vr[j], st.n_known = ref, j + 1
                known.append(ref)
            else:
                j = known.index(ref)
                if st.known_value[j] != value:
                    changed = True
                    jump |= ref not in smooth
            st.known_value[j] = value
        if jump:                       # a jump of the right-hand side: restart at the step
            st.jumped = 1
        return changed

    def real_writer(self, refs):
        refs = tuple(refs)
        full = super().real_writer(refs)
        disc = [i for i, r in enumerate(refs) if r in self._discrete_refs]
        cont = [i for i in range(len(refs)) if i not in disc]
        cont_refs = [refs[i] for i in cont]
        cont_w = super().real_writer(cont_refs) if cont else None
        disc_w = super().real_writer([refs[i] for i in disc]) if disc else None
        last = {"disc": None}

        def write(values):
            if not self._in_continuous_mode():
                full(values)
                return
            c, d = [values[i] for i in cont], [values[i] for i in disc]
            if cont_w is not None and self._changed(cont_refs, c):
                cont_w(c)
            if disc_w is not None and d != last["disc"]:
                last["disc"] = d
                self._queued.append((lambda r, v: disc_w(v), None, d))
        return write

    def set_real(self, refs, values) -> None:
        self.real_writer(refs)(values)

    def set_integer(self, refs, values) -> None:
        self._write(super().set_integer, refs, list(values))

    def set_boolean(self, refs, values) -> None:
        self._write(super().set_boolean, refs, list(values))

    def set_string(self, refs, values) -> None:
        self._write(super().set_string, refs, list(values))

    # ------------------------------------------------------------------ stepping
    def stepper(self):
        return self.do_step

    def native_functions(self):
        """The C integrator's step and Real get/set on this instance's state record, for
        the stepping core: a Model Exchange FMU stepped like a co-simulation one. None
        without the C integrator, with discrete inputs (set only in event mode, which the
        Python step applies) or with Reals that are not scalar Float64 (FMI 3.0)."""
        from .contract import NativeFunctions
        if self._native is None or self._discrete_refs or any(
                v.fmi_type in ("Float32", "Float64") and (v.fmi_type != "Float64" or v.size != 1)
                for v in self.info.variables.values()):
            return None
        lib = self._native
        return NativeFunctions(ctypes.addressof(self._st), _addr(lib.me_step),
                               _addr(lib.me_get_real), _addr(lib.me_set_real))

    def do_step(self, t: float, h: float) -> str:
        """Integrate from ``t`` to ``t + h``: 'ok', or 'terminate' (the FMU asked to end)."""
        if self._terminate:
            return "terminate"
        cur = self._in_call
        cur.t, cur.h, cur.call = t, h, STEP_CODE
        try:
            if self._queued:
                self._count("events_input")
                self._handle_event(apply_queued=True)
            if self._native is None:
                if self._st.jumped and not self._terminate:
                    self._restart_at_jump()
                return self._step(t, h)
            return self.step_status(self._native.me_step(ctypes.byref(self._st), t, h, 1), t, h)
        finally:
            cur.call = 0

    def step_status(self, status: int, t: float, h: float) -> str:
        """The C integrator's step status (0 ok, 2 terminate, 3 a failure it recorded) as
        the Python step says it: 'ok', 'terminate', or the ModelError it raises."""
        if status == 0:
            return "ok"
        if status == 2:
            return "terminate"
        st = self._st
        if st.cvode_flag < 0:
            self.note_status(3)
            info = self._solver.error_info or (st.cvode_flag, "?", "?", "?")
            st.cvode_flag = 0
            raise self.call_error(f"Model Exchange step (CVODE) from t = {self.time:.6g} s",
                                  "CVode error (code %s) in module %s, function %s: %s" % info)
        from .me_native import function_names
        name, code = function_names(st.version)[st.failed_fn], st.failed_status
        st.failed_fn = -1
        self.note_status(code)
        raise self.call_error(f"{name} during the CVODE integration to t = {self.time:.6g} s",
                              STATUS.get(code, code))

    def last_successful_time(self):
        return self._st.last_time if self._terminate else None

    # ------------------------------------------------------------------ state, statistics
    def get_state(self):
        return (self._call("getFMUState"), self.time, self._next_event)

    def free_state(self, state) -> None:
        super().free_state(state[0])

    def set_state(self, state) -> None:
        fmu_state, self.time, self._next_event = state
        self._call("setFMUState", fmu_state)
        self._terminate, self._queued = False, []
        self._st.n_known = 0           # the restored FMU holds its own inputs: write again
        if self._solver is not None:
            self._reset_solver()

    def _cvode_counts(self) -> dict:
        from fmpy.sundials.libraries import sundials_cvode
        from .me_native import TOTALS
        out = {}
        for key, func in zip(TOTALS, ("CVodeGetNumSteps", "CVodeGetNumRhsEvals",
                                      "CVodeGetNumErrTestFails", "CVodeGetNumGEvals")):
            n = ctypes.c_long()
            getattr(sundials_cvode, func)(ctypes.c_void_p(self._st.cvode_mem), ctypes.byref(n))
            out[key] = n.value
        return out

    def _reset_solver(self, first_step_s: float = 0.0) -> None:
        """CVodeReInit at the current time (it also zeroes CVODE's counters: kept here),
        CVODE's first step ``first_step_s`` (0: its estimate): me_integrator.c's reinit."""
        if self._native is not None:
            self._native.me_reset(ctypes.byref(self._st))
            return
        for i, n in enumerate(self._cvode_counts().values()):
            self._st.totals[i] += n
        self._solver.reset(self.time)
        _cvode_call("CVodeSetInitStep", ctypes.c_double)(self._st.cvode_mem, first_step_s)
        self._count("restarts")

    def _restart_at_jump(self) -> None:
        """me_integrator.c's me_restart_at_jump: the last accepted step as the first."""
        last = ctypes.c_double(0.0)
        _cvode_call("CVodeGetLastStep", ctypes.POINTER(ctypes.c_double))(
            self._st.cvode_mem, ctypes.byref(last))
        self._st.jumped = 0
        self._count("restarts_at_input_jumps")
        self._reset_solver(last.value if last.value > 0.0 else 0.0)

    def stats(self) -> dict:
        """CVODE's and the event handling's counts so far (for the sidecar)."""
        from .me_native import COUNTS, TOTALS
        where = "in C" if self._native is not None else "from Python"
        out = dict(zip(COUNTS, self._st.counts),
                   solver=f"CVODE (SUNDIALS, via fmpy), BDF, driven {where}",
                   relative_tolerance=self._solver.reltol if self._solver else None)
        if self._solver is not None:
            now = self._cvode_counts()
            out.update({k: self._st.totals[i] + now[k] for i, k in enumerate(TOTALS)})
        return out

    def close(self) -> None:
        if self._native is not None and self._solver is not None:
            self._solver.close()
        self._solver = None                     # frees CVODE's memory (fmpy's __del__)
        super().close()


def _addr(func) -> int:
    return ctypes.cast(func, ctypes.c_void_p).value


class ModelExchange2(ModelExchangeBase, Fmi2Access):
    """An FMI 2.0 Model Exchange instance."""

    def __init__(self, info, instance_name: str):
        from fmpy.fmi2 import FMU2Model
        self._init_log(info, instance_name)
        self._instantiate(FMU2Model)
        self._me_init()

    def enter_initialization(self) -> None:
        tol, start, stop = self._experiment
        self._call("setupExperiment", tolerance=tol, startTime=start, stopTime=stop)
        self._call("enterInitializationMode")

    def _update_discrete_states(self):
        return self._call("newDiscreteStates")

    def _derivatives_function(self):
        return self._fmu.getDerivatives


class ModelExchange3(ModelExchangeBase, Fmi3Access):
    """An FMI 3.0 Model Exchange instance."""

    def __init__(self, info, instance_name: str):
        from fmpy.fmi3 import FMU3Model
        self._init_log(info, instance_name)
        self._instantiate(FMU3Model)
        self._me_init()

    def _update_discrete_states(self):
        return self._call("updateDiscreteStates")

    def _derivatives_function(self):
        return self._fmu.getContinuousStateDerivatives


def ModelExchangeSlave(info, instance_name: str):
    """The Model Exchange slave for ``info``'s FMI version."""
    cls = ModelExchange3 if info.fmi3 else ModelExchange2
    return cls(info, instance_name)


_CVODE_CALLS: dict = {}


def _cvode_call(name: str, *argtypes):
    """CVODE's function ``name`` (cvode_mem first), bound once."""
    if name not in _CVODE_CALLS:
        from fmpy.sundials.libraries import sundials_cvode
        func = getattr(sundials_cvode, name)
        func.argtypes, func.restype = (ctypes.c_void_p, *argtypes), ctypes.c_int
        _CVODE_CALLS[name] = func
    return _CVODE_CALLS[name]
