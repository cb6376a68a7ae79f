"""The Python integration of a Model Exchange FMU: fmpy's CVODE solver with callbacks in
Python (:class:`PythonIntegration`, a mixin of :class:`.model_exchange.ModelExchangeBase`).

It is the reference the C integration (``me_integrator.c``) follows call for call, and what
runs without a C compiler or under ``BUSCOSIM_ENGINE=python``. The state it reads and writes
is the slave's state record (``time``, ``_next_event``, ``_terminate``, the
counters), the same record the C integration uses.
"""
from __future__ import annotations

import ctypes

from .base import STATUS


class _NoInput:
    """fmpy's solver asks its input object to apply signals; the master sets inputs itself."""

    @staticmethod
    def apply(*args, **kwargs):
        return None


def close_times(a: float, b: float) -> bool:
    """Two times are one: 1e-12 relative (at least 1e-12 s), far below any step."""
    return abs(a - b) <= 1e-12 * max(1.0, abs(b))


_CVODE: list = []          # fmpy's CVode function and its two flags, bound once


class PythonIntegration:
    """CVODE driven from Python between communication points (see the module's text)."""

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

    def _python_solver(self, start: float, max_step: float, reltol: float) -> None:
        from fmpy.sundials import CVodeSolver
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
            maxStep=max_step, relativeTolerance=reltol)
        self._st.cvode_mem = self._solver.cvode_mem
        self._tret = ctypes.c_double()
        self._tret_ref = ctypes.byref(self._tret)
        if not _CVODE:
            from fmpy.sundials.cvode import CV_NORMAL, CV_ROOT_RETURN, CVode
            from fmpy.sundials.libraries import sundials_cvode
            stop = sundials_cvode.CVodeSetStopTime
            stop.argtypes, stop.restype = (ctypes.c_void_p, ctypes.c_double), ctypes.c_int
            _CVODE.extend((CVode, CV_NORMAL, CV_ROOT_RETURN, stop))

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

    def _step(self, t: float, h: float) -> str:
        t_end = t + h
        try:
            while not self._terminate and not close_times(self.time, t_end):
                self._integrate_to(t_end)
        except RuntimeError as exc:             # CVODE's failure (fmpy raises RuntimeError)
            self.note_status(3)
            raise self.call_error(f"Model Exchange step (CVODE) from t = {self.time:.6g} s",
                                  exc) from None
        return "terminate" if self._terminate else "ok"

    def _integrate_to(self, t_end: float) -> None:
        t_next = t_end
        if self._next_event is not None and self._next_event < t_end \
                and not close_times(self._next_event, t_end):
            t_next = max(self._next_event, self.time)
        if self._st.n_known:                   # inputs written: never past the step's end
            _CVODE[3](self._st.cvode_mem, t_end)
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
                self._terminate, self._st.last_time = True, time
                return
        time_event = self._next_event is not None and close_times(time, self._next_event)
        if state_event or time_event or step_event:
            for kind, hit in (("time", time_event), ("state", state_event), ("step", step_event)):
                self._count(f"events_{kind}", int(bool(hit)))
            self._handle_event()
