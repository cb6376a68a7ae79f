"""The compiled stepping core (``core.c``) and its one Python binding.

The core steps systems whose FMUs are all instances in this process whose slaves give it
C functions (``native_functions()``: FMI 2.0 and 3.0 co-simulation, Model Exchange through
its C integration) with Real variables only (any such C FMU, ours or a supplier's): the
connection plan, the algorithm, the scenario events' values and the recorder's rows are in C;
Python sees it once per chunk of steps (recording, the CSV stream, progress, Ctrl-C).
Whatever the core cannot run keeps the Python loop (:mod:`cosim.master.execution.algorithm`):
per-call isolated FMUs, PythonFMU FMUs, Integer/Boolean/String connections or records,
observers that look at every step. Both give the same numbers to the last bit (tests/cosim/master/test_core.py).

The library is compiled on first use (:mod:`cosim.master.clib`); without a compiler the
Python loop runs and the run's notices say so.
"""
from __future__ import annotations

from pathlib import Path

from cosim.master.clib import compiled

SOURCE = Path(__file__).with_name("core.c")
MAX_INSTANCES = 64


def library():
    """The loaded core (a ctypes CDLL), or a str saying why there is none."""
    return compiled(SOURCE, "the stepping core", _bind)


def _bind(lib) -> None:
    import ctypes
    lib.core_format_rows.restype = ctypes.c_long
    lib.core_format_rows.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_long,
                                     ctypes.c_void_p, ctypes.c_long)
    lib.core_steps.restype = ctypes.c_long
    lib.core_steps.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p,
                               ctypes.POINTER(ctypes.c_long))


def format_rows(array) -> str | None:
    """The rows of a 2-D float array as CSV text, ``%.12g`` joined by commas (what
    ``numpy.savetxt(fmt="%.12g", delimiter=",")`` writes, 5-10x faster); None without the core."""
    data = format_rows_ascii(array)
    return None if data is None else data.decode("ascii")


def format_rows_ascii(array) -> bytes | None:
    """:func:`format_rows` as the ASCII bytes, for a binary file (no decode, no encode)."""
    import numpy as np
    lib = library()
    if isinstance(lib, str):
        return None
    a = np.ascontiguousarray(array, dtype=np.float64)
    rows, cols = a.shape
    cap = rows * cols * 32 + 1
    buf = np.empty(cap, dtype=np.uint8)        # not zeroed (create_string_buffer would be)
    n = lib.core_format_rows(a.ctypes.data, rows, cols, buf.ctypes.data, cap)
    return buf[:n].tobytes()
