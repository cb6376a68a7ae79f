"""Traces as Parquet (``--out run.parquet``): columns of float64 as recorded, read back by
``pandas.read_parquet``, written by pyarrow (an optional dependency: ``buscosim[parquet]``).

A Parquet file is readable only once its footer is written, so a Parquet trace is written at
the end of the run (from the recorder's spool, one row group per block: memory stays
bounded); while the run goes on nothing is on disk. The crash-consistent partial trace of
:mod:`cosim.master.results.csv_stream` is the CSV's.
"""
from __future__ import annotations

from pathlib import Path

from cosim.master.errors import ConfigError

SUFFIX = ".parquet"
#: the key of each column's unit in the Parquet field metadata
UNIT_KEY = b"unit"


def is_parquet(path) -> bool:
    """Whether ``path`` names a Parquet trace (by its suffix)."""
    return path is not None and Path(path).suffix.lower() == SUFFIX


def require_pyarrow(path, what: str = "--out") -> None:
    """A ConfigError naming the fix if ``path`` is a Parquet trace and pyarrow is missing."""
    if not is_parquet(path):
        return
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise ConfigError(f"{what} {path}: a Parquet trace needs pyarrow: pip install "
                          "'buscosim[parquet]' (or pip install pyarrow); or name a .csv "
                          "file") from None


def write_parquet(path, labels: list, chunks, units: dict) -> None:
    """Write the column blocks ``chunks`` (lists of arrays in ``labels`` order) to ``path``.

    Float columns stay float64 (exact, unlike the CSV's 12 digits); String and 64-bit
    integer columns keep their type. Each field carries its unit (``b"unit"``).
    """
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq
    writer = None
    try:
        for cols in chunks:
            arrays = [pa.array(np.asarray(c).tolist() if np.asarray(c).dtype.kind == "O"
                               else np.asarray(c)) for c in cols]
            if writer is None:
                schema = pa.schema([pa.field(k, a.type, metadata={UNIT_KEY: units.get(k, "")})
                                    for k, a in zip(labels, arrays)])
                writer = pq.ParquetWriter(str(path), schema)
            writer.write_table(pa.Table.from_arrays(arrays, schema=writer.schema))
        if writer is None:                      # no rows: the columns alone
            schema = pa.schema([pa.field(k, pa.float64(), metadata={UNIT_KEY: units.get(k, "")})
                                for k in labels])
            writer = pq.ParquetWriter(str(path), schema)
    finally:
        if writer is not None:
            writer.close()
