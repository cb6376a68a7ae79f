"""Observers: the contract of an extra observer, a time-series recorder into preallocated
numpy buffers, and progress reports."""
from __future__ import annotations

import time
import weakref
from array import array as _array
from collections.abc import Mapping

import numpy as np

from cosim.master.errors import OutputError

_monotonic = time.monotonic


class Columns(Mapping):
    """The recorded columns, read from the spool file on demand (label -> numpy array).

    ``derived`` adds columns computed from recorded ones: label -> (source label, scale).
    """

    def __init__(self, rec, derived=None):
        self._rec, self._derived = rec, dict(derived or {})
        self._labels = ["time_s"] + list(rec.labels) + [k for k in self._derived
                                                        if k not in rec.labels]

    def __iter__(self):
        return iter(self._labels)

    def __len__(self):
        return len(self._labels)

    def __contains__(self, label) -> bool:
        return label in self._labels

    def __getitem__(self, label):
        if label not in self._labels:
            raise KeyError(label)
        if label in self._derived:
            # a derived column may replace its recorded source of the same label (a joint
            # map's scale on a variable that already has the standard name)
            src, scale = self._derived[label]
            return (self._rec.column(src) if src == label else self[src]) * scale
        return self._rec.column(label)

    def with_derived(self, derived: dict) -> "Columns":
        return Columns(self._rec, {**self._derived, **derived})

    def blocks(self):
        """The columns (in order) per chunk of rows, for writing without holding it all."""
        for block, strings in self._rec.blocks():
            yield self.block_columns(block, strings)

    def every(self, n: int) -> dict:
        """label -> the rows of every ``n``-th step and the last (as a run at decimation
        ``n`` records them), read in one pass over the spool."""
        rec, parts = self._rec, []
        for block, strings in rec.blocks():
            k = block[:, 0]
            keep = np.nonzero((k % n == 0) | (k == rec.n_steps))[0]
            cols = self.block_columns(block[keep], {j: [v[i] for i in keep]
                                                    for j, v in strings.items()})
            parts.append(cols)
        return {lab: (np.concatenate([p[i] for p in parts]) if parts else np.zeros(0))
                for i, lab in enumerate(self._labels)}

    def block_columns(self, block, strings) -> list:
        """The columns, in order, of one chunk of rows (k, values...) of the recorder."""
        rec = self._rec
        cols = {"time_s": rec.times(block[:, 0])}
        for j, lab in enumerate(rec.labels):
            cols[lab] = strings[j] if j in strings else block[:, j + 1]
        for lab, (src, scale) in self._derived.items():
            cols[lab] = cols[src] * scale
        return [cols[k] for k in self._labels]


#: the recorder's spool stays in memory up to this size [bytes], then moves to a file
SPOOL_MEMORY_BYTES = 64 << 20


