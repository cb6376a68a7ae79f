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

Inputs: a continuous input written between steps restarts the solver (the input jumps
at the communication point); a discrete input (Integer, Boolean, String, a Real of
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

_DISCRETE_FAMILIES = ("Integer", "Enumeration", "Boolean", "String", "Binary")


class _NoInput:
    """fmpy's solver asks its input object to apply signals; the master sets inputs itself."""

    @staticmethod
    def apply(*args, **kwargs):
        return None


def _close(a: float, b: float) -> bool:
    """Two times are one: 1e-12 relative (at least 1e-12 s), far below any step."""
    return abs(a - b) <= 1e-12 * max(1.0, abs(b))


_CVODE: list = []          # fmpy's CVode function and its two flags, bound once


class ModelExchangeBase:
    """The slave interface over a Model Exchange instance (version specifics in subclasses)."""

    def _me_init(self) -> None:
        self.time, self._next_event, self._solver = None, None, None
        self._terminate, self._last_time = False, None
        self._queued: list = []          # (setter, refs, values) for the next event
        self._restart = False
        self._totals: dict = {}
        self._counts = {"events_time": 0, "events_state": 0, "events_step": 0,
                        "events_input": 0, "restarts": 0}
        self._discrete_refs = {v.ref for v in self.info.variables.values()
                               if v.causality == "input" and (v.variability == "discrete"
                                                              or v.type in _DISCRETE_FAMILIES)}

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

    def _raw(self, name: str, *argtypes):
        """``f(*args)`` calling the FMU's C function ``name`` on this instance directly (no
        fmpy wrapper: CVODE calls these thousands of times); a failure is remembered in
        ``self._failed`` (CVODE's callbacks cannot raise) and raised after the step."""
        dll = self._fmu.dll
        func = dll._FuncPtr((name, dll))
        func.argtypes = (ctypes.c_void_p, *argtypes)
        comp = ctypes.c_void_p(self._fmu.component)

        def call(*args):
            status = func(comp, *args)
            if status > 1 and self._failed is None:
                self.note_status(status)
                self._failed = (name, status)
            return status
        return call

    def _make_solver(self) -> None:
        from fmpy.sundials import CVodeSolver
        tol, start, stop = self._experiment
        p = self.version_prefix
        vec, n = ctypes.POINTER(ctypes.c_double), ctypes.c_size_t
        self._failed = None
        self._set_time = self._raw(f"{p}SetTime", ctypes.c_double)
        b = ctypes.c_int if p == "fmi2" else ctypes.c_bool
        self._completed = self._raw(f"{p}CompletedIntegratorStep", b, ctypes.POINTER(b),
                                    ctypes.POINTER(b))
        self._flags = (b(), b())
        self._flag_refs = tuple(ctypes.byref(f) for f in self._flags)
        derivatives = "fmi2GetDerivatives" if p == "fmi2" else "fmi3GetContinuousStateDerivatives"
        self._solver = CVodeSolver(
            nx=self.info.n_states, nz=self.info.n_event_indicators,
            get_x=self._raw(f"{p}GetContinuousStates", vec, n),
            set_x=self._raw(f"{p}SetContinuousStates", vec, n),
            get_dx=self._raw(derivatives, vec, n), get_z=self._raw(f"{p}GetEventIndicators", vec, n),
            get_nominals=self._raw(f"{p}GetNominalsOfContinuousStates", vec, n),
            set_time=self._set_time, input=_NoInput(), startTime=start,
            maxStep=(stop - start) / 50.0 if stop is not None else float("inf"),
            relativeTolerance=tol if tol is not None else 1e-5)
        self._needs_completed = self.info.capabilities.get("needsCompletedIntegratorStep", True)
        self._tret = ctypes.c_double()
        self._tret_ref = ctypes.byref(self._tret)
        if not _CVODE:
            from fmpy.sundials.cvode import CV_NORMAL, CV_ROOT_RETURN, CVode
            _CVODE.extend((CVode, CV_NORMAL, CV_ROOT_RETURN))

    def _cvode_step(self, t_next: float) -> tuple[bool, float]:
        """CVode to ``t_next`` (CV_NORMAL: interpolated there, or stopped at a root); the FMU
        gets the states at the time reached. fmpy's ``CVodeSolver.step`` without its copy of
        the FMU's states into the output vector before the call (CVODE only writes it)."""
        s = self._solver
        flag = _CVODE[0](s.cvode_mem, t_next, s.x, self._tret_ref, _CVODE[1])
        if not s.discrete:
            s.set_x(s.px, s.nx)
        if flag < 0:
            raise RuntimeError("CVode error (code %s) in module %s, function %s: %s"
                               % (s.error_info or (flag, "?", "?", "?")))
        return flag == _CVODE[2], self._tret.value

    def _raise_failed(self) -> None:
        if self._failed is not None:
            name, status = self._failed
            self._failed = None
            raise self.call_error(f"{name} during the CVODE integration to t = "
                                  f"{self.time:.6g} s", STATUS.get(status, status))

    # ------------------------------------------------------------------ events
    def _event_iteration(self) -> None:
        """Update discrete states until none changes (FMI 2.0.2 §3.2.2, FMI 3.0 §3.2.3)."""
        while True:
            need, terminate, _, _, defined, t_next = self._update_discrete_states()
            if terminate:
                self._terminate, self._last_time = True, self.time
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

    def real_writer(self, refs):
        refs = tuple(refs)
        full = super().real_writer(refs)
        disc = [i for i, r in enumerate(refs) if r in self._discrete_refs]
        cont = [i for i in range(len(refs)) if i not in disc]
        cont_w = super().real_writer([refs[i] for i in cont]) if cont else None
        disc_w = super().real_writer([refs[i] for i in disc]) if disc else None
        last = {"cont": None, "disc": None}

        def write(values):
            if not self._in_continuous_mode():
                full(values)
                return
            c, d = [values[i] for i in cont], [values[i] for i in disc]
            if cont_w is not None and c != last["cont"]:   # a jump: the solver restarts
                last["cont"] = c
                cont_w(c)
                self._restart = True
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

    def do_step(self, t: float, h: float) -> str:
        """Integrate from ``t`` to ``t + h``: 'ok', or 'terminate' (the FMU asked to end)."""
        if self._terminate:
            return "terminate"
        cur = self._in_call
        cur.t, cur.h, cur.call = t, h, STEP_CODE
        try:
            return self._step(t, h)
        finally:
            cur.call = 0

    def step_status(self, status: int, t: float, h: float) -> str:
        """Never reached: the stepping core does not run Model Exchange (see contract)."""
        raise self.call_error(f"Model Exchange step (t = {t:.6g} s)", STATUS.get(status, status))

    def _step(self, t: float, h: float) -> str:
        if self._queued:
            self._counts["events_input"] += 1
            self._handle_event(apply_queued=True)
        elif self._restart:
            self._reset_solver()
        self._restart = False
        t_end = t + h
        try:
            while not self._terminate and not _close(self.time, t_end):
                self._integrate_to(t_end)
        except RuntimeError as exc:             # CVODE's failure (fmpy raises RuntimeError)
            self.note_status(3)
            raise self.call_error(f"Model Exchange step (CVODE) from t = {self.time:.6g} s",
                                  exc) from None
        return "terminate" if self._terminate else "ok"

    def _integrate_to(self, t_end: float) -> None:
        t_next = t_end
        if self._next_event is not None and self._next_event < t_end \
                and not _close(self._next_event, t_end):
            t_next = max(self._next_event, self.time)
        state_event, time = self._cvode_step(t_next)
        self._set_time(time)
        self.time = time
        self._raise_failed()
        step_event = False
        if self._needs_completed:
            event, terminate = self._flags
            self._completed(True, *self._flag_refs)
            self._raise_failed()
            step_event = bool(event.value)
            if terminate.value:
                self._terminate, self._last_time = True, time
                return
        time_event = self._next_event is not None and _close(time, self._next_event)
        if state_event or time_event or step_event:
            for kind, hit in (("state", state_event), ("time", time_event), ("step", step_event)):
                self._counts[f"events_{kind}"] += bool(hit)
            self._handle_event()

    def last_successful_time(self):
        return self._last_time

    # ------------------------------------------------------------------ state, statistics
    def get_state(self):
        return (self._call("getFMUState"), self.time, self._next_event)

    def set_state(self, state) -> None:
        fmu_state, self.time, self._next_event = state
        self._call("setFMUState", fmu_state)
        self._terminate, self._queued, self._restart = False, [], False
        if self._solver is not None:
            self._reset_solver()

    def _cvode_counts(self) -> dict:
        from fmpy.sundials.libraries import sundials_cvode
        out = {}
        for key, func in (("steps", "CVodeGetNumSteps"), ("rhs_evaluations", "CVodeGetNumRhsEvals"),
                          ("error_test_failures", "CVodeGetNumErrTestFails"),
                          ("root_evaluations", "CVodeGetNumGEvals")):
            n = ctypes.c_long()
            getattr(sundials_cvode, func)(ctypes.c_void_p(self._solver.cvode_mem), ctypes.byref(n))
            out[key] = n.value
        return out

    def _reset_solver(self) -> None:
        """CVodeReInit at the current time (it also zeroes CVODE's counters: kept here)."""
        for key, n in self._cvode_counts().items():
            self._totals[key] = self._totals.get(key, 0) + n
        self._solver.reset(self.time)
        self._counts["restarts"] += 1

    def stats(self) -> dict:
        """CVODE's and the event handling's counts so far (for the sidecar)."""
        out = dict(self._counts, solver="CVODE (SUNDIALS, via fmpy), BDF",
                   relative_tolerance=self._solver.reltol if self._solver else None)
        totals = dict(self._totals)
        if self._solver is not None:
            for key, n in self._cvode_counts().items():
                totals[key] = totals.get(key, 0) + n
        out.update(totals)
        return out

    def close(self) -> None:
        self._solver = None                     # frees CVODE's memory (fmpy's __del__)
        super().close()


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
    cls = ModelExchange3 if info.fmi_version.startswith("3") else ModelExchange2
    return cls(info, instance_name)
