"""Local workers of a study: processes forked from the study's own, warm.

A local Dask cluster started fresh interpreters that imported numpy, scipy, fmpy and the
master again and reached the first case 2.3 s after the study began (a six-FMU compare: 15 s
in all on 2 cores, its cases' step loops 9.3 s of CPU). A forked worker starts with
everything the study's process has loaded — modules, the stepping core, extracted FMUs — in
a few milliseconds. A cluster by address (``--scheduler``) still runs on Dask.

Contract (call order): ``ForkPool(fn, workers)``; :meth:`ForkPool.run` any number of times
(an optimizer's rounds share the workers), each a generator of ``(item, outcome)`` in the
order the items finish; :meth:`ForkPool.close` (or the end of a ``with`` block) ends the workers.
``outcome`` is ``("ok", value)``, ``("error", text)`` for an exception of ``fn`` (its type
and message), or ``("died", text)`` when the worker's process ended during the item (an
FMU that crashed it): the worker is replaced and the other items go on.
"""
from __future__ import annotations

import multiprocessing
import signal
from collections import deque
from multiprocessing.connection import wait


class ForkPool:
    """``workers`` forked processes that run ``fn(item)`` for the items of :meth:`run`
    (``fn`` reaches them by the fork: a closure is fine; each item is pickled)."""

    def __init__(self, fn, workers: int):
        self.fn, self.size = fn, max(1, int(workers))
        self._idle: list = []               # (process, connection) waiting for an item
        self._ends: list = []               # this process's end of every worker's pipe
        self._context = multiprocessing.get_context("fork")

    def __enter__(self) -> "ForkPool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self, items):
        """``fn(item)`` of each item on the workers: yields ``(item, outcome)`` as each
        finishes; a generator closed early, or an exception here (Ctrl-C), kills the busy
        workers."""
        todo, busy = deque(items), {}       # connection -> (process, item)
        try:
            while todo or busy:
                self._dispatch(todo, busy)
                done = list(self._finished(busy))
                # the freed workers get their next items before the caller handles the
                # finished ones (writing a record, the progress): they do not wait for it
                self._dispatch(todo, busy)
                yield from done
        except BaseException:
            for proc, _ in busy.values():
                _kill(proc)
            busy.clear()
            raise
        finally:
            for conn, (proc, _) in list(busy.items()):      # closed early: not reusable
                _kill(proc)

    def _dispatch(self, todo: deque, busy: dict) -> None:
        while todo and len(busy) < self.size:
            proc, conn = self._idle.pop() if self._idle else self._start()
            item = todo.popleft()
            conn.send(item)
            busy[conn] = (proc, item)

    def _finished(self, busy: dict):
        """Wait for one or more busy workers to answer or die; yield what they did."""
        sentinels = {proc.sentinel: conn for conn, (proc, _) in busy.items()}
        for ready in wait(list(busy) + list(sentinels)):
            conn = sentinels.get(ready, ready)
            if conn not in busy:
                continue                      # answered and died in one wait: seen once
            proc, item = busy.pop(conn)
            try:
                outcome = conn.recv()
                self._idle.append((proc, conn))
            except (EOFError, OSError):       # the process ended during the item
                _kill(proc)
                outcome = ("died", _death(proc.exitcode))
                conn.close()
            yield item, outcome

    def _start(self):
        mine, theirs = self._context.Pipe()
        self._ends = [c for c in self._ends if not c.closed] + [mine]
        # the new worker closes every end of ours it inherits: a worker's pipe must close
        # when this process closes it (or ends), not stay open in its siblings
        proc = self._context.Process(target=_serve, args=(theirs, list(self._ends), self.fn),
                                     name="buscosim worker", daemon=True)
        proc.start()
        theirs.close()
        return proc, mine

    def close(self) -> None:
        """End the idle workers (each ends after its pipe closes) and wait for them."""
        idle, self._idle = self._idle, []
        for _, conn in idle:
            conn.close()
        for proc, _ in idle:
            proc.join(timeout=5)
            _kill(proc)


def ignore_study_signals() -> None:
    """In a child forked by a study (a worker, a figure's process): SIGINT and SIGTERM are
    ignored. Ctrl-C, or a TERM sent to the study's process group (``timeout``, a job
    scheduler), reaches every process of the group: it is the study's to handle, which ends
    its children (SIGKILL). The command line's own handler, inherited, would raise
    KeyboardInterrupt in the child and print its traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _serve(conn, parents_ends, fn) -> None:
    """A worker: items from ``conn`` until it closes; never Ctrl-C nor TERM (the study ends
    it, see :func:`ignore_study_signals`), and ended by the kernel when the study's process
    ends."""
    ignore_study_signals()
    from ..master import adopt_inherited_extractions, die_with_parent, exit_process
    for end in parents_ends:
        end.close()
    die_with_parent()
    adopt_inherited_extractions()           # the study's extractions stay the study's
    keep_freed_memory()
    while True:
        try:
            item = conn.recv()
        except (EOFError, OSError):
            break
        try:
            outcome = ("ok", fn(item))
        except Exception as exc:            # the item's failure, said with its type
            outcome = ("error", f"{type(exc).__name__}: {exc}")
        conn.send(outcome)
    conn.close()
    exit_process(0, hard=True)              # nothing of the study's process runs at exit


#: a freed block up to this size stays in the worker's heap for the next case [bytes]
KEEP_FREED_BYTES = 256 << 20


def keep_freed_memory() -> None:
    """Let glibc's malloc keep freed memory in the heap for the next case (where it is glibc's).

    A case's recording and analysis arrays (a 30 s gust case at 1 ms: 26 columns, 6 MB) are
    each mapped fresh from the kernel and unmapped when freed; the next case's first touch
    of every page is a page fault: 0.7 s of a six-FMU compare's 1.8 s of system time. With
    the thresholds raised the pages are reused. The worker's peak memory is unchanged; what
    it keeps after a case is at most its peak. Elsewhere (another C library) nothing changes.
    """
    import ctypes
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return
    m_trim_threshold, m_mmap_threshold = -1, -3          # glibc's malloc.h
    mallopt(m_mmap_threshold, ctypes.c_int(KEEP_FREED_BYTES))
    mallopt(m_trim_threshold, ctypes.c_int(2 * KEEP_FREED_BYTES))


def _death(exitcode) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"the worker process died ({name}): an FMU crashed it"
    return f"the worker process ended with exit code {exitcode} during the case"


def _kill(proc) -> None:
    """End a worker (if it has not) and remove what it extracted (its FMUs' folders are
    named after it; it cannot remove them when killed, nor at its hard exit)."""
    from ..master import remove_extractions
    if proc.is_alive():
        proc.kill()
    proc.join()
    remove_extractions(proc.pid)
