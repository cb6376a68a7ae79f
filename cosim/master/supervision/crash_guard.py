"""The crash guard of a run in the master's own process (``--isolate never``).

:func:`guarded` keeps the run's post-mortem state in a file-backed arena
(:mod:`cosim.master.arena`) and installs ``crash_guard.c``'s handler: at a fatal signal the
process becomes, by execve, the finisher command the caller gives (same process id, same
standard streams), which finds in the arena which FMU call crashed and the rows recorded
since the last write (:func:`crash_state`), and in the state file what it needs to finish
the pair. Without a C compiler the run goes unguarded and the caller says so.
"""
from __future__ import annotations

import ctypes
import os
import pickle
import tempfile
from contextlib import contextmanager
from pathlib import Path

from cosim.master.clib import compiled

SOURCE = Path(__file__).with_name("crash_guard.c")
#: where the finisher's command line gets the signal's number
SIGNAL_SLOT = "{signal}"


def library():
    return compiled(SOURCE, "the crash guard", _bind)


def _bind(lib) -> None:
    lib.guard_install.argtypes = (ctypes.c_int, ctypes.POINTER(ctypes.c_char_p), ctypes.c_int)
    lib.guard_install.restype = ctypes.c_int


def _paths(pid: int) -> tuple[Path, Path]:
    tmp = Path(tempfile.gettempdir())
    return tmp / f"buscosim_crash_{pid}.arena", tmp / f"buscosim_crash_{pid}.state"


def _remove_stale() -> None:
    """The files of guarded runs whose process was killed (SIGKILL: no finisher ran)."""
    from cosim.master.procstat import running
    for path in Path(tempfile.gettempdir()).glob("buscosim_crash_*.*"):
        pid = path.name.split("_")[2].split(".")[0]
        if pid.isdigit() and int(pid) != os.getpid() and not running(int(pid)):
            path.unlink(missing_ok=True)


@contextmanager
def guarded(names, state: dict, finisher: list[str]):
    """Run the body under the crash guard; yields None, or the reason it is not guarded.

    ``names``: the run's instance names (the arena's call record slots); ``state``: what the
    finisher needs (pickled, read back by :func:`crash_state`); ``finisher``: its command
    line, with :data:`SIGNAL_SLOT` where the signal's number goes and ``{state}`` for the
    state file's path."""
    from cosim.master.arena import new_arena, share, unshare
    lib = library()
    if isinstance(lib, str):
        yield lib
        return
    arena_path, state_path = _paths(os.getpid())
    try:
        kept = pickle.dumps(dict(state, arena=str(arena_path), names=list(names)))
    except Exception as exc:                  # e.g. an object of a plug-in that will not pickle
        yield f"the run's state cannot be kept for the finisher ({exc})"
        return
    _remove_stale()
    for p in (arena_path, state_path):
        p.unlink(missing_ok=True)             # a dead process of the same id left them
    arena = new_arena(arena_path)
    state_path.write_bytes(kept)
    argv = [a.replace("{state}", str(state_path)) for a in finisher]
    slot = argv.index(SIGNAL_SLOT)
    share(arena, names, supervised=False)
    c_argv = (ctypes.c_char_p * len(argv))(*[a.encode() for a in argv])
    installed = lib.guard_install(len(argv), c_argv, slot) == 0
    try:
        yield None if installed else "the crash guard could not be installed"
    finally:
        if installed:
            lib.guard_remove()
        unshare()              # the mapping stays while objects of the run point into it
        for p in (arena_path, state_path):
            p.unlink(missing_ok=True)


def crash_state(state_path) -> tuple[dict, object]:
    """(the state the guarded run left, its arena) for the finisher; both files removed."""
    from cosim.master.arena import open_arena
    state_path = Path(state_path)
    state = pickle.loads(state_path.read_bytes())
    arena = open_arena(state["arena"])
    for p in (state_path, Path(state["arena"])):
        p.unlink(missing_ok=True)
    return state, arena
