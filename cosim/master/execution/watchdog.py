"""Deadlines and signals for FMUs that run in this process.

An FMU function runs in the thread that calls it, and nothing can stop it from outside. So
a watched run goes in a thread of its own and the calling (main) thread watches it. ctypes
releases the GIL during every FMU call, so the main thread goes on running Python — signal
handlers included — while a call is stuck:

- the run's *beat* (:meth:`cosim.master.execution.execution.Execution.beat`) changes whenever a step
  ends or an FMU passes a phase (instantiation, initialization, termination); when it has
  not changed for ``timeout_s``, the run is abandoned with status ``failed`` and the stuck
  call named ("joint (kv.fmu): fmi2DoStep(t = 2 s, h = 0.001 s) did not return within 3 s
  (in process: the FMU was not stopped)");
- after a signal (Ctrl-C, SIGTERM) the run stops at the next step boundary as always; when
  no step ends within :data:`SIGNAL_GRACE_S`, it is abandoned with status ``interrupted``.

An abandoned run returns what was recorded up to the last completed step, so the caller
writes the trace and its sidecar as for any failed run. The stuck thread stays (the FMU can
be neither stopped nor freed): :func:`abandoned` tells the command line to end the process
hard once the outputs are written. Isolated FMUs (:mod:`cosim.master.slaves.isolated`) keep their own
per-call deadline, which kills their worker; the watchdog leaves them to it.
"""
from __future__ import annotations

import threading
import time

from cosim.master.slaves.base import slaves_of_thread
from .interrupt import request_stop, stop_requested

#: after a signal, how long a stuck step may go on before the run is abandoned
SIGNAL_GRACE_S = 0.5
_POLL_S = 0.05
_ABANDONED: list = []


def abandoned() -> list:
    """Descriptions of the calls this process left stuck (empty: none; exit normally)."""
    return list(_ABANDONED)


def watch(execution, timeout_s: float):
    """Run ``execution`` (its ``_run_steps``) in a thread; return its RunResult, or the
    abandoned one (see the module's text)."""
    box: dict = {}
    done = threading.Event()

    def target():
        try:
            box["result"] = execution._run_steps()
        except BaseException as exc:            # re-raised in the caller's thread
            box["error"] = exc
        finally:
            done.set()
    thread = threading.Thread(target=target, name="buscosim-run", daemon=True)
    thread.start()
    beat, since, signalled = execution.beat(), time.monotonic(), None
    while not _wait(done):
        if stop_requested() and signalled is None:
            signalled = time.monotonic()
        now, current = time.monotonic(), execution.beat()
        if current != beat:
            beat, since = current, now
            continue
        stuck = _stuck_call(execution, thread)
        if stuck is None:                       # not in an FMU call (or an isolated one)
            since = now
            continue
        if signalled is not None and now - max(signalled, since) >= SIGNAL_GRACE_S:
            return _abandon(execution, "interrupted", f"interrupted by the user while {stuck} "
                            f"did not return {_what_becomes_of_it()}")
        if now - since >= timeout_s:
            return _abandon(execution, "failed", _timeout_reason(stuck, timeout_s))
    if "error" in box:
        raise box["error"]
    return box["result"]


def _what_becomes_of_it() -> str:
    from cosim.master.arena import supervised
    return ("(the run's process ends with it)" if supervised()
            else "(in process: the FMU was not stopped)")


def _timeout_reason(stuck: str, timeout_s: float) -> str:
    from cosim.master.arena import supervised
    if supervised():          # the run's own process: it ends, and the FMU with it
        return (f"{stuck} did not return within {timeout_s:g} s (the FMU hangs; "
                "--step-timeout); the run's process ends with it")
    return (f"{stuck} did not return within {timeout_s:g} s (in process: the FMU was not "
            "stopped; --step-timeout; --isolate always can kill a hung FMU)")


def _wait(done: threading.Event) -> bool:
    """Wait a poll period; a KeyboardInterrupt here (a signal outside the step loop) asks the
    run to stop like the handler does during stepping."""
    try:
        return done.wait(_POLL_S)
    except KeyboardInterrupt:
        request_stop()
        return done.is_set()


def _abandon(execution, status: str, reason: str):
    result = execution.abandon()
    if result.status in ("ok", "terminated") and status == "failed" and \
            result.steps_done == execution.n:
        reason += "; every step had completed and is in the trace"
    result.status, result.reason = status, reason
    result.failed_at_s = execution.t0 + result.steps_done * execution.h
    _ABANDONED.append(reason)
    return result


def _stuck_call(execution, thread) -> str | None:
    """The FMU call the run's thread is in, named for a message; None if it is in none, or
    in an isolated FMU's (which has a deadline of its own). The compiled core knows its own
    call; otherwise each slave made in that thread says what it is calling
    (:meth:`cosim.master.slaves.contract.Slave.call_in_progress`)."""
    core = execution.core_in_use()
    text = core.stuck_call() if core is not None else None
    if text is not None:
        return text
    for slave in slaves_of_thread(thread.ident):
        text = slave.call_in_progress()
        if text is not None:
            return None if slave.deadline_enforced else text
    return None
