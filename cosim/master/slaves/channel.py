"""The shared-memory channel of a per-call isolated FMU (``--isolate always``): one step in
one hand-off each way, no pickles.

The master maps a memfd of :data:`CHANNEL_BYTES` and passes it to the worker. A **step**
puts t, h, the inputs written since the last call (value references and values) and the
reader's value references in the channel, bumps the request word and waits for the reply
word (``channel.c``: a short spin, then a futex in slices); the worker calls the FMU and
puts the outputs there. Everything else — the other requests, and a step whose reply is not
a plain "ok" with outputs (a status other than ok, a failure, new FMU log lines, a changed
health) — keeps the pickled pipes, only rung through the channel (op ``PIPE``), so every
message and rule of the pipe protocol stays as it is.
"""
from __future__ import annotations

import ctypes
import mmap
from ctypes import c_double, c_int32, c_uint32
from pathlib import Path

from cosim.master.clib import compiled

SOURCE = Path(__file__).with_name("channel.c")
MAX_VALUES = 1024
OP_STEP, OP_PIPE = 1, 2
REPLY_OUTPUTS, REPLY_ON_PIPE = 0, 1
#: how long each side spins before it sleeps: the master for the reply (a step of the FMU),
#: the worker for the next request (the other FMUs' steps come between) — short, since a
#: spinning process takes a core from the one that works on a busy machine; the futex
#: sleeps in slices, between which the master drains what the FMU prints (a full pipe would
#: block the worker) and checks its deadline and the worker's life
SPIN_S, WORKER_SPIN_S, SLICE_S, WORKER_SLICE_S = 200e-6, 20e-6, 1e-3, 0.05


class Channel(ctypes.Structure):
    _fields_ = [("request", c_int32), ("reply", c_int32), ("op", c_int32),
                ("result", c_int32), ("t", c_double), ("h", c_double), ("n_in", c_int32),
                ("n_out", c_int32), ("in_vr", c_uint32 * MAX_VALUES),
                ("in_value", c_double * MAX_VALUES), ("out_vr", c_uint32 * MAX_VALUES),
                ("out_value", c_double * MAX_VALUES)]


CHANNEL_BYTES = mmap.PAGESIZE * (ctypes.sizeof(Channel) // mmap.PAGESIZE + 1)


def library():
    return compiled(SOURCE, "the isolation channel", _bind)


def _bind(lib) -> None:
    p = ctypes.c_void_p
    lib.ch_ring.argtypes = (p,)
    lib.ch_ring.restype = None
    lib.ch_wait.argtypes = (p, c_int32, c_double, c_double)
    lib.ch_wait.restype = ctypes.c_int


def open_channel(fd: int):
    """(the mapping, its Channel, the addresses of its request and reply words) of ``fd``."""
    buf = mmap.mmap(fd, CHANNEL_BYTES)
    ch = Channel.from_buffer(buf)
    return buf, ch, (ctypes.addressof(ch) + Channel.request.offset,
                     ctypes.addressof(ch) + Channel.reply.offset)
