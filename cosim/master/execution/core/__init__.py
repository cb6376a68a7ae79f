"""The compiled stepping core (``core.c``) and its one Python binding.

The core steps systems whose FMUs are all FMI 2.0 co-simulation instances in this process
with Real variables only (any such C FMU, ours or a supplier's): the connection plan, the
algorithm, the scenario events' values and the recorder's rows are in C; Python sees it once
per chunk of steps (recording, the CSV stream, progress, Ctrl-C). Whatever the core cannot
run keeps the Python loop (:mod:`cosim.master.execution.algorithm`): isolated FMUs, FMI 3.0, Model
Exchange, PythonFMU FMUs, Integer/Boolean/String connections or records, observers that look
at every step. Both give the same numbers to the last bit (tests/cosim/master/test_core.py).

The library is compiled on first use with the system C compiler (``$CC``, else ``cc``), the
flags of our FMUs, into a cache folder keyed by the source's hash
(``$BUSCOSIM_CACHE``, else ``~/.cache/buscosim``); without a compiler the Python loop runs
and the run's notices say so.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

SOURCE = Path(__file__).with_name("core.c")
#: the engine of every run that leaves it at "auto": auto, core or python (benchmarks compare
#: the two loops on whole studies; a user who suspects the core sets python)
ENGINE_ENV = "BUSCOSIM_ENGINE"
CFLAGS = ("-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off")
MAX_INSTANCES = 64
_LIB: dict = {}


def engine(requested: str = "auto") -> str:
    """The engine to use: ``requested``, or for "auto" the environment's ``BUSCOSIM_ENGINE``."""
    if requested != "auto":
        return requested
    value = os.environ.get(ENGINE_ENV, "auto").strip().lower()
    return value if value in ("auto", "core", "python") else "auto"


def compiler() -> str | None:
    """The C compiler (``$CC``, else ``cc``) or None."""
    return shutil.which(os.environ.get("CC") or "cc")


def _cache_dir() -> Path:
    root = os.environ.get("BUSCOSIM_CACHE") or Path.home() / ".cache" / "buscosim"
    return Path(root)


def library():
    """The loaded core (a ctypes CDLL), or a str saying why there is none."""
    if "lib" in _LIB:
        return _LIB["lib"]
    text = SOURCE.read_bytes()
    cc = compiler()
    if cc is None:
        _LIB["lib"] = "no C compiler ($CC or cc) to build the stepping core"
        return _LIB["lib"]
    key = hashlib.sha256(text + " ".join(CFLAGS).encode() + cc.encode()).hexdigest()[:16]
    path = _cache_dir() / f"buscosim_core_{key}.so"
    try:
        if not path.is_file():
            _compile(cc, path)
        lib = ctypes.CDLL(str(path))
    except (OSError, subprocess.CalledProcessError) as exc:
        _LIB["lib"] = f"the stepping core did not build ({exc})"
        return _LIB["lib"]
    lib.core_format_rows.restype = ctypes.c_long
    lib.core_format_rows.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_long,
                                     ctypes.c_void_p, ctypes.c_long)
    lib.core_steps.restype = ctypes.c_long
    lib.core_steps.argtypes = (ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p,
                               ctypes.POINTER(ctypes.c_long))
    _LIB["lib"] = lib
    return lib


def _compile(cc: str, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".core_", suffix=".so")
    os.close(fd)
    try:
        subprocess.run([cc, *CFLAGS, "-o", tmp, str(SOURCE), "-lm"], check=True,
                       capture_output=True, timeout=120)
        os.replace(tmp, path)             # atomic: parallel first uses agree
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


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
