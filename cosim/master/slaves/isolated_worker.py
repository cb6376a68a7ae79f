"""The worker process of a :class:`cosim.master.slaves.isolated.RemoteSlave`: one FMU instance.

Requests and answers (length-prefixed pickles) on two pipes of their own, whose file
descriptors the master passes as arguments; stdout stays the FMU's (it goes to the master's
stderr). Ctrl-C is left to the master, which ends the worker itself.
"""
from __future__ import annotations

import os
import signal
import sys

from cosim.master.model import pythonfmu_rules as pythonfmu
from cosim.master.errors import ConfigError, FmuFileError, UnsupportedFmuError
from .factory import make_slave
from .isolated import receive, send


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


def main() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if len(sys.argv) > 3:
        inp, out = os.fdopen(int(sys.argv[2]), "rb"), os.fdopen(int(sys.argv[3]), "wb")
        _die_with_parent(int(sys.argv[1]), inp.fileno())
    else:                                       # started by hand: stdin and stdout
        inp, out = sys.stdin.buffer, sys.stdout.buffer
    slave, sent = None, 0
    while True:
        try:
            op, args, pending = receive(inp.fileno())
        except EOFError:
            break
        if op == "exit":
            break
        try:
            if op == "instantiate":
                slave = make_slave(*args)
                value = None
            else:
                value = _handle(slave, op, args, pending)
            reply = ("ok", value)
        except (FmuFileError, UnsupportedFmuError) as exc:
            reply = ("fmu", str(exc))
        except ConfigError as exc:
            reply = ("config", str(exc))
        except Exception as exc:                # reported to the master, which decides
            reply = ("error", str(exc))
        log = slave.log if slave is not None else []
        new = log[sent:] if len(log) >= sent else log[-50:]     # only the new messages
        sent = len(log)
        send(out, (*reply, new[-50:], slave.health if slave is not None else "ok"))
    pythonfmu.exit_process(0)


if __name__ == "__main__":
    main()
