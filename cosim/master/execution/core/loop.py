"""The Python side of the stepping core: the run's plan as C structures, chunks of steps.

:class:`CoreLoop` is built from an :class:`~cosim.master.execution.execution.Execution` after start-up
(instances initialized, the recorder's first row taken) and runs steps in chunks; at the
first step the core does not finish (a status other than OK/Warning, a non-finite output) it
hands the instances' state back to the Python objects and says where it stopped.
"""
from __future__ import annotations

import ctypes
import math
import time
from ctypes import POINTER, Structure, c_double, c_int, c_long, c_void_p

import numpy as np

from cosim.master.execution.manipulators import (
    Pulse, SetValue, StepChange, step_window, step_index)
from cosim.master.execution.core import MAX_INSTANCES, library
from cosim.master.arena import core_record, core_record_left, core_rows

_D = POINTER(c_double)
_I = POINTER(c_int)
CALLS = {1: "SetReal", 2: "DoStep", 3: "GetReal"}
#: the core's ``why`` when an FMU call crashed under :func:`recover_crashes`
CRASHED = 5


class _Inst(Structure):
    _fields_ = [("comp", c_void_p), ("do_step", c_void_p), ("get_real", c_void_p),
                ("set_real", c_void_p), ("n_out", c_int), ("n_in", c_int),
                ("out_vr", c_void_p), ("in_vr", c_void_p),
                ("out", _D), ("prev", _D), ("inp", _D), ("scratch", _D),
                ("version", c_int), ("event", c_void_p), ("terminate", c_void_p),
                ("early", c_void_p), ("last_time", c_void_p)]


class _Link(Structure):
    _fields_ = [("src", c_int), ("src_slot", c_int), ("dst", c_int), ("dst_slot", c_int),
                ("extrapolate", c_int), ("scale", c_double), ("offset", c_double)]


class _Run(Structure):
    _fields_ = [("n_inst", c_int), ("inst", POINTER(_Inst)), ("n_links", c_int),
                ("links", POINTER(_Link)), ("link_start", _I), ("order", _I), ("jacobi", c_int),
                ("n_over", c_int), ("over_inst", _I), ("over_slot", _I), ("over_linked", _I),
                ("over_last", _D), ("over_values", _D), ("n_cols", c_int), ("col_inst", _I),
                ("col_out", _I), ("col_slot", _I), ("decimation", c_long), ("n_steps", c_long),
                ("t0", c_double), ("h", c_double), ("k", c_long), ("at", c_int), ("call", c_int),
                ("why", c_int), ("fail_inst", c_int), ("fail_pos", c_int),
                ("fail_status", c_int), ("fail_slot", c_int), ("h_last", c_double),
                ("fail_call", c_int)]


def inst_record(slave, out_refs, in_refs, keep: list, bufs=(None,) * 4) -> _Inst:
    """The core's record of ``slave``: its C functions, the value references of its Real
    outputs and inputs (kept alive in ``keep``) and ``bufs`` (out, prev, inp, scratch)."""
    vrs = [(ctypes.c_uint * max(1, len(out_refs)))(*out_refs),
           (ctypes.c_uint * max(1, len(in_refs)))(*in_refs)]
    keep += vrs
    nf = slave.native_functions()
    return _Inst(nf.component, nf.do_step, nf.get_real, nf.set_real, len(out_refs),
                 len(in_refs), ctypes.addressof(vrs[0]), ctypes.addressof(vrs[1]), *bufs,
                 nf.version, *nf.flags)


def unsupported(execution, instances, observers) -> str | None:
    """Why the core cannot run this execution, or None."""
    from cosim.master.model import pythonfmu_rules as pythonfmu
    if isinstance(library(), str):
        return library()
    if len(instances) > MAX_INSTANCES:
        return f"more than {MAX_INSTANCES} instances"
    for inst in instances:
        if pythonfmu.made_by_pythonfmu(inst.info.generation_tool or ""):
            return f"{inst.name} is a PythonFMU FMU"
        if inst.slave.native_functions() is None:
            return (f"{inst.name} is not an instance in this process the core can call "
                    "(co-simulation or Model Exchange with scalar Float64 variables only: FMI "
                    "2.0 Real, FMI 3.0 Float64; Model Exchange without discrete inputs)")
        if not inst.only_real:
            return f"{inst.name} connects or records variables that are not Real"
    if any(c[4] for c in execution.recorded_columns):
        return "a recorded variable is a String or a 64-bit integer"
    bad = [type(ob).__name__ for ob in observers if not ob.samples_in_chunks]
    if bad:
        return f"observers that look at every step: {', '.join(bad)}"
    return None


