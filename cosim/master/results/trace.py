"""The CSV traces of a run and their JSON sidecar, written as a pair, and the checks of
where they go (before a run starts).

Every file is written through :func:`cosim.master.files.atomic_path`: a failed or
interrupted write leaves the previous pair (or nothing) behind, never a truncated one.
"""
from __future__ import annotations

import dataclasses
import io
import os
import platform
from dataclasses import dataclass, field
from pathlib import Path

from cosim.master.files import json_text
from .parquet import is_parquet, require_pyarrow, write_parquet
from cosim.master.errors import OutputError
from cosim.master.sandbox import record as sandbox_record
from cosim.master.files import atomic_path, umask


@dataclass(frozen=True)
class TraceTable:
    """What a CSV holds besides the recorder's columns.

    ``columns`` (label → array) replace the recorder's when given (an application adds
    derived columns); ``units`` and ``sources`` (label → text) go to the sidecar's
    ``columns`` entry; ``units_row`` writes the units as the CSV's second row;
    ``extra`` adds entries to the sidecar (e.g. a verdict).
    """

    columns: dict | None = None
    units: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)
    units_row: bool = False
    extra: dict = field(default_factory=dict)


def column_chunks(result, table: TraceTable | None = None, chunk_rows: int = 20000):
    """The trace's labels and its columns in blocks of rows (memory stays bounded)."""
    import numpy as np
    data = table.columns if table and table.columns is not None else result.recorder.as_dict()
    labels = list(data)
    if hasattr(data, "blocks"):                # the recorder's spool, chunk by chunk
        return labels, data.blocks()
    n = len(data["time_s"])
    return labels, ([np.asarray(data[k][s:s + chunk_rows]) for k in labels]
                    for s in range(0, n, chunk_rows))


def write_csv(fh, result, table: TraceTable | None = None, chunk_rows: int = 20000) -> None:
    """Write the CSV to the text file ``fh`` in chunks of rows (memory stays bounded)."""
    labels, chunks = column_chunks(result, table, chunk_rows)
    fh.write(csv_row(labels))
    if table and table.units_row:
        fh.write(csv_row(table.units.get(k, "") for k in labels))
    for cols in chunks:
        write_block(fh, cols)


def write_block(fh, cols) -> None:
    """Rows of the columns ``cols`` (same length), %.12g; String fields quoted, 64-bit
    integers (object columns of Python ints) written exactly."""
    import numpy as np
    if all(np.asarray(c).dtype.kind not in "OUS" for c in cols):
        from cosim.master.execution.core import format_rows, format_rows_ascii
        rows = np.column_stack(cols)
        if hasattr(fh, "write_ascii"):         # a CsvStream: the bytes go to the file as they are
            data = format_rows_ascii(rows)
            if data is not None:
                fh.write_ascii(data)
                return
        text = format_rows(rows)              # the compiled core: the same text, faster
        if text is None:
            np.savetxt(fh, rows, fmt="%.12g", delimiter=",")
        else:
            fh.write(text)
        return
    for row in zip(*cols):
        fh.write(",".join(_field(v) for v in row) + "\n")


def csv_row(fields) -> str:
    """One CSV line (RFC 4180): a field holding ``,``, ``"`` or a line break is quoted, its
    quotes doubled (FMI 2.0 matrix names such as ``A[1,1]``); the others as they are."""
    out = []
    for f in fields:
        f = str(f)
        out.append('"' + f.replace('"', '""') + '"' if any(c in f for c in ',"\r\n') else f)
    return ",".join(out) + "\n"


