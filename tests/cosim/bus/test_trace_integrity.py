"""Every writer's sidecar names the sha256 of the CSV bytes it wrote (issue 36).

The Python API (``cosim.run_bus`` and ``RunOutcome.write``) on the compiled core and on the
Python loop; the CLI's streamed path and compare's traces are checked where they are
tested (test_crash_consistency, test_compare_labels).
"""
import hashlib
import json

import pytest

import cosim
from cosim.bus.system import RunOptions


def _hash_matches(csv_path) -> dict:
    side = json.loads(csv_path.with_suffix(".json").read_text())
    assert side["csv_sha256"] == hashlib.sha256(csv_path.read_bytes()).hexdigest(), csv_path
    return side


@pytest.mark.parametrize("engine", ["core", "python"])
def test_the_python_apis_sidecars_hash_the_csv_they_describe(fmu_dir, tmp_path, engine):
    opts = RunOptions(joint_fmu=str(fmu_dir / "joint_linear.fmu"),
                      vehicle_fmu=str(fmu_dir / "vehicle.fmu"), stop_s=2.0, engine=engine)
    outcome = cosim.run_bus(opts, csv_path=tmp_path / "a.csv")
    assert outcome.status == "ok"
    side = _hash_matches(tmp_path / "a.csv")
    assert side["engine"] == engine
    outcome.write(tmp_path / "b.csv")                # written again from the recording
    _hash_matches(tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
