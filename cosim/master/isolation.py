"""Running FMU jobs in fresh processes.

PythonFMU 0.7.0 FMUs (ours among them) can be instantiated only once per process,
and a process that used them may crash in the interpreter's final garbage
collection. So every job that instantiates FMUs again (several runs, a
comparison of designs) runs each case in its own spawned process, which sends
its result back and then leaves through :func:`cosim.master.pythonfmu.exit_process`.
"""
from __future__ import annotations

import multiprocessing
import os
import time
import traceback

from . import pythonfmu


def _child(conn, func, case):
    try:
        conn.send(("ok", func(case)))
    except BaseException as exc:           # reported to the parent, never raised here
        try:
            conn.send(("error", exc))
        except Exception:
            conn.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}\n"
                                             f"{traceback.format_exc()}")))
    finally:
        conn.close()
        pythonfmu.exit_process(0)


def run_cases(func, cases, jobs: int | None = None, progress=None, poll_s: float = 0.05) -> list:
    """``[func(case) for case in cases]``, each call in a new process; exceptions are returned.

    Parameters
    ----------
    func : callable
        A module-level function (picklable); its result must be picklable.
    cases : list
        Arguments, one per call.
    jobs : int
        Processes at once (default: the number of cores).
    progress : callable
        ``progress(done, total)`` after each finished case.
    """
    jobs = max(1, jobs or os.cpu_count() or 1)
    ctx = multiprocessing.get_context("spawn")
    results: list = [None] * len(cases)
    pending = list(enumerate(cases))
    running: dict = {}
    done = 0
    while pending or running:
        while pending and len(running) < jobs:
            i, case = pending.pop(0)
            parent, child = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_child, args=(child, func, case), daemon=True)
            proc.start()
            child.close()
            running[i] = (proc, parent)
        for i, (proc, conn) in list(running.items()):
            if conn.poll():
                try:
                    status, value = conn.recv()
                except EOFError:
                    status, value = "error", RuntimeError("worker ended without a result")
                results[i] = value
                proc.join()
            elif not proc.is_alive():
                results[i] = RuntimeError(f"worker died (exit code {proc.exitcode})")
            else:
                continue
            conn.close()
            del running[i]
            done += 1
            if progress:
                progress(done, len(cases))
        time.sleep(poll_s)
    return results
