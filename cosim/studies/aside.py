"""A study's figures drawn beside its other outputs: each in a process forked for it.

Drawing a PNG is matplotlib's work in one thread (a six-FMU compare's four figures: 2.4 s of
its 3.6 s of reporting, after the cases); forked, they are drawn on every core while this
process writes the report. The forks inherit the loaded matplotlib; each draws its figure
and ends hard (nothing of the study's process runs at its exit).

Contract: ``with Aside() as aside: aside.draw(fn, what)`` … — each ``fn()`` runs in a child
at once (``aside.compute(fn, what)`` too: its picklable value is ``aside.result(what)``,
which waits for that one); leaving the block waits for all of them and raises
:class:`~cosim.master.OutputError` naming each figure that failed and why (leaving it by an
exception, Ctrl-C too, ends them instead).
"""
from __future__ import annotations

import os
import threading

_LOADING: list = []          # the thread of load_soon, once started in this process


def load_soon(*modules: str) -> None:
    """Import matplotlib (Agg) and ``modules`` in a thread of this process, once.

    For a study whose cases run in its worker processes: this process waits for them, so
    its report (figures, markdown) starts with the imports done (0.4-1 s of matplotlib's)
    instead of making them after the last case. A fork of this process waits for the thread
    first (:func:`loaded`), so that no child inherits an import half done."""
    if _LOADING:
        return
    thread = threading.Thread(target=_load, args=(modules,), name="buscosim loading",
                              daemon=True)
    _LOADING.append(thread)
    thread.start()


def _load(modules) -> None:
    import importlib
    try:
        import matplotlib
        matplotlib.use("Agg")
        for name in ("matplotlib.pyplot", *modules):
            importlib.import_module(name)
    except Exception:           # the report imports them again, and says what is wrong
        pass


def loaded() -> None:
    """Wait until :func:`load_soon`'s imports are done (before a fork, or the report's own
    imports: two threads importing at once could wait on each other)."""
    for thread in _LOADING:
        if thread is not threading.current_thread():
            thread.join()


def load_at_first(progress, *modules: str):
    """``progress`` of a study's cases that calls :func:`load_soon` when the first case is
    done (its workers are forked by then)."""
    def first(*args):
        load_soon(*modules)
        if progress:
            progress(*args)
    return first


os.register_at_fork(before=loaded)


class Aside:
    """The figures being drawn in forked children (see the module)."""

    def __init__(self):
        import multiprocessing
        self._context = multiprocessing.get_context("fork")
        self._started: list = []            # (what, process, connection)
        self.results: dict = {}             # what -> the value of a child that ended

    def __enter__(self) -> "Aside":
        return self

    def draw(self, fn, what: str) -> None:
        """``fn()`` (it writes a figure: ``what`` names it) in a child, now."""
        loaded()
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401  (loaded once here, not in every child)
        self.compute(fn, what)

    def compute(self, fn, what: str) -> None:
        """``fn()`` in a child, now; its value from :meth:`result`."""
        mine, theirs = self._context.Pipe(duplex=False)
        proc = self._context.Process(target=_child, args=(fn, theirs), name=f"draw {what}",
                                     daemon=True)
        proc.start()
        theirs.close()
        self._started.append((what, proc, mine))

    def result(self, what: str):
        """The value of the child ``what`` (waited for now); OutputError if it failed."""
        entry = next(e for e in self._started if e[0] == what)
        self._started.remove(entry)
        problem = self._finish(entry, True)
        if problem:
            from ..master import OutputError
            raise OutputError(f"cannot make {problem}")
        return self.results.pop(what)

    def __exit__(self, kind, exc, tb) -> None:
        started, self._started = self._started, []
        failed = [p for p in (self._finish(e, kind is None) for e in started) if p]
        if failed:
            from ..master import OutputError
            raise OutputError("cannot draw " + "; ".join(failed))

    def _finish(self, entry, wait: bool) -> str:
        """Wait for (or, ``wait`` False, end) one child: '' or what failed and why."""
        what, proc, conn = entry
        if not wait:                        # the study failed or was interrupted
            proc.kill()
        try:
            why, value = conn.recv() if wait else (None, None)
        except EOFError:
            why, value = None, None
        proc.join()
        conn.close()
        if wait and (why or proc.exitcode):
            return f"{what}: {why or f'its process ended with {proc.exitcode}'}"
        if wait:
            self.results[what] = value
        return ""


def _child(fn, conn) -> None:
    from ..master import adopt_inherited_extractions, exit_process
    from .forkpool import ignore_study_signals
    ignore_study_signals()                 # Ctrl-C and TERM are the study's: it ends us
    adopt_inherited_extractions()          # the study's extracted FMUs stay the study's
    why, value = "", None
    try:
        value = fn()
    except Exception as exc:                # said by the parent, with the figure's name
        why = f"{type(exc).__name__}: {exc}"
    try:
        conn.send((why, value))
    finally:
        exit_process(0, hard=True)