def _field(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace('"', '""') + '"'
    if isinstance(v, int):
        return str(v)
    return f"{v:.12g}"


def csv_text(result, table: TraceTable | None = None) -> str:
    """The CSV as text: ``time_s`` then the recorded columns, %.12g (deterministic, compact)."""
    buf = io.StringIO()
    write_csv(buf, result, table)
    return buf.getvalue()

def spec_as_dict(spec) -> dict:
    """A :class:`cosim.master.system.spec.SystemSpec` as plain JSON-able data (the sidecar's config)."""
    return {"components": {k: {"fmu": str(v[0]), "start": v[1],
                               **({"accept_problems": True} if k in spec.accept_problems
                                  else {}),
                               **({"interface": spec.interfaces[k]} if k in spec.interfaces
                                  else {}),
                               **({"stop_time_defined": spec.stop_time_defined[k]}
                                  if k in spec.stop_time_defined else {})}
                           for k, v in spec.components.items()},
            "connections": [dataclasses.asdict(c) for c in spec.connections],
            "experiment": dataclasses.asdict(spec.experiment),
            "record": list(spec.record),
            "events": [{"type": e.kind, **e.params} for e in spec.events]}


def sidecar(result, system, config: dict, versions: dict | None = None) -> dict:
    """Status, configuration, FMU checksums and versions of a run (``versions`` adds entries)."""
    import fmpy
    import numpy as np
    return {
        "status": result.status,
        "failed_at_s": result.failed_at_s,
        "reason": result.reason,
        "steps_done": result.steps_done,
        "engine": getattr(result, "engine", "python"),
        "notices": result.notices,
        "sandbox": sandbox_record(),
        "configuration": config,
        "fmus": {name: {"path": str(info.path), "sha256": info.sha256, "guid": info.guid,
                        "generation_tool": info.generation_tool,
                        "fmi_version": info.fmi_version, "interface": info.interface,
                        **({"accepted_problems": list(info.problems)} if info.problems else {}),
                        **({"solver": result.solver_stats[name]}
                           if name in getattr(result, "solver_stats", {}) else {})}
                 for name, info in system.infos.items()},
        "versions": {**(versions or {}), "fmpy": fmpy.__version__,
                     "numpy": np.__version__, "python": platform.python_version()},
        **invocation(),
    }


def invocation() -> dict:
    """This process's command line (as the shell would take it) and the UTC date, for the
    sidecars and the studies' inputs.json."""
    import datetime
    import shlex
    import sys
    argv = [Path(sys.argv[0]).name or "python", *sys.argv[1:]] if sys.argv else []
    if argv and argv[0] in ("__main__.py", "app.py"):       # python -m cosim.cli
        argv[0] = "buscosim"
    return {"command": shlex.join(argv),
            "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds")}


