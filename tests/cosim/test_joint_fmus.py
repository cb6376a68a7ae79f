"""Joint FMUs driven through fmpy as black boxes: validity, small-signal stiffness, errors."""
import math
import subprocess
import sys

import pytest

from cosim.errors import ModelError
from cosim.identify import identify
from joint_model import Circuit, Settings, load_design, shipped_designs
from joint_model.smallsignal import dynamic_stiffness

SPEED = 50 / 3.6


def test_built_fmus_validate(fmu_dir):
    from fmpy.validation import validate_fmu
    names = sorted(p.name for p in fmu_dir.glob("*.fmu"))
    assert {f"joint_{d}.fmu" for d in shipped_designs()} | {"joint_linear.fmu"} <= set(names)
    for p in fmu_dir.glob("*.fmu"):
        assert validate_fmu(str(p)) == [], p.name


@pytest.mark.slow
@pytest.mark.parametrize("name", shipped_designs())
def test_small_signal_matches_closed_form(joint_driver, name):
    """k(f), c(f) identified through fmpy within 1 % (of |K|) of the spec's closed form."""
    drv = joint_driver(name)
    circuit = Circuit(load_design(name), Settings(friction_scale=0.0))
    for f in (0.05, 0.5, 2.0, 10.0):
        res = identify(drv, f, speed_mps=SPEED)
        K = dynamic_stiffness(circuit, f, SPEED)
        got = complex(res.k_nm_per_rad, 2 * math.pi * f * res.c_nms_per_rad)
        assert abs(got - K) / abs(K) <= 0.01, (name, f, got, K)
        assert res.residual < 0.05


def test_linear_joint_identified_within_half_percent(fmu_dir):
    from cosim.jointdrive import JointDriver
    drv = JointDriver(fmu_dir / "joint_linear.fmu",
                      parameters={"c_nms_per_rad": 7e3, "k_nm_per_rad": 2.5e5})
    for f in (0.05, 0.5, 2.0, 10.0):
        res = identify(drv, f)
        assert res.k_nm_per_rad == pytest.approx(2.5e5, rel=5e-3)
        assert res.c_nms_per_rad == pytest.approx(7e3, rel=5e-3)


def test_nan_input_gives_fmi_error(joint_driver):
    drv = joint_driver("B")
    drv.start(0.0, SPEED)
    with pytest.raises(ModelError, match="discard|error"):
        drv.step(float("nan"), 0.0, SPEED, 1e-3)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], capture_output=True,
                          text=True, timeout=600)


def test_characteristic_cli_shapes(fmu_dir, tmp_path):
    """Mode 1 (A): plateau, no zero crossing at θ = 0; mode 2 (B): slope k through (0, c s)."""
    import csv
    rows = {}
    for name in ("A", "B"):
        out = tmp_path / f"{name}.csv"
        r = _cli("characteristic", "--fmu", str(fmu_dir / f"joint_{name}.fmu"), "--s", "0.1",
                 "--theta-max-deg", "10", "--protocol", "ramp", "--csv", str(out),
                 "--plot", str(tmp_path / f"{name}.png"))
        assert r.returncode == 0, r.stderr
        rows[name] = [(float(a["s_radps"]), float(a["theta_rad"]), float(a["torque_nm"]))
                      for a in csv.DictReader(out.open())]
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
    pos = [(th, m) for s, th, m in rows["A"] if s > 0 and th > math.radians(1)]
    assert all(m > 0 for _, m in pos)
    assert max(m for _, m in pos) / min(m for _, m in pos) < 1.3           # plateau
    pos_b = [(th, m) for s, th, m in rows["B"] if s > 0 and th > math.radians(2)]
    slope = (pos_b[-1][1] - pos_b[0][1]) / (pos_b[-1][0] - pos_b[0][0])
    assert 2.5e4 < slope < 4.5e4                                           # k ≈ 3.1e4 N m/rad


def test_characteristic_cli_errors(fmu_dir, tmp_path):
    r = _cli("characteristic", "--fmu", str(tmp_path / "missing.fmu"))
    assert r.returncode == 2 and "no such FMU" in r.stderr
    r = _cli("characteristic", "--fmu", str(fmu_dir / "joint_A.fmu"), "--joint-map", "torque_nm=Mz")
    assert r.returncode == 2 and "no variable 'Mz'" in r.stderr
