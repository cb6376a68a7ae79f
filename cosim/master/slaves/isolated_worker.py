"""The worker process of a :class:`cosim.master.slaves.isolated.IsolatedSlave`: one FMU instance.

Requests and answers (length-prefixed pickles) on two pipes of their own, whose file
descriptors the master passes as arguments, and with a shared-memory channel (a fourth
argument, :mod:`.channel`) the steps there; stdout stays the FMU's (it goes to the master's
stderr). Ctrl-C is left to the master, which ends the worker itself.
"""
from __future__ import annotations

import os
import signal
import sys

from cosim.master.model import pythonfmu_rules as pythonfmu
from cosim.master.errors import ConfigError, FmuFileError, UnsupportedFmuError
from .factory import make_slave
from .transport import receive, send


_HOT: dict = {}


def _handle(slave, op, args, pending):
    if pending:
        vrs = tuple(pending)
        if vrs not in _HOT:
            _HOT[vrs] = slave.real_writer(vrs)
        _HOT[vrs]([pending[v] for v in vrs])
    if op == "step":
        t, h, reader = args
        if "step" not in _HOT:
            _HOT["step"] = slave.stepper()
        if reader not in _HOT:
            _HOT[reader] = slave.real_reader(reader)
        status = _HOT["step"](t, h)
        return status, (_HOT[reader]() if reader and status == "ok" else None)
    return _requests(slave)[op](*args)


def _requests(slave) -> dict:
    """The requests a worker answers besides "step": the slave's own calls by name."""
    return {"setup": slave.setup, "enter_initialization": slave.enter_initialization,
            "exit_initialization": slave.exit_initialization,
            "last_successful_time": slave.last_successful_time, "stats": slave.stats,
            "close": slave.close, "get_real": slave.get_real, "set_real": slave.set_real,
            "get_integer": slave.get_integer, "set_integer": slave.set_integer,
            "get_boolean": slave.get_boolean, "set_boolean": slave.set_boolean,
            "get_string": slave.get_string, "set_string": slave.set_string,
            "get_binary": slave.get_binary, "set_binary": slave.set_binary}


def _die_with_parent(parent: int, requests: int) -> None:
    """End this worker, its extracted FMU removed, as soon as the master is gone (also when
    it was killed with SIGKILL, and while the FMU is stuck in a call: ctypes releases the GIL,
    so this thread runs). The master's end closes the request pipe: a hang-up on it."""
    import select
    import threading

    from cosim.master.model.archive import remove_extractions

    def watch():
        poller = select.poll()
        poller.register(requests, select.POLLHUP)
        while True:
            for _, event in poller.poll(500):
                if event & (select.POLLHUP | select.POLLERR | select.POLLNVAL):
                    break
            else:
                if os.getppid() == parent:
                    continue
            remove_extractions()
            pythonfmu.exit_process(1, hard=True)
    threading.Thread(target=watch, name="die-with-master", daemon=True).start()


class _Replies:
    """What the master has been told: how much of the FMU log, which health."""

    def __init__(self):
        self.sent, self.health = 0, "ok"

    def full(self, slave, reply) -> tuple:
        """``reply`` with the new log entries and the health (the pipe protocol's reply)."""
        log = slave.log if slave is not None else []
        new = log[self.sent:] if len(log) >= self.sent else log[-50:]   # only the new ones
        self.sent = len(log)
        self.health = slave.health if slave is not None else "ok"
        return (*reply, new[-50:], self.health)

    def plain(self, slave) -> bool:
        """Nothing new to tell besides the outputs (no log lines, the same health)."""
        return len(slave.log) == self.sent and slave.health == self.health


def _answer(slave, op, args, pending):
    """(slave, reply) of one request: ("ok", value) or the kind of error and its text."""
    try:
        if op == "instantiate":
            return make_slave(*args), ("ok", None)
        return slave, ("ok", _handle(slave, op, args, pending))
    except (FmuFileError, UnsupportedFmuError) as exc:
        return slave, ("fmu", str(exc))
    except ConfigError as exc:
        return slave, ("config", str(exc))
    except Exception as exc:                    # reported to the master, which decides
        return slave, ("error", str(exc))


_DONE = object()                  # the master said "exit" or closed the request pipe


def _pipe_request(inp, out, slave, told):
    """Answer the next request on the pipe: the slave afterwards, or _DONE."""
    try:
        op, args, pending = receive(inp.fileno())
    except EOFError:
        return _DONE
    if op == "exit":
        return _DONE
    slave, reply = _answer(slave, op, args, pending)
    send(out, told.full(slave, reply))
    return slave


def _pipe_loop(inp, out) -> None:
    slave, told = None, _Replies()
    while slave is not _DONE:
        slave = _pipe_request(inp, out, slave, told)


def _channel_loop(inp, out, fd: int) -> None:
    """Requests rung through the shared-memory channel: a step there, the rest on the pipe
    (see :mod:`.channel`)."""
    from .channel import OP_STEP, REPLY_ON_PIPE, REPLY_OUTPUTS, WORKER_SLICE_S, \
        WORKER_SPIN_S, library, open_channel
    lib = library()
    _buf, ch, (request, reply_word) = open_channel(fd)
    slave, told, seen, reader = None, _Replies(), 0, ((), None)   # 0: a fresh channel
    while True:
        while lib.ch_wait(request, seen, WORKER_SPIN_S, WORKER_SLICE_S):
            pass
        seen = ch.request
        if ch.op != OP_STEP:
            slave = _pipe_request(inp, out, slave, told)
            if slave is _DONE:
                break
            continue
        n_in, n_out = ch.n_in, ch.n_out
        if reader[1] != n_out or reader[0] != tuple(ch.out_vr[:n_out]):
            reader = (tuple(ch.out_vr[:n_out]), n_out)
        pending = dict(zip(ch.in_vr[:n_in], ch.in_value[:n_in]))
        slave, reply = _answer(slave, "step", (ch.t, ch.h, reader[0]), pending)
        if reply[0] == "ok" and reply[1][0] == "ok" and told.plain(slave):
            outputs = reply[1][1]
            if n_out:
                ch.out_value[:n_out] = outputs
            ch.result = REPLY_OUTPUTS
        else:
            send(out, told.full(slave, reply))
            ch.result = REPLY_ON_PIPE
        lib.ch_ring(reply_word)


def _confine() -> None:
    """Enter the sandbox the master made for this worker, before any thread or FMU."""
    from .isolated import WORKER_SANDBOX_ENV
    text = os.environ.pop(WORKER_SANDBOX_ENV, None)
    if text:
        import importlib
        from cosim.master.sandbox import Confinement
        # fmpy's import runs ldconfig and gcc (ctypes.util.find_library), which the sandbox
        # would refuse and name: here, before (its modules import later, reading only)
        importlib.import_module("fmpy")
        Confinement.in_spawned(text).enter()


def main() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _confine()
    if len(sys.argv) > 3:
        inp, out = os.fdopen(int(sys.argv[2]), "rb"), os.fdopen(int(sys.argv[3]), "wb")
        _die_with_parent(int(sys.argv[1]), inp.fileno())
    else:                                       # started by hand: stdin and stdout
        inp, out = sys.stdin.buffer, sys.stdout.buffer
    if len(sys.argv) > 4:
        _channel_loop(inp, out, int(sys.argv[4]))
    else:
        _pipe_loop(inp, out)
    pythonfmu.exit_process(0)


if __name__ == "__main__":
    main()