def write_results(result, system, csv_path, config: dict, versions: dict | None = None,
                  table: TraceTable | None = None, stream=None) -> Path:
    """Write the CSV and its sidecar ``<stem>.json`` atomically; return the sidecar path.

    ``stream``: the :class:`cosim.master.results.csv_stream.CsvStream` that wrote the CSV during the run
    (its partial pair becomes the final one).
    """
    csv_path = Path(csv_path)
    side = csv_path.with_suffix(".json")
    meta = sidecar(result, system, config, versions)
    if table is not None:
        labels = list(table.columns) if table.columns is not None else \
            list(result.recorder.as_dict())
        meta["columns"] = {k: {"unit": table.units.get(k, ""), "source": table.sources.get(k, "")}
                           for k in labels}
        meta.update(table.extra)
    if stream is not None:                     # the CSV was written during the run
        try:
            meta["csv_sha256"] = stream.finish()
            with atomic_path(side, defer=True) as tmp_side:
                with open(tmp_side, "w", encoding="utf-8", newline="\n") as fh:
                    fh.write(json_text(meta, indent=2) + "\n")
                _replace_pair(stream.tmp, csv_path, tmp_side, side)
        finally:
            stream.discard()
        return side
    with atomic_path(csv_path, defer=True) as tmp_csv, atomic_path(side, defer=True) as tmp_side:
        if is_parquet(csv_path):
            write_parquet(tmp_csv, *column_chunks(result, table), table.units if table else {})
            meta["parquet_sha256"] = _file_sha256(tmp_csv)
        else:
            with open(tmp_csv, "w", encoding="utf-8", newline="\n") as fh:
                hashing = _Hashing(fh)
                write_csv(hashing, result, table)
                meta["csv_sha256"] = hashing.hexdigest()
        with open(tmp_side, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(json_text(meta, indent=2) + "\n")
        _replace_pair(tmp_csv, csv_path, tmp_side, side)
    return side


def _file_sha256(path) -> str:
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class _Hashing:
    """A text file that also hashes what is written (the sidecar names its CSV's sha256)."""

    def __init__(self, fh):
        import hashlib
        self._fh, self._h = fh, hashlib.sha256()

    def write(self, text: str) -> int:
        self._h.update(text.encode("utf-8"))
        return self._fh.write(text)

    def hexdigest(self) -> str:
        return self._h.hexdigest()


def _replace_pair(tmp_csv, csv_path, tmp_side, side) -> None:
    """Put the CSV and its sidecar in place together: under a lock of their folder, so that
    concurrent runs to the same name end with one consistent pair."""
    import fcntl
    folder = os.open(Path(csv_path).parent if str(Path(csv_path).parent) else ".", os.O_RDONLY)
    try:
        fcntl.flock(folder, fcntl.LOCK_EX)
        for tmp, target in ((tmp_csv, csv_path), (tmp_side, side)):
            os.chmod(tmp, 0o666 & ~umask())
            os.replace(tmp, target)
    except OSError as exc:
        raise OutputError(f"cannot write {csv_path}: {exc.strerror or exc}") from None
    finally:
        os.close(folder)


def check_writable(path, what: str = "--out") -> Path:
    """Refuse, before any simulation, an output path whose folder is missing or read-only,
    or that names a folder (ConfigError naming the option)."""
    from cosim.master.errors import ConfigError
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ConfigError(f"{what} {p}: is a folder; give a file name")
    if p.exists() and not p.is_file():
        raise ConfigError(f"{what} {p}: is not a regular file (a device?); give a file name")
    if not folder.is_dir():
        raise ConfigError(f"{what} {p}: folder {folder} does not exist (create it first)")
    if not os.access(folder, os.W_OK):
        raise ConfigError(f"{what} {p}: folder {folder} is not writable")
    return p


def estimated_csv_bytes(n_rows: int, n_columns: int) -> int:
    """A generous size of a CSV of ``n_rows`` × ``n_columns`` (%.12g: ≤ 19 characters a field)."""
    return int(n_rows) * (int(n_columns) + 1) * 19


def check_fits(path, n_rows: int, n_columns: int, what: str = "--out") -> None:
    """Refuse before running an output that would not fit on its disk (ConfigError)."""
    import shutil
    from cosim.master.errors import ConfigError
    folder = Path(path).parent if str(Path(path).parent) else Path(".")
    need = estimated_csv_bytes(n_rows, n_columns)
    free = shutil.disk_usage(folder).free
    if need > free:
        raise ConfigError(f"{what} {path}: the run would write about {need / 1e9:.3g} GB "
                          f"({n_rows:.3g} rows x {n_columns} columns) but {folder} has "
                          f"{free / 1e9:.3g} GB free; record fewer rows (--decimation N, a "
                          "larger --step, a shorter --stop-time) or fewer columns (a record list)")


def check_not_input(path, inputs, what: str = "--out") -> None:
    """Refuse an output that would overwrite one of the run's input files (ConfigError)."""
    from cosim.master.errors import ConfigError
    target = Path(path).resolve()
    for p in inputs:
        if Path(p).resolve() == target or Path(p).resolve() == target.with_suffix(".json"):
            raise ConfigError(f"{what} {path} would overwrite the input file {p} (or its "
                              "sidecar would); choose another output name")


def check_outputs(system, csv_path, plot_path=None, extra_inputs=()) -> None:
    """Every check of a run's output paths before it starts: writable folders, no device or
    folder, none of the run's inputs (FMUs, system file), and room for the CSV on its disk."""
    from cosim.master.system.spec import n_steps
    inputs = [info.path for info in system.infos.values()] + [Path(p) for p in extra_inputs]
    for path, what in ((csv_path, "--out"), (plot_path, "--plot")):
        if path:
            check_writable(path, what)
            check_not_input(path, inputs, what)
    require_pyarrow(csv_path)
    if csv_path:
        exp = system.spec.experiment
        check_fits(csv_path, n_steps(exp) // exp.decimation + 2, len(system.recorded()) + 4)
