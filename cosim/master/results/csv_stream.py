"""The CSV written while a run records, crash-consistent the way a database's log is.

During the run the trace is ``<stem>.partial-<pid>.csv`` beside the target, with its own
sidecar ``<stem>.partial-<pid>.json`` (``"status": "unfinished"``). Rows reach the file
chunk by chunk (4096 rows), at least every :data:`FLUSH_INTERVAL_S` of wall time, and with
each chunk the partial sidecar is rewritten (atomically) with the number of rows and bytes
written, the last time and the sha256 of those bytes. Whatever ends the process — SIGKILL,
a segfault in an FMU — the pair says what was recorded and that the run did not finish;
the file is synced to the disk at most every FLUSH_INTERVAL_S, so that after a power loss
the rows up to the last sync are there. At the end of a run the partial CSV becomes the target and
the final sidecar replaces the partial one (:func:`cosim.master.results.trace.write_results`); a
failed write (ENOSPC) removes both and leaves the previous pair untouched. The next run to
the same target removes the pairs of runs that died.
"""
from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import time
from pathlib import Path

from cosim.master.arena import post_mortem, publish_csv_plan
from cosim.master.errors import OutputError
from cosim.master.procstat import start_ticks
from cosim.master.execution.observers import Observer
from cosim.master.files import json_text

#: wall time between forced flushes of the rows recorded so far, and between syncs
FLUSH_INTERVAL_S = 0.5


def partial_pair(path, pid: int | None = None) -> tuple[Path, Path]:
    """The partial CSV and its sidecar of a run of process ``pid`` (default: this one)."""
    path = Path(path)
    stem = f"{path.stem}.partial-{os.getpid() if pid is None else pid}"
    return path.with_name(stem + (path.suffix or ".csv")), path.with_name(stem + ".json")


