"""``compare --ref LABEL:LOAD:SPEED=FILE``: a supplier's own trace of a case beside our run
of their FMU, judged by the tube of ``buscosim diff`` (the same code, the same defaults).

The supplier's trace is the reference, our run (the case's trace file) the run: "does the
FMU in our master reproduce what your tool computed?". Columns are matched by name (our
trace's names: ``vehicle.theta_rad``, ``joint.torque_nm`` …); a reference column our trace
lacks fails the comparison and is named. Per reference: a row in the report, ``DIR/refs/
<label>_<load>_<speed>/`` with ``diff.json``, the PNGs and ``diff.html``, and its θ and
torque drawn into the case's overlay chart.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ...analysis.diff import diff_traces
from ...analysis.traces import read_trace
from ...analysis.tube import Tolerance
from ...bus.interface import JOINT_TORQUE, VEHICLE_THETA
from ...master import ConfigError, ensure_dir, json_text, atomic_write_text
from ..diff_page import write_diff_outputs
from ..report_html import md_cell
from ..kernel import file_label


@dataclass(frozen=True)
class SupplierTrace:
    """A supplier's trace of one case: design label, load, speed [km/h], file."""

    label: str
    load: str
    speed_kmh: float
    path: str

    @property
    def folder(self) -> str:
        return f"{file_label(self.label)}_{self.load}_{self.speed_kmh:g}"


def parse_refs(texts, labels, loads, speeds_kmh) -> tuple:
    """``LABEL:LOAD:SPEED=FILE`` texts → :class:`SupplierTrace`; every problem at once (a
    label, load or speed not in the study, a file that cannot be read as a trace)."""
    refs, problems = [], []
    for text in texts:
        case, sep, path = text.partition("=")
        parts = case.rsplit(":", 2)
        if not sep or len(parts) != 3 or not path:
            problems.append(f"--ref {text!r}: give LABEL:LOAD:SPEED=FILE, e.g. "
                            f"{labels[0]}:{loads[0]}:{speeds_kmh[0]:g}=supplier.csv")
            continue
        label, load, speed = parts
        try:
            v = float(speed)
        except ValueError:
            v = math.nan
        for ok, what, valid in ((label in labels, f"label {label!r}", labels),
                                (load in loads, f"load {load!r}", loads),
                                (v in speeds_kmh, f"speed {speed!r} km/h",
                                 [f"{s:g}" for s in speeds_kmh])):
            if not ok:
                problems.append(f"--ref {text!r}: {what} is not in this comparison; its "
                                f"{what.split()[0]}s: {', '.join(map(str, valid))}")
        try:
            read_trace(path, "--ref")
        except ConfigError as exc:
            problems.append(str(exc))
        refs.append(SupplierTrace(label, load, v, path))
    if problems:
        raise ConfigError("; ".join(problems))
    return tuple(refs)


def judge_refs(refs, rows, out: Path) -> list:
    """Each reference against our trace of its case: (ref, TraceDiff or None, problem)."""
    judged = []
    for ref in refs:
        row = next((r for r in rows if r["design"] == ref.label and r["load"] == ref.load
                    and r["speed_kmh"] == ref.speed_kmh), {})
        if not row.get("csv"):
            judged.append((ref, None, "our run has no trace (" + (row.get("error") or
                                                                   "failed") + ")"))
            continue
        diff = diff_traces(read_trace(ref.path, "--ref"), read_trace(out / row["csv"], "trace"),
                           Tolerance())
        folder = ensure_dir(out / "refs" / ref.folder)
        atomic_write_text(folder / "diff.json", json_text(diff.as_dict(), indent=1) + "\n")
        write_diff_outputs(diff, folder)
        judged.append((ref, diff, ""))
    return judged


def report_lines(judged) -> list[str]:
    """The report's section: per reference its verdict, the worst signal, the files."""
    if not judged:
        return []
    tol = Tolerance()
    lines = ["## Supplier traces", "",
             f"Each supplier's own trace (the reference) against our run of their FMU, in the "
             f"tube of `buscosim diff` (±{tol.rel:.0%} of the reference's range, "
             f"±{tol.dt_s * 1e3:g} ms; docs/commands.md). Our traces hold every 10th step: the "
             "check is at their samples.", "",
             "| design | load | speed | reference | result | first violation | details |",
             "|---|---|---|---|---|---|---|"]
    for ref, diff, problem in judged:
        lines.append(f"| {ref.label} | {ref.load} | {ref.speed_kmh:g} km/h | "
                     f"`{md_cell(Path(ref.path).name)}` | " + (
                         f"failed ({md_cell(problem)}) | — | — |" if diff is None else
                         _result_cells(diff, ref)))
    return lines + [""]


def _result_cells(diff, ref) -> str:
    failed = sorted(diff.failed, key=lambda s: s.first_violation_s)
    word = "reproduces" if diff.passed else "**differs**"
    first = f"{failed[0].first_violation_s:.4g} s ({failed[0].name})" if failed else "—"
    parts = [f"{len(diff.signals)} signals within their tube" if diff.passed else
             f"{len(diff.failed)} of {len(diff.signals)} outside"]
    if diff.missing:
        parts.append(f"not in our trace: {', '.join(diff.missing)} (rename the columns to "
                     "ours)")
    parts.append(f"[diff.html](refs/{ref.folder}/diff.html)")
    return f"{word} | {first} | {md_cell('; '.join(parts))} |"


def overlay_series(judged) -> dict:
    """(label, load, speed) → (time_s, θ [deg], torque [N m] or None) of each reference
    that carries our θ column (for the overlay charts)."""
    series = {}
    for ref, diff, _ in judged:
        if diff is None or VEHICLE_THETA not in diff.reference.columns:
            continue
        trace = diff.reference
        in_deg = trace.units.get(VEHICLE_THETA) == "deg"
        theta = [x if in_deg else math.degrees(x) for x in trace.columns[VEHICLE_THETA]]
        torque = trace.columns.get(JOINT_TORQUE)
        series[(ref.label, ref.load, ref.speed_kmh)] = (
            trace.time_s.tolist(), theta, None if torque is None else torque.tolist())
    return series
