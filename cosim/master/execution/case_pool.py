"""Running FMU jobs in parallel processes, in a fresh process per case where an FMU needs it.

FMUs that may be instantiated only once per process (``canBeInstantiatedOnlyOncePerProcess``,
or PythonFMU 0.7.0 FMUs, whose processes may also crash in the final garbage collection)
need a fresh process per case: it sends its result back and then leaves through
:func:`cosim.master.model.pythonfmu_rules.exit_process`. Other FMUs (our native ones, most
compiled FMUs) run in a pool of worker processes reused across cases, or in this
process when one job runs at a time.
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import time
import traceback

from cosim.master.model import pythonfmu_rules as pythonfmu
from cosim.master.model.info import load_model_info


def needs_fresh_process(fmu_paths) -> bool:
    """True if any of the FMUs may be instantiated only once per process."""
    return any(load_model_info(p).once_per_process for p in fmu_paths)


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


def _run_pooled(func, cases, jobs: int, progress) -> list:
    results: list = [None] * len(cases)
    if jobs == 1 or len(cases) <= 1:
        for i, case in enumerate(cases):
            try:
                results[i] = func(case)
            except Exception as exc:           # reported like a worker's failure
                results[i] = exc
            if progress:
                progress(i + 1, len(cases))
        return results
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(min(jobs, len(cases)), mp_context=ctx) as pool:
        futures = {pool.submit(func, case): i for i, case in enumerate(cases)}
        for done, fut in enumerate(concurrent.futures.as_completed(futures), 1):
            try:
                results[futures[fut]] = fut.result()
            except Exception as exc:
                results[futures[fut]] = exc
            if progress:
                progress(done, len(cases))
    return results


def run_cases(func, cases, jobs: int | None = None, progress=None, poll_s: float = 0.05,
              fresh: bool = True) -> list:
    """``[func(case) for case in cases]`` on ``jobs`` processes; exceptions are returned.

    With ``fresh`` every call runs in a new process (FMUs that allow one instance
    per process, see :func:`needs_fresh_process`); otherwise in a pool of reused
    workers, or in this process for ``jobs`` = 1.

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
    if not fresh:
        return _run_pooled(func, cases, jobs, progress)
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
