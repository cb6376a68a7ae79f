"""Reading a trace to compare: ours (CSV or Parquet with its JSON sidecar) or another tool's
CSV (Dymola, OpenModelica, Simulink exports: a header row, an optional units row).

A trace is a time column and numeric signal columns. The time column is the one named
``time_s``, ``time`` or ``t`` (any case), or else the first column. Units come from the
second CSV row when it is not numeric (``--units-row``), or from the sidecar
``<stem>.json``'s ``columns`` entry.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..master import ConfigError

TIME_NAMES = ("time_s", "time", "t")


@dataclass(frozen=True)
class Trace:
    """Signals over time: ``columns`` name → values, ``units`` name → unit ('' unknown);
    ``skipped``: columns that are not numeric."""

    path: Path
    time_s: np.ndarray
    columns: dict
    units: dict = field(default_factory=dict)
    skipped: tuple = ()


def read_trace(path, what: str = "trace") -> Trace:
    """Read ``path``; a problem is a :class:`ConfigError` naming the file and the way out."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} {path}: " + ("a folder, not a trace file" if path.is_dir()
                                                else "no such file"))
    frame, units = _frame(path, what)
    names = [str(c) for c in frame.columns]
    time_name = next((n for n in names if n.strip().lower() in TIME_NAMES), names[0])
    time_s = _numeric(frame[time_name])
    if time_s is None or len(time_s) < 2:
        raise ConfigError(f"{what} {path}: the time column '{time_name}' needs at least two "
                          "numeric rows")
    if not np.all(np.isfinite(time_s)) or np.any(np.diff(time_s) < 0):
        raise ConfigError(f"{what} {path}: the time column '{time_name}' must be finite and "
                          "non-decreasing (sort the rows by time)")
    columns, skipped = {}, []
    for name in names:
        if name == time_name:
            continue
        values = _numeric(frame[name])
        if values is None:
            skipped.append(name)
        else:
            columns[name] = values
    units = {**_sidecar_units(path), **units}
    return Trace(path, time_s, columns, {k: units.get(k, "") for k in columns}, tuple(skipped))


def _frame(path: Path, what: str):
    """The table and the units of its units row (if any)."""
    import pandas as pd
    try:
        if path.suffix.lower() == ".parquet":
            return pd.read_parquet(path), {}
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = [next(csv.reader(fh), None), next(csv.reader(fh), None)]
        if not rows[0]:
            raise ConfigError(f"{what} {path}: empty file (a CSV with a header row is needed)")
        units_row = rows[1] is not None and any(
            cell.strip() and not _is_number(cell) for cell in rows[1])
        frame = pd.read_csv(path, skiprows=[1] if units_row else None, encoding="utf-8-sig",
                            skipinitialspace=True)
    except ConfigError:
        raise
    except (OSError, ValueError, ImportError, pd.errors.ParserError) as exc:
        raise ConfigError(f"{what} {path}: cannot be read as a trace ({exc}); a CSV with a "
                          "header row and a time column is needed") from None
    units = dict(zip(rows[0], rows[1])) if units_row else {}
    return frame, {k.strip(): v.strip() for k, v in units.items() if v.strip()}


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _numeric(series) -> np.ndarray | None:
    """The column as floats (a bool column as 0/1), or None if it holds text."""
    if series.dtype.kind in "fiub":
        return series.to_numpy(dtype=float)
    return None


def _sidecar_units(path: Path) -> dict:
    """Units from our sidecar ``<stem>.json`` beside the trace, if there is one."""
    side = path.with_suffix(".json")
    try:
        columns = json.loads(side.read_text(encoding="utf-8")).get("columns", {})
        return {k: v.get("unit", "") for k, v in columns.items() if v.get("unit")}
    except (OSError, ValueError, AttributeError):
        return {}