def remove_dead_pairs(path) -> list[str]:
    """Remove the partial pairs of earlier runs to ``path`` whose process has ended; return a
    notice for each (where that run stopped)."""
    import glob
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    notices = []
    for side in folder.glob(glob.escape(path.stem) + ".partial-*.json"):
        pid = side.stem.rsplit("-", 1)[-1]
        if not pid.isdigit():
            continue
        try:
            meta = json.loads(side.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            meta = {}
        ticks = None if int(pid) == os.getpid() else start_ticks(int(pid))
        if int(pid) == os.getpid() or (ticks is not None and ticks == meta.get("process_start")):
            continue                     # a run still going (a concurrent run to this name)
        csv, _ = partial_pair(path, int(pid))
        for p in (csv, side, side.with_name(f".{side.name}.tmp")):
            with contextlib.suppress(OSError):
                p.unlink()
        notices.append(f"{path}: removed {csv.name} and {side.name}, left by a run (pid {pid}) "
                       f"that died after recording {meta.get('rows', '?')} rows (to t = "
                       f"{meta.get('last_time_s', '?')} s)")
    return notices


class CsvStream(Observer):
    """An observer that writes the CSV while the run records (see the module's text).

    ``derived``: label -> (recorded label, scale), as :meth:`Columns.with_derived`.
    ``notices``: what the stream found (partial pairs of dead runs it removed).
    """

    samples_in_chunks = True

    def __init__(self, path, units: dict | None = None, units_row: bool = False,
                 derived: dict | None = None):
        self.path = Path(path)
        self.notices = remove_dead_pairs(self.path)
        self.tmp, self.side = partial_pair(self.path)
        try:
            self._fh = open(self.tmp, "wb")
        except OSError as exc:
            raise OutputError(f"cannot write {self.tmp}: {exc.strerror or exc}") from None
        self._hash = hashlib.sha256()
        self._units, self._units_row, self._derived = units or {}, units_row, derived or {}
        self._columns = None
        self._rows, self._bytes, self._last_k, self._next_sync = 0, 0, None, 0.0
        self._started = datetime.datetime.now(datetime.timezone.utc).isoformat(
            timespec="seconds")

    def write(self, text: str) -> int:
        """Write ``text`` (UTF-8; labels and quoted String fields may be any text)."""
        return self.write_ascii(text.encode("utf-8"))

    def write_ascii(self, data: bytes) -> int:
        """Write encoded rows (the core's formatting) as they are."""
        self._hash.update(data)
        self._bytes += len(data)
        return self._fh.write(data)

    def attach_recorder(self, rec) -> None:
        from cosim.master.execution.observers import Columns
        self._columns = Columns(rec, self._derived)
        labels = list(self._columns)
        from .trace import csv_row
        self._guard(self.write, csv_row(labels))
        if self._units_row:
            self._guard(self.write, csv_row(self._units.get(k, "") for k in labels))
        rec.sinks.append(self._block)
        rec.flush_interval_s = FLUSH_INTERVAL_S
        if post_mortem():       # every chunk to the file; the finisher can add the rest
            rec.flush_interval_s = 0.0
            publish_csv_plan(self._plan(rec))
        self._rec = rec
        self._guard(self._sync)

    def _plan(self, rec) -> list:
        """The CSV's columns as (source in the core's rows, scale) (cosim.master.arena)."""
        where = {"time_s": (-1, 1.0), **{lab: (j + 1, 1.0) for j, lab in enumerate(rec.labels)}}
        for lab, (src, scale) in self._derived.items():
            where[lab] = (where[src][0], where[src][1] * scale)
        return [where[lab] for lab in self._columns]

    def sample(self, k, instances) -> None:
        pass

    def sample_chunk(self, k) -> None:
        pass

    def _block(self, rows, strings) -> None:
        from .trace import write_block
        self._guard(write_block, self, self._columns.block_columns(rows, strings))
        self._rows += len(rows)
        self._last_k = int(rows[-1, 0])
        self._guard(self._sync)

    def _guard(self, write, *args) -> None:
        """A write error (a full disk) is an OutputError naming the file; nothing is kept."""
        try:
            write(*args)
        except OSError as exc:
            self.discard()
            raise OutputError(f"cannot write {self.path}: {exc.strerror or exc} (while the "
                              f"run recorded; the previous {self.path.name} is untouched)"
                              ) from None

    def _sync(self) -> None:
        """The rows so far to the file, then the partial sidecar saying so (atomically); the
        file is synced to the disk at most every FLUSH_INTERVAL_S (a sync costs ms)."""
        self._fh.flush()
        if time.monotonic() >= self._next_sync:
            os.fdatasync(self._fh.fileno())
            self._next_sync = time.monotonic() + FLUSH_INTERVAL_S
        rec = self._rec
        meta = {"status": "unfinished",
                "note": "written while the run went on; if the run is over, it died (killed "
                        "or crashed) after the rows counted here",
                "final_csv": self.path.name, "pid": os.getpid(),
                "process_start": start_ticks(os.getpid()), "started_utc": self._started,
                "rows": self._rows, "csv_bytes": self._bytes, "csv_sha256":
                self._hash.hexdigest(),
                "last_time_s": None if self._last_k is None else float(rec.times(self._last_k))}
        tmp = self.side.with_name(f".{self.side.name}.tmp")
        tmp.write_text(json_text(meta, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, self.side)

    def finish(self) -> str:
        """Write the last rows, close; return the CSV's sha256 (the file is ``self.tmp``)."""
        try:
            self._rec.flush()
            self._fh.close()
        except OSError as exc:
            self.discard()
            raise OutputError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        return self._hash.hexdigest()

    def discard(self) -> None:
        """Remove the partial pair (after a write error, or once the final pair is in place)."""
        with contextlib.suppress(OSError):
            self._fh.close()
        for p in (self.tmp, self.side, self.side.with_name(f".{self.side.name}.tmp")):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(p)
