"""One FMU driven alone by the core: many steps of given Real inputs in one C call.

For a joint's trim and identification (:class:`cosim.bus.jointdrive.JointDriver`): the caller
computes the inputs of every step, the core makes the same FMI calls the Python loop makes
(set, doStep, get) and stops at the first status other than OK/Warning or non-finite output;
the caller then raises what its own loop raises.
"""
from __future__ import annotations

import ctypes
import time

import numpy as np

from cosim.master.execution.core import library
from cosim.master.execution.cpu import count_loop_cpu
from .loop import inst_record

WHY = {1: "fmi2SetReal", 2: "fmi2DoStep", 3: "fmi2GetReal", 4: "non-finite"}


def drive_for(slave, in_refs, out_refs):
    """A :class:`Drive` of ``slave``, or None where the core cannot call it."""
    from cosim.master.clib import engine
    lib = library()
    if engine() == "python" or isinstance(lib, str) or slave.native_functions() is None:
        return None
    return Drive(lib, slave, list(in_refs), list(out_refs))


class Drive:
    """``run(inputs, times, dt)``: rows of outputs of the steps done, and why it stopped."""

    def __init__(self, lib, slave, in_refs, out_refs):
        self.lib = lib
        lib.core_drive.restype = ctypes.c_long
        self._keep: list = []
        self._inst = inst_record(slave, out_refs, in_refs, self._keep)
        self.n_in, self.n_out = len(in_refs), len(out_refs)

    def run(self, inputs: np.ndarray, times: np.ndarray, dt: float):
        """(outputs: done x n_out, steps done, why, status): why 0 all done, 1-3 the call that
        returned ``status`` at step ``done``, 4 a non-finite output in row ``done - 1``."""
        n = len(times)
        inputs = np.ascontiguousarray(inputs, dtype=np.float64).reshape(n, self.n_in)
        times = np.ascontiguousarray(times, dtype=np.float64)
        out = np.empty((n, max(1, self.n_out)))
        why, status = ctypes.c_int(0), ctypes.c_int(0)
        cpu0 = time.thread_time()
        done = self.lib.core_drive(ctypes.byref(self._inst), ctypes.c_long(n),
                                   ctypes.c_void_p(inputs.ctypes.data),
                                   ctypes.c_void_p(times.ctypes.data), ctypes.c_double(dt),
                                   ctypes.c_void_p(out.ctypes.data), ctypes.byref(why),
                                   ctypes.byref(status))
        count_loop_cpu(time.thread_time() - cpu0)
        return out[:done, :self.n_out], int(done), why.value, status.value
