"""Test harness only (tests/conftest.py: ``blind_cluster``): a process that cannot see a folder.

Python imports ``sitecustomize`` at start-up from its path; the blind cluster's workers get
this folder on ``PYTHONPATH`` and ``BUSCOSIM_TEST_HIDDEN`` set to the driver's folder. Every
open and stat of a path under it then fails as if the file did not exist — as on a cluster
whose workers share no file system with the driver — so a task that reads the driver's
path instead of the FMU copy shipped to it fails.
"""
import builtins
import errno
import io
import os

_HIDDEN = os.environ.get("BUSCOSIM_TEST_HIDDEN")


def _hidden(path) -> bool:
    try:
        p = os.fspath(path)
    except TypeError:
        return False
    if isinstance(p, bytes):
        p = p.decode("utf-8", "replace")
    return os.path.abspath(p).startswith(os.path.abspath(_HIDDEN) + os.sep)


def _guard(fn):
    def guarded(path, *args, **kwargs):
        if not isinstance(path, int) and _hidden(path):
            raise FileNotFoundError(errno.ENOENT, "not on this worker (blind_cluster)",
                                    os.fspath(path))
        return fn(path, *args, **kwargs)
    return guarded


if _HIDDEN:
    io.open = builtins.open = _guard(io.open)
    os.open, os.stat, os.lstat = _guard(os.open), _guard(os.stat), _guard(os.lstat)
