"""The Python API's progress bar: a ``tqdm.auto`` bar (a widget in Jupyter, text on a
terminal) of simulated seconds, which follows the run wherever it steps — in this process
or in a supervised child — through one number in shared memory."""
from __future__ import annotations

import mmap
import struct
import threading


class SharedFraction:
    """A run's progress (0 to 1) in memory shared with the processes forked after it."""

    def __init__(self):
        self.buf = mmap.mmap(-1, 8)

    def report(self, fraction: float, elapsed_s: float = 0.0) -> None:
        """A :class:`cosim.master.ProgressObserver` report (in the run's process)."""
        struct.pack_into("d", self.buf, 0, fraction)

    def value(self) -> float:
        return struct.unpack_from("d", self.buf)[0]


class FollowingBar:
    """A ``tqdm.auto`` bar of ``total_s`` simulated seconds that follows ``shared`` from a
    thread of its own until :meth:`close` (then it shows where the run ended)."""

    def __init__(self, shared: SharedFraction, total_s: float, interval_s: float = 0.2):
        from tqdm.auto import tqdm
        self.shared, self.total = shared, round(total_s, 6)
        self.bar = tqdm(total=self.total, desc="co-simulation", unit=" s simulated")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._follow, args=(interval_s,), daemon=True)
        self._thread.start()

    def _follow(self, interval_s: float) -> None:
        while not self._stop.wait(interval_s):
            self._show()

    def _show(self) -> None:
        self.bar.n = round(self.shared.value() * self.total, 6)
        self.bar.refresh()

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self._show()
        self.bar.close()
