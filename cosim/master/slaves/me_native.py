"""The one Python binding of the Model Exchange integrator in C (``me_integrator.c``).

:class:`MeState` is the integration's state record, the same fields in both integrations
(the C one and the Python one of :mod:`.model_exchange`). :func:`native_cvode` creates CVODE
for the C integration with the settings of fmpy's ``CVodeSolver`` (BDF, dense direct
solver, abstol = nominals × reltol, maximum step, 500 steps per call, no inactive-root
warning), the right-hand side and root functions being the C ones.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_double, c_int, c_long, c_uint, c_void_p
from pathlib import Path

from cosim.master.clib import compiled

SOURCE = Path(__file__).with_name("me_integrator.c")
MAX_KNOWN = 64
#: the FMU functions of the context, in me_integrator.c's order ("{p}" the version prefix)
FUNCTIONS = ("{p}SetTime", "{p}SetContinuousStates", "{p}GetContinuousStates", "{derivatives}",
             "{p}GetEventIndicators", "{p}GetNominalsOfContinuousStates",
             "{p}CompletedIntegratorStep", "{p}EnterEventMode", "{update}",
             "{p}EnterContinuousTimeMode", "{set}", "{get}")
_NAMES = {2: dict(p="fmi2", derivatives="fmi2GetDerivatives", update="fmi2NewDiscreteStates",
                  set="fmi2SetReal", get="fmi2GetReal"),
          3: dict(p="fmi3", derivatives="fmi3GetContinuousStateDerivatives",
                  update="fmi3UpdateDiscreteStates", set="fmi3SetFloat64", get="fmi3GetFloat64")}
#: the counters of MeState.counts and .totals, in order
COUNTS = ("events_time", "events_state", "events_step", "events_input", "restarts",
          "restarts_at_input_jumps")
TOTALS = ("steps", "rhs_evaluations", "error_test_failures", "root_evaluations")
_SUN = ("CVode", "CVodeReInit", "N_VGetArrayPointer", "CVodeGetNumSteps",
        "CVodeGetNumRhsEvals", "CVodeGetNumErrTestFails", "CVodeGetNumGEvals",
        "CVodeSetStopTime", "CVodeGetLastStep", "CVodeSetInitStep")


class MeState(Structure):
    """me_integrator.c's ``me_ctx``."""
    _fields_ = [("comp", c_void_p), ("fn", c_void_p * len(FUNCTIONS)),
                ("sun", c_void_p * len(_SUN)), ("cvode_mem", c_void_p), ("x", c_void_p),
                ("px", POINTER(c_double)), ("pabstol", POINTER(c_double)), ("reltol", c_double),
                ("version", c_int), ("nx", c_int), ("nz", c_int), ("discrete", c_int),
                ("needs_completed", c_int), ("time", c_double), ("next_event", c_double),
                ("last_time", c_double), ("has_next_event", c_int), ("terminate", c_int),
                ("counts", c_long * len(COUNTS)),
                ("totals", c_long * len(TOTALS)), ("failed_fn", c_int),
                ("failed_status", c_int), ("cvode_flag", c_int), ("n_known", c_int),
                ("known_vr", c_uint * MAX_KNOWN), ("known_value", c_double * MAX_KNOWN),
                ("jumped", c_int), ("n_smooth", c_int), ("smooth_vr", c_uint * MAX_KNOWN)]


def function_names(version: int) -> tuple[str, ...]:
    """The C names of the context's FMU functions for FMI ``version`` (2 or 3)."""
    return tuple(f.format(**_NAMES[version]) for f in FUNCTIONS)


def library():
    """The loaded integrator (a ctypes CDLL), or a str saying why there is none."""
    return compiled(SOURCE, "the Model Exchange integrator", _bind_library)


def _bind_library(lib):
    lib.me_ctx_size.restype = ctypes.c_size_t
    if lib.me_ctx_size() != ctypes.sizeof(MeState):      # a record out of step with the C
        return (f"the Model Exchange integrator's record ({lib.me_ctx_size()} bytes) "
                f"does not match its binding ({ctypes.sizeof(MeState)} bytes)")
    p = POINTER(MeState)
    for name, args in (("me_step", (p, c_double, c_double, c_int)), ("me_reset", (p,)),
                       ("me_restart_at_jump", (p,)), ("me_finish_event", (p,)),
                       ("me_set_real", (p, c_void_p, ctypes.c_size_t, c_void_p))):
        getattr(lib, name).argtypes = args
        getattr(lib, name).restype = None if name in ("me_reset", "me_restart_at_jump") \
            else c_int
    return None


def bind(state: MeState, dll, version: int) -> None:
    """The FMU's functions (from its library ``dll``) and CVODE's into ``state``."""
    from fmpy.sundials.libraries import sundials_cvode, sundials_nvecserial
    for i, name in enumerate(function_names(version)):
        state.fn[i] = ctypes.cast(dll._FuncPtr((name, dll)), c_void_p).value
    for i, name in enumerate(_SUN):
        lib = sundials_nvecserial if name.startswith("N_V") else sundials_cvode
        state.sun[i] = ctypes.cast(getattr(lib, name), c_void_p).value


