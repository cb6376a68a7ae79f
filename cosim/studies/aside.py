"""A study's figures drawn beside its other outputs: each in a process forked for it.

Drawing a PNG is matplotlib's work in one thread (a six-FMU compare's four figures: 2.4 s of
its 3.6 s of reporting, after the cases); forked, they are drawn on every core while this
process writes the report. The forks inherit the loaded matplotlib; each draws its figure
and ends (``os._exit``: nothing of the study's process runs at its exit).

Contract: ``with Aside() as aside: aside.draw(fn, what)`` … — each ``fn()`` runs in a child
at once; leaving the block waits for all of them and raises
:class:`~cosim.master.OutputError` naming each figure that failed and why (leaving it by an
exception, Ctrl-C too, ends them instead).
"""
from __future__ import annotations

import os


class Aside:
    """The figures being drawn in forked children (see the module)."""

    def __init__(self):
        import multiprocessing
        self._context = multiprocessing.get_context("fork")
        self._started: list = []            # (what, process, connection)

    def __enter__(self) -> "Aside":
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401  (loaded once here, not in every child)
        return self

    def draw(self, fn, what: str) -> None:
        """``fn()`` (it writes a figure: ``what`` names it) in a child, now."""
        mine, theirs = self._context.Pipe(duplex=False)
        proc = self._context.Process(target=_child, args=(fn, theirs), name=f"draw {what}",
                                     daemon=True)
        proc.start()
        theirs.close()
        self._started.append((what, proc, mine))

    def __exit__(self, kind, exc, tb) -> None:
        failed = []
        for what, proc, conn in self._started:
            if kind is not None:            # the study failed or was interrupted: no wait
                proc.kill()
            try:
                why = conn.recv() if kind is None else None
            except EOFError:
                why = None
            proc.join()
            conn.close()
            if kind is None and (why or proc.exitcode):
                failed.append(f"{what}: {why or f'its process ended with {proc.exitcode}'}")
        if failed:
            from ..master import OutputError
            raise OutputError("cannot draw " + "; ".join(failed))


def _child(fn, conn) -> None:
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is the study's: it ends us
    why = ""
    try:
        fn()
    except Exception as exc:                # said by the parent, with the figure's name
        why = f"{type(exc).__name__}: {exc}"
    try:
        conn.send(why)
    finally:
        os._exit(0)
