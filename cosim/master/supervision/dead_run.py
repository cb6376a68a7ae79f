"""The partial pair of a supervised run whose process died, finished by its parent.

A run's process that dies (an FMU's segfault, a kill after a signal) leaves the partial pair
of :mod:`.csv_stream`: the rows up to the last chunk and a sidecar naming their bytes and
sha256. Its parent (:mod:`cosim.master.supervision.supervisor`) makes of it the finished pair
a run that failed leaves: the CSV cut at the bytes the partial sidecar vouches for, under the
target's name, and the final sidecar with the run's status and reason.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

from cosim.master.files import json_text
from cosim.master.results.csv_stream import partial_pair
from cosim.master.results.trace import _replace_pair, sidecar
from cosim.master.files import atomic_path


def finish_dead_pair(csv_path, pid: int, result, system, config: dict,
                     versions: dict | None = None, arena=None) -> tuple[Path | None, int]:
    """Finish the partial pair that process ``pid`` left for ``csv_path``.

    ``result``: a :class:`cosim.master.execution.execution.RunResult` with the status and
    reason (its ``failed_at_s`` and ``steps_done`` are set here from the partial sidecar).
    ``arena``: the child's post-mortem arena (:mod:`cosim.master.arena`): the rows its core
    recorded in the chunk it died in are appended, formatted as the stream formats them.
    Returns (the final sidecar, the rows kept), or (None, 0) when the process left no pair
    (it died before its first row was written).
    """
    csv_path = Path(csv_path)
    tmp_csv, tmp_side = partial_pair(csv_path, pid)
    try:
        meta = json.loads(tmp_side.read_text(encoding="utf-8"))
        size = int(meta["csv_bytes"])
    except (OSError, ValueError, KeyError, TypeError):
        for p in (tmp_csv, tmp_side):
            p.unlink(missing_ok=True)
        return None, 0
    exp = system.spec.experiment
    last, rows = meta.get("last_time_s"), int(meta.get("rows") or 0)
    extra = _rows_after(arena, last, exp.start_s, exp.step_s)
    with open(tmp_csv, "r+b") as fh:
        fh.truncate(size)
        digest = hashlib.sha256(fh.read()).hexdigest()
        same = digest == meta.get("csv_sha256")
        if extra is not None:                    # the chunk the core died in
            text, n, last = extra
            fh.write(text)
            rows += n
            fh.seek(0)
            digest = hashlib.sha256(fh.read()).hexdigest()
    result.steps_done = 0 if last is None else int(round((last - exp.start_s) / exp.step_s))
    result.failed_at_s = exp.start_s + result.steps_done * exp.step_s
    out = sidecar(result, system, config, versions)
    out.update(csv_sha256=digest, rows=rows,
               note="finished by the supervising process after the run's process died: "
                    "the rows up to its last completed step")
    if not same:
        out["note"] += "; the bytes on disk differ from what the run wrote (a disk fault?)"
    side = csv_path.with_suffix(".json")
    with atomic_path(side, defer=True) as tmp:
        Path(tmp).write_text(json_text(out, indent=2) + "\n", encoding="utf-8")
        _replace_pair(tmp_csv, csv_path, tmp, side)
    tmp_side.unlink(missing_ok=True)
    tmp_side.with_name(f".{tmp_side.name}.tmp").unlink(missing_ok=True)
    return side, rows


def _rows_after(arena, last_s, t0: float, h: float):
    """(CSV bytes, rows, last time) of the rows the dead core recorded after ``last_s``."""
    if arena is None:
        return None
    import numpy as np

    from cosim.master.arena import rows_left
    from cosim.master.execution.core import format_rows_ascii
    left = rows_left(arena)
    if left is None:
        return None
    plan, rows = left
    times = t0 + rows[:, 0] * h
    keep = times > last_s + 0.5 * h if last_s is not None else np.ones(len(rows), bool)
    rows, times = rows[keep], times[keep]
    if not len(rows):
        return None
    cols = [times if src < 0 else rows[:, src] * scale for src, scale in plan]
    data = format_rows_ascii(np.column_stack(cols))
    return None if data is None else (data, len(rows), float(times[-1]))

