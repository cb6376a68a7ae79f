"""What Linux's /proc says of a process: one reader for the master's clean-ups of what
ended runs left (partial trace pairs, extracted FMUs, a sweep's scratch folders); and the
one rule that ties a child's life to its parent's (:func:`die_with_parent`)."""
from __future__ import annotations

import os
from pathlib import Path

_OWN_START: dict = {}


def _fields(pid: int) -> list[str] | None:
    """``/proc/<pid>/stat`` after the command name (state first), None if the pid is gone.
    The name may hold spaces and parentheses: split after its last ')'."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()


def running(pid: int) -> bool:
    """Whether process ``pid`` still runs: a zombie (killed, not yet reaped by its parent)
    has ended and will never remove what it made."""
    fields = _fields(pid)
    return fields is not None and fields[0] != "Z"


def start_ticks(pid: int) -> str | None:
    """The process's start time in clock ticks since boot, None if it is gone; with the pid
    it names one process even after the pid is reused."""
    if pid == os.getpid():                # read once per process: /proc is slow (ms) when busy
        if _OWN_START.get("pid") != pid:  # (a forked child has a pid of its own)
            fields = _fields(pid)
            _OWN_START.update(pid=pid, ticks=fields[19] if fields else None)
        return _OWN_START["ticks"]
    fields = _fields(pid)
    return fields[19] if fields else None


def group_members(pgid: int) -> list[int]:
    """The processes of process group ``pgid`` (a point's process and what it started), read
    before the group is killed: their extractions are named after them."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _fields(int(entry.name))
            if fields is not None and len(fields) > 3 and fields[3] == str(pgid):
                out.append(int(entry.name))
    return out


def die_with_parent() -> None:
    """The calling process ends (SIGKILL) when its parent does, however the parent ends — a
    supervised run's child, a study's worker, an isolated point: a hung FMU in an orphan
    would otherwise run on (Linux ``prctl(PR_SET_PDEATHSIG)``; elsewhere nothing changes)."""
    import ctypes
    import signal
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
