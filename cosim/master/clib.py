"""Our C parts of the master, compiled on first use: one cached shared library per source.

The stepping core (``execution/core/core.c``) and the Model Exchange integrator
(``slaves/me_integrator.c``) are built with the system C compiler (``$CC``, else ``cc``) and
the flags of our FMUs into a cache folder keyed by the source's hash (``$BUSCOSIM_CACHE``,
else ``~/.cache/buscosim``); without a compiler the caller's Python path runs and its
notices say why (the str :func:`compiled` returns).
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

#: -ffp-contract=off: y * scale + offset is two roundings, as in Python (bit-equal results)
CFLAGS = ("-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off")
_LOADED: dict = {}
#: the engine of every run that leaves it at "auto": auto, core or python (benchmarks compare
#: the two loops on whole studies; a user who suspects the core sets python, which also keeps
#: Model Exchange FMUs on the Python integration)
ENGINE_ENV = "BUSCOSIM_ENGINE"


def engine(requested: str = "auto") -> str:
    """The engine to use: ``requested``, or for "auto" the environment's ``BUSCOSIM_ENGINE``."""
    if requested != "auto":
        return requested
    value = os.environ.get(ENGINE_ENV, "auto").strip().lower()
    return value if value in ("auto", "core", "python") else "auto"


def compiler() -> str | None:
    """The C compiler (``$CC``, else ``cc``) or None."""
    return shutil.which(os.environ.get("CC") or "cc")


def cache_dir() -> Path:
    root = os.environ.get("BUSCOSIM_CACHE") or Path.home() / ".cache" / "buscosim"
    return Path(root)


def compiled(source: Path, what: str, bind=None):
    """The loaded library of ``source`` (a ctypes CDLL), or a str saying why there is none
    (``what`` names it in that sentence, e.g. "the stepping core"). ``bind(lib)``, once at
    loading, declares its functions' types; a str it returns replaces the library (a
    library out of step with its binding)."""
    if source in _LOADED:
        return _LOADED[source]
    text = source.read_bytes()
    cc = compiler()
    if cc is None:
        _LOADED[source] = f"no C compiler ($CC or cc) to build {what}"
        return _LOADED[source]
    key = hashlib.sha256(text + " ".join(CFLAGS).encode() + cc.encode()).hexdigest()[:16]
    path = cache_dir() / f"buscosim_{source.stem}_{key}.so"
    try:
        if not path.is_file():
            _compile(cc, source, path)
        lib = ctypes.CDLL(str(path))
    except (OSError, subprocess.CalledProcessError) as exc:
        lib = f"{what} did not build ({exc})"
    if bind is not None and not isinstance(lib, str):
        lib = bind(lib) or lib
    _LOADED[source] = lib
    return lib


def _compile(cc: str, source: Path, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{source.stem}_", suffix=".so")
    os.close(fd)
    try:
        subprocess.run([cc, *CFLAGS, "-o", tmp, str(source), "-lm"], check=True,
                       capture_output=True, timeout=120)
        os.replace(tmp, path)             # atomic: parallel first uses agree
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
