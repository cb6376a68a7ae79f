"""`buscosim run` of the bus ends with a verdict; a jackknife is a result (issue 12)."""
import json

import numpy as np
import pandas as pd
import pytest

from ..util import KV_MAP, cli


def _run(fmu_dir, out, *extra):
    return cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
               fmu_dir / "joint_A.fmu", "--out", out, *extra)


def test_an_unstable_bus_is_reported_with_growth_rate_and_frequency_of_the_linear_model(
        fmu_dir, tmp_path):
    """Joint A at 60 km/h: σ and f from θ(t) below 1° agree within 10 % with the eigenvalue of
    the linear model with the joint reduced to its equivalent (c, k) (linearize)."""
    import cosim
    from cosim.analysis.cases import build_case
    from cosim.analysis.stability import eigenvalues
    r = _run(fmu_dir, tmp_path / "a.csv", "--speed-kmh", "60", "--stop-time", "40")
    assert r.returncode == 0, r.stderr
    assert "verdict: unstable (oscillatory)" in r.stdout
    side = json.loads((tmp_path / "a.json").read_text())["verdict"]
    eq = cosim.linearize_joint(fmu_dir / "joint_A.fmu", speed_kmh=60.0).linearization.equivalent()
    lead = eigenvalues(build_case("empty", eq.c_nms_per_rad, eq.k_nm_per_rad), 60.0)[0]
    assert side["word"] == "unstable"
    assert side["growth_rate_per_s"] == pytest.approx(lead.real, rel=0.10)
    assert side["frequency_hz"] == pytest.approx(abs(lead.imag) / (2 * np.pi), rel=0.10)


def test_a_jackknife_is_a_result_exit_0(fmu_dir, tmp_path):
    r = _run(fmu_dir, tmp_path / "j.csv", "--speed-kmh", "80", "--stop-time", "60")
    assert r.returncode == 0, r.stderr
    assert "verdict: jackknifed at t = " in r.stdout
    side = json.loads((tmp_path / "j.json").read_text())
    assert side["status"] == "terminated" and side["verdict"]["word"] == "jackknifed"
    theta = pd.read_csv(tmp_path / "j.csv")["vehicle.theta_rad"].to_numpy()
    assert np.degrees(np.abs(theta).max()) > 50 and len(theta) < 60001


def test_stable_and_undetermined_words(fmu_dir, tmp_path):
    r = _run(fmu_dir, tmp_path / "s.csv", "--speed-kmh", "30", "--stop-time", "30")
    assert r.returncode == 0 and "verdict: stable (oscillatory): decay rate -" in r.stdout, r.stdout
    r = _run(fmu_dir, tmp_path / "u.csv", "--gust-at", "100", "--stop-time", "10")
    assert r.returncode == 0 and "verdict: undetermined" in r.stdout
    assert "vehicle.gust_force_n: the event at 100 s lies after the stop time 10 s: it never " \
        "acts" in r.stderr


def test_a_mapped_third_party_joint_has_the_standard_columns_in_our_sign(fmu_dir, tmp_path,
                                                                       kv_fmu):
    common = ("--stop-time", "3", "--gust-at", "0.5")
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", kv_fmu,
            "--joint-map", KV_MAP, "--param", "joint.c=5e3", "--param", "joint.k=2e4",
            "--out", tmp_path / "kv.csv", "--units-row", *common)
    assert r.returncode == 0, r.stderr
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
            fmu_dir / "joint_linear.fmu", "--param", "joint.c_nms_per_rad=5e3", "--param",
            "joint.k_nm_per_rad=2e4", "--param", "joint.input_order=1",
            "--out", tmp_path / "lin.csv", *common)
    assert r.returncode == 0, r.stderr
    kv = pd.read_csv(tmp_path / "kv.csv", skiprows=[1])
    units = pd.read_csv(tmp_path / "kv.csv", nrows=1).iloc[0]
    lin = pd.read_csv(tmp_path / "lin.csv")
    for col in ("joint.torque_nm", "joint.theta_rad", "joint.theta_dot_radps"):
        assert col in kv.columns and col in lin.columns
        scale = np.abs(lin[col]).max()
        assert scale > 0
        # the same physics in C and Python, one with a joint map (deg, opposite sign): 1e-9
        np.testing.assert_allclose(kv[col], lin[col], rtol=0, atol=1e-9 * scale, err_msg=col)
    assert units["joint.torque_nm"] == "N.m" and units["joint.theta_rad"] == "rad"
    assert "joint.Mz" in kv.columns                      # the raw variable stays beside it
    side = json.loads((tmp_path / "kv.json").read_text())["columns"]
    assert side["joint.torque_nm"]["source"] == "joint.Mz x -1 (joint map)"


def test_parameters_with_units_on_the_command_line(fmu_dir, tmp_path):
    """One syntax, values through the unit parser; a bad value names the parameter (exit 2)."""
    r = _run(fmu_dir, tmp_path / "t.csv", "--stop-time", "1", "--param",
             "joint.temperature_c=80 degC", "--param", "vehicle.speed0_mps=36 km/h")
    assert r.returncode == 0, r.stderr
    side = json.loads((tmp_path / "t.json").read_text())
    starts = side["configuration"]["components"]
    assert starts["joint"]["start"]["temperature_c"] == 80.0
    assert starts["vehicle"]["start"]["speed0_mps"] == pytest.approx(10.0, rel=1e-15)
    bad = _run(fmu_dir, tmp_path / "b.csv", "--param", "joint.temperature_c=abc")
    assert bad.returncode == 2 and "--param joint.temperature_c: cannot read 'abc'" in bad.stderr
    assert "Traceback" not in bad.stderr and not (tmp_path / "b.csv").exists()
