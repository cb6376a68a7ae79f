"""What is said and written when a run's process died: its partial pair finished, the call
it died in named, the exit code (``buscosim run`` with ``--isolate auto``, and the crash
guard's finisher of ``--isolate never``)."""
from __future__ import annotations

import json
from pathlib import Path

from .common import EXIT_INTERRUPTED, EXIT_MODEL, info


def finish_dead_run(end, out, system, plot=None, after="the run's process is gone") -> int:
    """The run's process died (``end``: a ChildEnd): its partial pair finished (``plot``
    drawn from it), the reason said (``after``: what became of the process); exit 3, or 130
    if it was killed after a signal."""
    from ..master import RunResult, finish_dead_pair, spec_as_dict
    from ..master.process import request_stop
    from ..bus.run import versions
    status, reason = end.verdict(after=after, suspects=", ".join(
        f"{n}: {i.path.name}" for n, i in system.infos.items()))
    code = EXIT_INTERRUPTED if status == "interrupted" else EXIT_MODEL
    result = RunResult(status, None, reason=reason, engine="core")
    side, rows = (None, 0) if out is None else finish_dead_pair(   # (an API run without CSV)
        out, end.pid, result, system, spec_as_dict(system.spec), versions(), end.arena)
    kept = (f"traces {out} ({rows} rows, up to t = {result.failed_at_s:.6g} s), sidecar {side}"
            if side is not None else "no trace: none was asked for" if out is None else
            "no trace: the run died before its first row")
    if side is not None and plot:
        _plot_from_csv(out, plot, f"{Path(out).name}: status {status}")
        kept += f", plot {plot}"
    print(f"{status}: {kept}")
    if status == "interrupted":            # the command ends as interrupted too
        request_stop()
    info(f"model error: {reason}" if code == EXIT_MODEL else "interrupted")
    return code


def _plot_from_csv(csv_path, plot, title) -> None:
    """The run's plot, drawn from the trace its dead process left."""
    import pandas as pd

    from ..bus.plots import TracePlot
    frame = pd.read_csv(csv_path)
    try:                               # the columns' sources, as the sidecar has them
        columns = json.loads(Path(csv_path).with_suffix(".json").read_text())["columns"]
        sources = {k: v.get("source", "") for k, v in columns.items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        sources = {}
    TracePlot({"run": {k: frame[k].to_numpy() for k in frame.columns}}, sources).save(plot, title)
