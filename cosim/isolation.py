"""Running FMU jobs in fresh processes.

PythonFMU 0.7.0 FMUs (ours among them) can be instantiated only once per process,
so every job that instantiates FMUs again (several runs, a comparison of designs)
runs each case in its own spawned process; ``jobs`` cases run at once.
"""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed


def run_cases(func, cases, jobs: int | None = None, progress=None) -> list:
    """``[func(case) for case in cases]``, each call in a new process; exceptions are returned.

    Parameters
    ----------
    func : callable
        A module-level function (picklable).
    cases : list
        Arguments, one per call.
    jobs : int
        Parallel processes (default: the number of cores).
    progress : callable
        ``progress(done, total)`` after each finished case.
    """
    jobs = max(1, jobs or os.cpu_count() or 1)
    ctx = multiprocessing.get_context("spawn")
    results: list = [None] * len(cases)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, max_tasks_per_child=1) as pool:
        futures = {pool.submit(func, case): i for i, case in enumerate(cases)}
        for n, fut in enumerate(as_completed(futures), 1):
            i = futures[fut]
            try:
                results[i] = fut.result()
            except Exception as exc:      # one failing case does not stop the others
                results[i] = exc
            if progress:
                progress(n, len(cases))
    return results
