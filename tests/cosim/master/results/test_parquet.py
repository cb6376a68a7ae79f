"""Parquet traces (``--out run.parquet``, issue 20): the recorded float64 columns exactly,
read back by pandas, with units and a sidecar naming the file's sha256."""
import hashlib
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from ...util import cli

pq = pytest.importorskip("pyarrow.parquet")


def test_a_parquet_trace_holds_the_recorded_columns_exactly(fmu_dir, tmp_path):
    from cosim.bus.run import run_bus
    from cosim.bus.system import RunOptions
    opts = RunOptions(joint_fmu=str(fmu_dir / "joint_A.fmu"),
                      vehicle_fmu=str(fmu_dir / "vehicle.fmu"), stop_s=8.0, decimation=3)
    run = run_bus(opts, tmp_path / "t.parquet")
    back = pd.read_parquet(tmp_path / "t.parquet")
    data = run.data()
    assert list(back.columns) == list(data)
    for k in data:                               # float64 as recorded: no tolerance
        assert np.array_equal(back[k].to_numpy(), np.asarray(data[k]), equal_nan=True), k
    assert back["time_s"].iloc[-1] == 8.0 and len(back) == 8000 // 3 + 2   # every 3rd + last
    side = json.loads((tmp_path / "t.json").read_text())
    assert side["status"] == "ok" and "csv_sha256" not in side
    assert side["parquet_sha256"] == hashlib.sha256((tmp_path / "t.parquet").read_bytes()
                                                    ).hexdigest()
    schema = pq.read_schema(tmp_path / "t.parquet")
    assert schema.field("time_s").metadata == {b"unit": b"s"}
    assert side["columns"]["joint.torque_nm"]["unit"] == \
        schema.field("joint.torque_nm").metadata[b"unit"].decode()
    assert not list(tmp_path.glob(".t.*"))        # no temporary file left


def test_the_command_writes_parquet_equal_to_its_csv_and_refuses_without_pyarrow(fmu_dir,
                                                                                 tmp_path):
    args = ["run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_B.fmu",
            "--stop-time", 6, "--quiet"]
    for name in ("t.parquet", "t.csv"):
        r = cli(*args, "--out", tmp_path / name)
        assert r.returncode == 0, r.stderr
    a, b = pd.read_parquet(tmp_path / "t.parquet"), pd.read_csv(tmp_path / "t.csv")
    assert list(a.columns) == list(b.columns) and len(a) == len(b) == 6001
    # the CSV holds 12 significant digits (%.12g): rtol 1e-11 covers its rounding
    assert np.allclose(a.to_numpy(), b.to_numpy(), rtol=1e-11, atol=0)
    code = ("import sys; sys.modules['pyarrow'] = None; sys.argv = ['buscosim'] + sys.argv[1:]\n"
            "from cosim.cli import app; app.entry()")
    r = subprocess.run([sys.executable, "-c", code, *map(str, args), "--out",
                        tmp_path / "n.parquet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "needs pyarrow" in r.stderr and "buscosim[parquet]" in r.stderr
    assert not (tmp_path / "n.parquet").exists() and not (tmp_path / "n.json").exists()
