"""The post-mortem arena: memory a supervised run's process shares with its parent.

An anonymous shared mapping made before the fork (:mod:`cosim.master.supervision.supervisor`).
The child keeps there what its parent needs when it dies by a signal:

- the slaves' call records (which FMU call each instance is in: :mod:`.slaves.calls`);
- the stepping core's run record (the instance, call and step it is in);
- the rows the core has recorded in the chunk it is stepping, and how many;
- how the CSV being written makes its columns of those rows (:func:`publish_csv_plan`),

so that the parent names the call the run died in and finishes the trace to its last
completed step. Nothing of ours is imported here; a process without an arena allocates
the same objects in its own memory.
"""
from __future__ import annotations

import ctypes
import mmap

# The layout is this module's alone: the slaves, the core and the CSV stream write through
# the functions below, the supervision room reads through them.
_RECORDS_AT, _RECORD_BYTES, MAX_RECORDS = 64, 32, 256
_CORE_AT = _RECORDS_AT + MAX_RECORDS * _RECORD_BYTES       # the core's run record
_PLAN_AT = _CORE_AT + 4096                                 # the CSV's column plan
_MAX_PLAN = 1024
_ROWS_AT = _PLAN_AT + 16 + _MAX_PLAN * 16                  # the core's rows of a chunk
ARENA_BYTES = _ROWS_AT + 16 * 1024 * 1024                  # pages are used only if touched

_ARENA: dict = {"buf": None, "names": (), "claimed": set()}


def new_arena(path=None) -> mmap.mmap:
    """An anonymous mapping, shared with the processes forked after it is made; with
    ``path``, a mapping of that (new, sparse) file, which outlives the process image (the
    crash guard's finisher reads it after execve)."""
    if path is None:
        return mmap.mmap(-1, ARENA_BYTES)
    import os
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        os.ftruncate(fd, ARENA_BYTES)
        return mmap.mmap(fd, ARENA_BYTES)
    finally:
        os.close(fd)


def open_arena(path) -> mmap.mmap:
    """The file-backed arena at ``path`` that a crashed process left (read and write)."""
    with open(path, "r+b") as fh:
        return mmap.mmap(fh.fileno(), ARENA_BYTES)


def share(buf, names, supervised: bool = True) -> None:
    """From now on this process keeps its post-mortem state in ``buf``; ``names``: the
    instance names of the run (slot i of the call records: ``names[i]``); ``supervised``:
    a parent process waits for this one (False: the crash guard finishes the run)."""
    _ARENA.update(buf=buf, names=tuple(names), claimed=set(), supervised=supervised)


def unshare() -> None:
    """Back to keeping the post-mortem state in this process's own memory."""
    _ARENA.update(buf=None, names=(), claimed=set(), supervised=False)


def supervised() -> bool:
    """True in a supervised run's own process: its FMUs run in it, on the stepping core
    (the process is the isolation)."""
    return _ARENA["buf"] is not None and _ARENA.get("supervised", True)


def post_mortem() -> bool:
    """True when this process keeps its post-mortem state in an arena that outlives it
    (supervised, or under the crash guard): every recorded chunk goes to the file at once."""
    return _ARENA["buf"] is not None


def record_at(name: str):
    """(buffer, offset) of the call record of instance ``name``, or None."""
    buf, names = _ARENA["buf"], _ARENA["names"]
    if buf is None or name not in names or names.index(name) >= MAX_RECORDS:
        return None
    return buf, _RECORDS_AT + names.index(name) * _RECORD_BYTES


def call_slots(buf, n: int) -> list:
    """(buffer, offset) of the first ``n`` instances' call records in the arena ``buf`` (a
    dead child's: what :mod:`cosim.master.slaves.calls` reads back)."""
    return [(buf, _RECORDS_AT + i * _RECORD_BYTES) for i in range(min(n, MAX_RECORDS))]


def core_record(ctype):
    """The stepping core's run record (a ``ctype`` structure) in this process's arena, once;
    None without an arena (or claimed before)."""
    return _claim(ctype, _CORE_AT)


def core_record_left(buf, ctype):
    """A copy of the core's run record that a dead child left in the arena ``buf``."""
    return ctype.from_buffer_copy(buf, _CORE_AT)


def _claim(ctype, at: int, size: int | None = None):
    """``ctype`` placed at offset ``at`` of the arena, once per offset; else None."""
    buf = _ARENA["buf"]
    if buf is None or at in _ARENA["claimed"] or (size or ctypes.sizeof(ctype)) > \
            ARENA_BYTES - at:
        return None
    _ARENA["claimed"].add(at)
    return ctype.from_buffer(buf, at)


def core_rows(width: int):
    """(rows array of 4096 x ``width`` doubles, its count: a c_long) in the arena, or None."""
    import numpy as np
    count = _claim(ctypes.c_long, _ROWS_AT - 16)
    if count is None:
        return None
    if 4096 * width * 8 > ARENA_BYTES - _ROWS_AT:
        return None
    rows = np.frombuffer(_ARENA["buf"], dtype=np.float64, count=4096 * width,
                         offset=_ROWS_AT).reshape(4096, width)
    ctypes.c_long.from_buffer(_ARENA["buf"], _ROWS_AT - 8).value = width
    return rows, count


def publish_csv_plan(columns) -> None:
    """The CSV's columns as (source, scale) pairs: source -1 is the time t0 + k h, source j
    >= 1 is column j of the core's rows (k first), times scale."""
    buf = _ARENA["buf"]
    if buf is None or len(columns) > _MAX_PLAN:
        return
    ctypes.c_long.from_buffer(buf, _PLAN_AT).value = len(columns)
    for i, (src, scale) in enumerate(columns):
        ctypes.c_long.from_buffer(buf, _PLAN_AT + 16 + 16 * i).value = src
        ctypes.c_double.from_buffer(buf, _PLAN_AT + 24 + 16 * i).value = scale


def rows_left(buf):
    """(CSV plan, rows of the core's chunk in progress) a dead child left, or None."""
    import numpy as np
    n_plan = ctypes.c_long.from_buffer_copy(buf, _PLAN_AT).value
    count = ctypes.c_long.from_buffer_copy(buf, _ROWS_AT - 16).value
    width = ctypes.c_long.from_buffer_copy(buf, _ROWS_AT - 8).value
    if not n_plan or not count or not width:
        return None
    plan = [(ctypes.c_long.from_buffer_copy(buf, _PLAN_AT + 16 + 16 * i).value,
             ctypes.c_double.from_buffer_copy(buf, _PLAN_AT + 24 + 16 * i).value)
            for i in range(n_plan)]
    rows = np.frombuffer(buf, dtype=np.float64, count=count * width,
                         offset=_ROWS_AT).reshape(count, width).copy()
    return plan, rows
