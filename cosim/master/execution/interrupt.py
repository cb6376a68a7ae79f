"""A request to stop, from a signal handler (Ctrl-C, SIGTERM): process-wide state behind
functions. A run that is stepping ends at its next step boundary, never inside an FMU call
(a PythonFMU FMU would turn a KeyboardInterrupt raised inside its doStep into fmi2Fatal);
with no run stepping, the handler may raise at once."""
from __future__ import annotations

import contextlib

#: "requested": a stop was asked for; "running": how many runs are stepping now (read and
#: changed only through the functions below)
_STATE = {"requested": False, "running": 0}


def request_stop() -> bool:
    """Ask the runs of this process to stop; True if one is stepping (it stops itself at its
    next step boundary), False if none is (the caller may interrupt at once)."""
    _STATE["requested"] = True
    return _STATE["running"] > 0


def stop_requested() -> bool:
    return _STATE["requested"]


def clear_stop_request() -> None:
    """Forget an earlier request (a new command in a process that ran one before)."""
    _STATE["requested"] = False


def stepping_started() -> None:
    """A run of this process begins to step (a request then waits for its step boundary)."""
    _STATE["running"] += 1


def stepping_ended() -> None:
    """A run of this process has stopped stepping."""
    _STATE["running"] = max(0, _STATE["running"] - 1)


@contextlib.contextmanager
def stop_waits():
    """A block in which a stop request is only noted, as while a run steps: a run started in
    it stops at its first step boundary, and the block's own work — a finished run's
    verdict, its trace and sidecar — is done whole before the command ends (exit 130). A
    signal between a run's end and its files' writing had raised at once and left the run's
    partial pair behind."""
    stepping_started()
    try:
        yield
    finally:
        stepping_ended()