def step_loop(execution, instances, observers=(), cols=None):
    """The one choice of stepping loop, for runs and sessions alike: ``(CoreLoop, None)``
    where the compiled core runs ``execution``, else ``(None, notice)``; the notice says why
    when the experiment asked for ``engine = "core"`` (None for auto and python).
    ``cols``: what the core records (default the run's columns)."""
    from cosim.master.clib import engine as chosen
    engine = chosen(execution.system.spec.experiment.engine)
    if engine == "python":
        return None, None
    why = unsupported(execution, instances, observers)
    if why is not None:
        return None, (f"engine core: {why}; the Python loop runs this system"
                      if engine == "core" else None)
    return CoreLoop(execution, instances, cols), None


def _ints(values):
    return (c_int * max(1, len(values)))(*values)


def _doubles(values):
    return (c_double * max(1, len(values)))(*values)


def event_values(m, k0: int, k1: int, t0: float, h: float) -> np.ndarray:
    """``m.value_at(k, t0, h)`` for k in [k0, k1), NaN for None; vectorized for the
    kinds whose value is a step index comparison (bit-identical), else one call a step."""
    ks = np.arange(k0, k1)
    if type(m) is Pulse:
        a, b = step_window(m.start_s, m.duration_s, t0, h)
        return np.where((ks >= a) & (ks < b), float(m.value), float(m.base))
    if type(m) is StepChange:
        return np.where(ks >= step_index(m.start_s, t0, h), float(m.value), float(m.base))
    if type(m) is SetValue:
        return np.where(ks >= step_index(m.time_s, t0, h), float(m.set_to), np.nan)
    if getattr(m, "constant", False):          # a value that does not depend on the step
        v = m.value_at(k0, t0, h)
        return np.full(len(ks), np.nan if v is None else float(v))
    out = [m.value_at(int(k), t0, h) for k in ks]
    return np.array([np.nan if v is None else float(v) for v in out])