class NativeCvode:
    """CVODE for the C integration of ``state`` (created as fmpy's ``CVodeSolver`` creates
    it, with me_integrator.c's callbacks and ``state`` as their user data); freed on close."""

    def __init__(self, lib, state: MeState, start: float, max_step: float, reltol: float):
        from fmpy import sundials as sun
        from fmpy.sundials.libraries import sundials_cvode
        nx = state.nx if not state.discrete else 1
        self.error_info, self.reltol = None, reltol
        self.sunctx = sun.SUNContext()
        _check(sun.SUNContext_Create(sun.SUN_COMM_NULL, ctypes.byref(self.sunctx)))
        self.x, self.abstol = sun.N_VNew_Serial(nx, self.sunctx), sun.N_VNew_Serial(nx, self.sunctx)
        state.x, state.reltol = ctypes.cast(self.x, c_void_p).value, reltol
        state.px = ctypes.cast(sun.NV_DATA_S(self.x), POINTER(c_double))
        state.pabstol = ctypes.cast(sun.NV_DATA_S(self.abstol), POINTER(c_double))
        if state.discrete:
            state.px[0], state.pabstol[0] = 1.0, 1.0
        else:
            _fmu_vector(state, 2, state.px, nx)       # GetContinuousStates
            _fmu_vector(state, 5, state.pabstol, nx)  # GetNominalsOfContinuousStates
        for i in range(nx):
            state.pabstol[i] *= reltol
        self.mem = sun.CVodeCreate(sun.CV_BDF, self.sunctx)
        state.cvode_mem = self.mem
        self._rhs, self._roots = sun.CVRhsFn(_addr(lib.me_rhs)), sun.CVRootFn(_addr(lib.me_roots))
        _check(sun.CVodeInit(self.mem, self._rhs, start, self.x))
        _check(sun.CVodeSVtolerances(self.mem, reltol, self.abstol))
        _check(sun.CVodeRootInit(self.mem, state.nz, self._roots))
        self.A = sun.SUNDenseMatrix(nx, nx, self.sunctx)
        self.LS = sun.SUNLinSol_Dense(self.x, self.A, self.sunctx)
        _check(sun.CVodeSetLinearSolver(self.mem, self.LS, self.A))
        _check(sun.CVodeSetMaxStep(self.mem, max_step))
        _check(sun.CVodeSetMaxNumSteps(self.mem, 500))
        _check(sun.CVodeSetNoInactiveRootWarn(self.mem))
        sundials_cvode.CVodeSetUserData.argtypes = (c_void_p, c_void_p)
        _check(sundials_cvode.CVodeSetUserData(self.mem, ctypes.addressof(state)))
        self._handler = sun.SUNErrHandlerFn(self._on_error)
        _check(sun.SUNContext_PushErrHandler(self.sunctx, self._handler, None))

    def _on_error(self, line, func, file, msg, code, user_data, sunctx) -> None:
        self.error_info = (code, func.decode("utf-8", "replace"),
                           file.decode("utf-8", "replace"), msg.decode("utf-8", "replace"))

    def close(self) -> None:
        """CVODE's memory, its vectors, matrix, linear solver and context freed (fmpy's
        solver frees only the first: a study's worker makes thousands of instances)."""
        from fmpy.sundials import CVodeFree
        from fmpy.sundials.libraries import sundials_core as core
        if not self.mem:
            return
        CVodeFree(ctypes.byref(c_void_p(self.mem)))
        self.mem = None
        core.SUNLinSolFree.argtypes = core.SUNMatDestroy.argtypes = (c_void_p,)
        core.N_VDestroy.argtypes = (c_void_p,)
        core.SUNLinSolFree(ctypes.cast(self.LS, c_void_p))
        core.SUNMatDestroy(ctypes.cast(self.A, c_void_p))
        for v in (self.x, self.abstol):
            core.N_VDestroy(ctypes.cast(v, c_void_p))
        core.SUNContext_Free(ctypes.byref(self.sunctx))


def _check(status) -> None:
    if status != 0:
        raise RuntimeError(f"a call to CVODE failed while setting it up (status {status})")


def _addr(func) -> int:
    return ctypes.cast(func, c_void_p).value


def _fmu_vector(state: MeState, index: int, out, n: int) -> int:
    """One of the context's FMU vector functions (e.g. GetContinuousStates) into ``out``."""
    f = ctypes.CFUNCTYPE(c_int, c_void_p, POINTER(c_double), ctypes.c_size_t)(state.fn[index])
    status = f(state.comp, out, n)
    if status > 1 and state.failed_fn < 0:
        state.failed_fn, state.failed_status = index, status
    return status
