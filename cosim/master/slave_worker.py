"""The worker process of a :class:`cosim.master.remote.RemoteSlave`: one FMU instance.

Requests on stdin, answers on stdout (length-prefixed pickles); Ctrl-C is left to the
master, which ends the worker itself.
"""
from __future__ import annotations

import signal
import sys

from . import pythonfmu
from .errors import ConfigError
from .fmu import Slave
from .remote import receive, send


def _handle(slave, op, args, pending):
    if pending:
        vrs = list(pending)
        slave.set_real(vrs, [pending[v] for v in vrs])
    if op == "step":
        t, h, reader = args
        status = slave.stepper()(t, h)
        return status, (slave.get_real(reader) if reader and status == "ok" else None)
    if op == "terminated":
        return slave.terminated()
    if op == "last_successful_time":
        return slave.last_successful_time()
    return getattr(slave, op)(*args)


def main() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    slave = None
    while True:
        try:
            op, args, pending = receive(inp.fileno())
        except EOFError:
            break
        if op == "exit":
            break
        try:
            if op == "instantiate":
                slave = Slave(*args)
                value = None
            else:
                value = _handle(slave, op, args, pending)
            reply = ("ok", value)
        except ConfigError as exc:
            reply = ("config", str(exc))
        except Exception as exc:                # reported to the master, which decides
            reply = ("error", str(exc))
        log = list(slave.log) if slave is not None else []
        send(out, (*reply, log[-50:], slave.health if slave is not None else "ok"))
    pythonfmu.exit_process(0)


if __name__ == "__main__":
    main()