class CoreLoop:
    """One execution's plan in C; :meth:`run` steps chunks until the end or a failure."""

    def __init__(self, execution, instances, cols=None):
        """``cols``: (label, instance, "out" or "in", slot) recorded; default the run's."""
        self.ex, self.instances = execution, instances
        self.lib = library()
        self._keep = []
        # steps per chunk: short at first (Ctrl-C and beats stay quick with a slow FMU),
        # doubled while a chunk takes < 20 ms; kept for the next run() of this plan (a
        # session's many short runs start at the size learnt)
        self.chunk = 256
        algo = execution.algorithm
        insts = (_Inst * len(instances))()
        for i, inst in enumerate(instances):
            insts[i] = self._inst(inst)
        links, start = [], [0]
        for i in range(len(instances)):
            for _src, s_slot, d_slot, scale, offset, extrapolate, src in algo.plan[i]:
                links.append(_Link(src, s_slot, i, d_slot, int(bool(extrapolate)), scale,
                                   offset))
            start.append(len(links))
        link_arr = (_Link * max(1, len(links)))(*links)
        targets = execution.event_slots
        self.n_over = len(targets)
        last = [np.nan if v is None else float(v) for v in execution.event_last]
        decimation = execution.system.spec.experiment.decimation if cols is None else 1
        cols = execution.recorded_columns if cols is None else cols
        r = _Run(len(instances), insts, len(links), link_arr, _ints(start), _ints(algo.order),
                 int(algo.kind == "jacobi"), self.n_over, _ints([t[0] for t in targets]),
                 _ints([t[1] for t in targets]),
                 _ints([int(t in execution.linked_inputs) for t in targets]), _doubles(last), None,
                 len(cols), _ints([c[1] for c in cols]), _ints([int(c[2] == "out") for c in cols]),
                 _ints([c[3] for c in cols]), decimation,
                 execution.n, execution.t0, execution.h, 0, -1, 0, 0, 0, 0, 0, 0,
                 execution.step_size(execution.n - 1))
        self._keep += [insts, link_arr, r.link_start, r.order, r.over_inst, r.over_slot,
                       r.over_linked, r.over_last, r.col_inst, r.col_out, r.col_slot]
        shared = core_record(_Run)        # a supervised run: where its parent can read it
        if shared is not None:
            ctypes.memmove(ctypes.addressof(shared), ctypes.addressof(r), ctypes.sizeof(_Run))
            self._keep.append(r)           # it keeps the arrays its pointers point to
            r = shared
        self.run_struct = r
        self.width = len(cols) + 1

    def _inst(self, inst) -> _Inst:
        bufs = [_doubles(inst.out_values), _doubles(inst.out_prev), _doubles(inst.in_values),
                _doubles(inst.out_values)]
        self._keep += bufs
        return inst_record(inst.slave, *inst.real_refs(), self._keep,
                           [ctypes.cast(b, _D) for b in bufs])

    def run(self, k0: int, on_rows, chunk_done, limit=None, k_end=None) -> int:
        """Steps from ``k0`` to the end in chunks; ``on_rows(rows)`` with each chunk's
        recorded rows, ``chunk_done(k)`` after it (True: stop, KeyboardInterrupt); returns
        the step at which the core stopped (the end, or the step a failure interrupted: then
        :attr:`failure` is set). ``limit(k)``: the step a chunk from ``k`` may not pass;
        ``k_end``: the step to stop at (default: the experiment's end)."""
        r, k = self.run_struct, k0
        n = self.ex.n if k_end is None else k_end
        shared = core_rows(self.width)       # a supervised run: where its parent can read them
        rows, got = shared if shared is not None else (np.empty((4096, self.width)), c_long(0))
        self._rows, self._got = rows, got
        self.failure = None
        while k < n:
            k1 = min(n, k + self.chunk, limit(k) if limit else n)
            values = self._events(k, k1)
            r.over_values = values.ctypes.data_as(_D) if values is not None else None
            t_start, full = time.perf_counter(), k1 - k >= self.chunk
            done = self.lib.core_steps(ctypes.byref(r), k, k1, rows.ctypes.data, ctypes.byref(got))
            if got.value:
                on_rows(rows[:got.value])
                got.value = 0
            if done < k1 - k:
                self.failure = (r.why, r.fail_inst, r.fail_pos, r.fail_status, r.fail_slot,
                                values[done] if values is not None else None, r.fail_call)
                self.sync()
                return k + done
            k = k1
            if chunk_done(k):
                self.sync()
                raise KeyboardInterrupt
            if full and time.perf_counter() - t_start < 0.02 and self.chunk < 4096:
                self.chunk *= 2                  # a full chunk was fast
        self.sync()
        return n

    def pending_rows(self) -> np.ndarray:
        """The rows the core recorded in the chunk it is in (a run abandoned in an FMU call)."""
        got = getattr(self, "_got", None)
        return self._rows[:got.value].copy() if got is not None else np.zeros((0, self.width))

    def _events(self, k0: int, k1: int):
        if not self.n_over:
            return None
        ex = self.ex
        return np.ascontiguousarray(np.column_stack(
            [event_values(m, k0, k1, ex.t0, ex.h) for m in ex.manipulators]), dtype=np.float64)

    def load(self) -> None:
        """The Python instances' values (and the events' last values) into the core: after
        a restored snapshot or steps of the Python loop."""
        r = self.run_struct
        for i, inst in enumerate(self.instances):
            c = r.inst[i]
            for j in range(c.n_out):
                c.out[j], c.prev[j] = inst.out_values[j], inst.out_prev[j]
            for j in range(c.n_in):
                c.inp[j] = inst.in_values[j]
        for j, v in enumerate(self.ex.event_last):
            r.over_last[j] = math.nan if v is None else float(v)

    def sync(self) -> None:
        """The core's values into the Python instances (and the events' last values)."""
        r = self.run_struct
        for i, inst in enumerate(self.instances):
            c = r.inst[i]
            inst.out_values = [c.out[j] for j in range(c.n_out)]
            inst.out_prev = [c.prev[j] for j in range(c.n_out)]
            inst.in_values = [c.inp[j] for j in range(c.n_in)]
        self.ex.event_last = [None if math.isnan(r.over_last[j]) else r.over_last[j]
                             for j in range(self.n_over)]

    def stuck_call(self) -> str | None:
        """The FMU call the core is in (for the watchdog), or None."""
        return core_call(self.run_struct, [(i.name, i.info) for i in self.instances],
                         self.ex.t0, self.ex.h)