class TimeSeriesRecorder:
    """Records variables at every ``decimation``-th step and at the last step.

    Rows are collected in a chunk buffer and spooled, one column after the other per
    chunk, to memory and beyond :data:`SPOOL_MEMORY_BYTES` to an anonymous temporary file
    (deleted by the system when closed, also after a crash): memory does not grow with the
    run's length beyond that, and a column is read back
    without touching the others.

    Parameters
    ----------
    columns : list of (label, instance index, "out" or "in", slot[, is_string])
        What to record; labels are ``instance.variable``. Numbers (Integer and
        Boolean as such) go to the float rows, Strings to lists of their own.
    n_steps, decimation : int
    """

    CHUNK_ROWS = 4096

    def __init__(self, columns, n_steps: int, decimation: int, t0: float, h: float,
                 spool_dir=None, stop_s: float | None = None):
        import tempfile
        self.labels = [c[0] for c in columns]
        self._cols = [c[1:4] for c in columns]
        self._strings = {j: [] for j, c in enumerate(columns) if len(c) > 4 and c[4]}
        self.decimation, self.n_steps, self.t0, self.h = decimation, n_steps, t0, h
        self.stop_s = t0 + n_steps * h if stop_s is None else stop_s
        self._width = len(columns) + 1              # column 0: the step count k
        self._chunk = np.full((self.CHUNK_ROWS, self._width), np.nan)
        self._flat = memoryview(self._chunk.reshape(-1))
        # in memory up to SPOOL_MEMORY_BYTES, then an anonymous file: a study's cases at
        # full rate (13 MB a minute at 1 ms) wrote gigabytes to the disk and back
        self._file = tempfile.SpooledTemporaryFile(SPOOL_MEMORY_BYTES, prefix="buscosim_trace_",
                                                   dir=spool_dir)
        # closed when the recorder goes (a run's outcome dropped unwritten, in a notebook),
        # not left to the file's own deallocation, which warns (ResourceWarning)
        self._closer = weakref.finalize(self, self._file.close)
        self._in_chunk = 0
        self._spilled = 0                            # rows in the file
        self.n = 0
        self.last_k = 0
        self.sinks: list = []                        # callables(rows, strings) per chunk
        self._sizes: list = []                       # rows of each spooled chunk
        #: wall time after which the rows so far are spooled (and passed to the sinks) even
        #: if the chunk is not full (a crash-consistent CSV stream sets it); None: never
        self.flush_interval_s = None
        self._flush_at = None
        self._plan()

    def _plan(self) -> None:
        """Per instance and direction: (row position, slot) of the numbers; the strings."""
        import operator
        groups: dict = {}
        for j, (i, kind, slot) in enumerate(self._cols):
            if j not in self._strings:
                groups.setdefault((i, kind == "out"), []).append((j + 1, slot))
        # a group whose row positions are consecutive is stored as one slice
        self._groups = []
        for (i, out), pairs in groups.items():
            pos = [p for p, _ in pairs]
            if len(pairs) > 1 and pos == list(range(pos[0], pos[0] + len(pos))):
                self._groups.append((i, out, (pos[0], pos[-1] + 1),
                                     operator.itemgetter(*[s for _, s in pairs])))
            else:
                self._groups.append((i, out, tuple(pairs), None))
        self._string_cols = [(j, self._cols[j]) for j in self._strings]

    def sample(self, k: int, instances) -> None:
        if k % self.decimation and k != self.n_steps:
            return
        flat = self._flat
        base = self._in_chunk * self._width
        flat[base] = k
        for i, out, where, getter in self._groups:
            values = instances[i].out_values if out else instances[i].in_values
            if getter is not None:
                flat[base + where[0]:base + where[1]] = _array("d", getter(values))
            else:
                for pos, slot in where:
                    flat[base + pos] = values[slot]
        for j, (i, kind, slot) in self._string_cols:
            inst = instances[i]
            self._strings[j].append(inst.out_values[slot] if kind == "out" else
                                    inst.in_values[slot])
        self.n += 1
        self.last_k = k                 # last: a row interrupted half-way does not count
        self._in_chunk += 1
        if self._in_chunk == self.CHUNK_ROWS:
            self._spill()
        elif not self._in_chunk & 63 and self.flush_interval_s is not None:
            self._spill_if_due()

    def fill_step(self, k: int) -> int:
        """The step after which the chunk being filled is full, stepping on from step ``k``
        (a stepping core ends its chunks there, so rows reach the sinks and the spool where
        they would one step at a time)."""
        d, left = self.decimation, self.CHUNK_ROWS - self._in_chunk
        return min(self.n_steps, (k // d + left) * d)

    def add_rows(self, rows: np.ndarray) -> None:
        """Rows (step count k, then the columns) sampled elsewhere, e.g. by the compiled
        stepping core (:mod:`cosim.master.execution.core`): as if :meth:`sample` had taken each."""
        done = 0
        while done < len(rows):
            take = min(len(rows) - done, self.CHUNK_ROWS - self._in_chunk)
            self._chunk[self._in_chunk:self._in_chunk + take] = rows[done:done + take]
            self._in_chunk += take
            done += take
            self.n += take
            self.last_k = int(rows[done - 1, 0])
            if self._in_chunk == self.CHUNK_ROWS:
                self._spill()
        if self.flush_interval_s is not None and self._in_chunk:
            self._spill_if_due()

    def _spill_if_due(self) -> None:
        if self.flush_interval_s == 0:       # every chunk (a supervised run's stream)
            self._spill()
            return
        now = _monotonic()
        if self._flush_at is None:
            self._flush_at = now + self.flush_interval_s
        elif now >= self._flush_at:
            self._spill()

    def _spill(self) -> None:
        if self._in_chunk:
            strings = {j: v[self._spilled:self._spilled + self._in_chunk]
                       for j, v in self._strings.items()}
            for sink in self.sinks:          # e.g. the CSV being written during the run
                sink(self._chunk[: self._in_chunk], strings)
            try:
                self._file.seek(0, 2)
                self._file.write(np.ascontiguousarray(self._chunk[: self._in_chunk].T).tobytes())
            except OSError as exc:
                raise OutputError(f"cannot spool the trace to the temporary folder: "
                                  f"{exc.strerror or exc} (set TMPDIR to a folder with room)"
                                  ) from None
            self._spilled += self._in_chunk
            self._sizes.append(self._in_chunk)
            self._in_chunk = 0
        if self.flush_interval_s is not None:
            self._flush_at = _monotonic() + self.flush_interval_s

    def _chunk_sizes(self):
        self._spill()
        return self._sizes

    def column_index(self, j: int) -> np.ndarray:
        """Column ``j`` of the rows (0 = the step count) over the whole run."""
        out, offset = [], 0
        for rows in self._chunk_sizes():
            self._file.seek(offset + j * rows * 8)
            out.append(np.frombuffer(self._file.read(rows * 8), dtype=np.float64))
            offset += rows * self._width * 8
        return np.concatenate(out) if out else np.zeros(0)

    def blocks(self):
        """(rows × width array, {string column: list}) per chunk."""
        offset, start = 0, 0
        for rows in self._chunk_sizes():
            self._file.seek(offset)
            block = np.frombuffer(self._file.read(rows * self._width * 8),
                                  dtype=np.float64).reshape(self._width, rows).T
            yield block, {j: v[start:start + rows] for j, v in self._strings.items()}
            offset += rows * self._width * 8
            start += rows

    @property
    def steps(self) -> np.ndarray:
        return self.column_index(0).astype(np.int64)

    @property
    def time_s(self) -> np.ndarray:
        """t_k of each recorded row: see :meth:`times`."""
        return self.times(self.steps)

    def times(self, k) -> np.ndarray:
        """t_k = t0 + k h of steps ``k`` (never accumulated), the last one the stop time
        itself (t0 + n h may miss it by a rounding)."""
        k = np.asarray(k)
        return np.where(k == self.n_steps, self.stop_s, self.t0 + k * self.h)

    def column(self, label: str) -> np.ndarray:
        if label == "time_s":
            return self.time_s
        j = self.labels.index(label)
        if j in self._strings:
            return np.array(self._strings[j], dtype=object)
        return self.column_index(j + 1)

    def as_dict(self) -> Columns:
        """The columns (``time_s`` first), each read when it is asked for."""
        return Columns(self)

    def flush(self) -> None:
        """Spool (and pass to the sinks) the rows still in the buffer."""
        self._spill()

    def close(self) -> None:
        """Delete the spool file."""
        self._closer()


class Observer:
    """What an extra observer of an :class:`~cosim.master.execution.execution.Execution` is.

    Call order: :meth:`attach_recorder` once before step 0; then :meth:`sample` at step 0
    and after every step of the Python loop, or — when ``samples_in_chunks`` is True and the
    compiled core runs — :meth:`sample_chunk` after each chunk of steps. An observer that
    must see every step leaves ``samples_in_chunks`` False: the run then takes the Python
    loop (the core's reason says so).
    """

    #: True: the observer can be told about chunks of steps (the core may run)
    samples_in_chunks = False

    def attach_recorder(self, rec) -> None:
        """The run's recorder (:class:`TimeSeriesRecorder`), before step 0."""

    def sample(self, k: int, instances) -> None:
        """Step ``k`` is done (0: after initialization)."""

    def sample_chunk(self, k: int) -> None:
        """Steps up to ``k`` are done (the compiled core)."""


class ProgressObserver(Observer):
    """Calls ``report(fraction, elapsed_s)`` at most every ``interval_s`` of wall time."""

    samples_in_chunks = True

    def __init__(self, report, n_steps: int, interval_s: float = 1.0):
        self.report, self.n_steps, self.interval = report, n_steps, interval_s
        self.t_start = self.t_last = time.perf_counter()

    def sample(self, k: int, instances) -> None:
        if k % 256 and k != self.n_steps:
            return
        self.sample_chunk(k)

    def sample_chunk(self, k: int) -> None:
        """After a chunk of steps ending at step ``k`` (the compiled core)."""
        now = time.perf_counter()
        if now - self.t_last >= self.interval or k == self.n_steps:
            self.t_last = now
            self.report(k / self.n_steps, now - self.t_start)
