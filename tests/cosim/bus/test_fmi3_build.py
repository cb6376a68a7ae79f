"""Our FMUs as FMI 3.0: ``buscosim build --fmi-version 3`` compiles the same C model files over
the FMI 3.0 shell; the bus gives the FMI 2.0 build's traces, and fmpy runs them as well."""
import json
import zipfile

import numpy as np
import pandas as pd
import pytest

from ..util import cli


@pytest.fixture(scope="module")
def fmus3(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus3")
    r = cli("build", "--fmi-version", "3", "--design", "A", "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    return out


def test_the_fmi3_build_is_fmi3_and_valid(fmus3):
    from fmpy.validation import validate_fmu
    for name in ("joint_A", "joint_linear", "vehicle"):
        fmu = fmus3 / f"{name}.fmu"
        assert validate_fmu(str(fmu)) == [], name
        with zipfile.ZipFile(fmu) as zf:
            assert f"binaries/x86_64-linux/{name}.so" in zf.namelist()
            assert b'fmiVersion="3.0"' in zf.read("modelDescription.xml")


def test_the_bus_with_the_fmi3_build_equals_the_fmi2_build(fmu_dir, fmus3, tmp_path):
    """Same C model files, same doubles: theta(t) to 1e-12 (of its range; measured equal)."""
    common = ("--stop-time", "6", "--gust-at", "1", "--quiet")
    for tag, folder in (("2", fmu_dir), ("3", fmus3)):
        r = cli("run", "--vehicle", folder / "vehicle.fmu", "--joint", folder / "joint_A.fmu",
                "--out", tmp_path / f"b{tag}.csv", *common)
        assert r.returncode == 0, r.stderr
    a, b = pd.read_csv(tmp_path / "b2.csv"), pd.read_csv(tmp_path / "b3.csv")
    assert list(a.columns) == list(b.columns)
    scale = np.abs(a["vehicle.theta_rad"]).max()
    assert scale > 1e-5                                       # the gust moved the bus
    np.testing.assert_allclose(b["vehicle.theta_rad"], a["vehicle.theta_rad"], rtol=0,
                               atol=1e-12 * scale)
    np.testing.assert_allclose(b.values, a.values, rtol=1e-12, atol=1e-12)
    side = json.loads((tmp_path / "b3.json").read_text())
    assert {f["fmi_version"] for f in side["fmus"].values()} == {"3.0"}


def test_fmpy_runs_the_fmi3_linear_joint_like_ours(fmus3):
    """fmpy.simulate_fmu on the FMI 3.0 joint_linear with a held angle: M = k theta."""
    import fmpy
    res = fmpy.simulate_fmu(str(fmus3 / "joint_linear.fmu"), stop_time=0.01, step_size=1e-3,
                            start_values={"theta_rad": 0.01, "k_nm_per_rad": 2e4,
                                          "input_order": 1}, output=["torque_nm"])
    # theta held, s = 0: exactly k theta (one product)
    assert res["torque_nm"][-1] == pytest.approx(200.0, rel=1e-15)