def core_call(r, named_infos, t0: float, h: float) -> str | None:
    """The FMU call of the core's run record ``r`` (``named_infos``: (name, info) per
    instance), named for a message, or None when it is in none."""
    at, call = r.at, r.call
    if at < 0 or not call or at >= len(named_infos):
        return None
    from cosim.master.slaves.base import describe_call
    from cosim.master.slaves.calls import CODE
    name, info = named_infos[at]
    return describe_call(name, info, CODE[CALLS[call]], t0 + r.k * h, h)


def core_call_in(buf, named_infos, t0: float, h: float) -> str | None:
    """:func:`core_call` of the run record a supervised child left in the arena ``buf``."""
    return core_call(core_record_left(buf, _Run), named_infos, t0, h)


class recover_crashes:
    """``with recover_crashes() as guard:`` … ``guard.crashes`` (after the block): while in
    it, a fatal signal (SIGSEGV, SIGBUS, SIGILL, SIGFPE) in an FMU call of the compiled
    core's chunk fails the run naming the call, and the process goes on (core.c: crash
    recovery); elsewhere, and for SIGABRT (glibc aborts with its allocator's lock held), the
    handlers there were act as before.

    The crashed instance is never called again (its health is fatal: not even freed). What
    the FMU damaged before it crashed may damage the process later (a crash inside the C
    library on a heap the FMU corrupted can leave a lock held, and the process hang): for a
    caller that must go on (a notebook's ``isolate="never"``), not for a run that can be
    supervised."""

    def __enter__(self):
        lib = library()
        self._lib = None if isinstance(lib, str) or lib.core_recover_install() else lib
        self._before = self._lib.core_recovered() if self._lib is not None else 0
        self.crashes = 0
        return self

    @property
    def on(self) -> bool:
        """False: no core (no C compiler) or its handlers could not be installed."""
        return self._lib is not None

    def __exit__(self, *exc):
        if self._lib is not None:
            self.crashes = self._lib.core_recovered() - self._before
            self._lib.core_recover_remove()


def crashed_error(inst, call: str, t: float, h: float, number: int):
    """The ModelError of instance ``inst``'s ``call`` that crashed by signal ``number``; the
    instance is marked fatal (nothing is called on it again)."""
    from cosim.master.errors import ModelError
    from cosim.master.slaves.base import describe_call
    from cosim.master.slaves.calls import CODE, crash_words
    inst.slave.note_status(4)
    what = describe_call(inst.name, inst.info, CODE[call], t, h)
    return ModelError(f"{crash_words(what, number)}; this process went on, but the FMU "
                      "may have damaged its memory before it crashed: restart the process "
                      "(a notebook: its kernel) before trusting what it computes next "
                      "(isolate='auto' keeps an FMU's crash out of the caller's process)")


def finish_step(ex, instances, k: int, failure) -> None:
    """Step ``k``, where the core stopped, finished by the master's own rules: raises what
    the Python loop raises there (ModelError, TerminationRequested …)."""
    from cosim.master.errors import TerminationRequested
    from cosim.master.slaves.base import STATUS
    why, i, pos, status, _slot, row, call = failure
    algo = ex.algorithm
    algo.k = k
    t, h, inst = ex.t0 + k * ex.h, ex.step_size(k), instances[i]
    if why == CRASHED:
        raise crashed_error(inst, CALLS[call], t, h, status)
    if why in (1, 3):                        # as the prebound reader and writer raise
        inst.slave.note_status(status)
        from cosim.master.slaves.base import call_name
        raise inst.slave.call_error(call_name(inst.info, "SetReal" if why == 1 else "GetReal"),
                                    STATUS.get(status, status))
    if why == 4:                             # read again: the Python check names the output
        inst.read_outputs(t + h)
        raise AssertionError("the core saw a non-finite output that Python does not")
    overrides: dict = {}
    for j, (ti, ts) in enumerate(ex.event_slots):
        if row is not None and not math.isnan(row[j]):
            overrides.setdefault(ti, {})[ts] = float(row[j])
    st = inst.slave.step_status(status, t, h)      # raises on error and fatal
    if algo.kind == "jacobi":
        algo.jacobi_steps(t, h, pos, st)
        return
    try:
        algo.end_on_status(inst, st, t, h)
    except TerminationRequested as exc:
        algo.finish_after_termination(exc, i, algo.order[pos + 1:], t, h, overrides or None,
                                      set(algo.order[:pos]))
