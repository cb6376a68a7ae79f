"""Values of bus runs (fast suite): sample times, the monolithic reference, coupling sign, system files.

Every run here is a `buscosim run` in a fresh process (PythonFMU FMUs) of a few seconds.
"""
import numpy as np
import pandas as pd
import pytest

from cosim.analysis.reference import monolithic
from vehicle_model import load_case

from ..util import cli

C, K = 4e3, 1e4          # a linear joint with a well-damped critical mode (empty, 40 km/h)
STOP_S, GUST_AT_S = 6.0, 1.0


def _linear_run(fmu_dir, out, step="1e-3", *extra):
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
            fmu_dir / "joint_linear.fmu", "--load", "empty", "--speed-kmh", 40, "--stop-time",
            STOP_S, "--step", step, "--gust-at", GUST_AT_S, "--param", f"joint.c_nms_per_rad={C}",
            "--param", f"joint.k_nm_per_rad={K}", "--out", out, *extra)
    assert r.returncode == 0, r.stderr
    return pd.read_csv(out)


@pytest.fixture(scope="module")
def reference():
    t = np.arange(6001) * 1e-3
    return t, monolithic(load_case("empty"), 40 / 3.6, C, K, 1000.0, GUST_AT_S, 0.2, t)[:, 3]


@pytest.fixture(scope="module")
def runs(fmu_dir, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("values")
    return {"hold": _linear_run(fmu_dir, tmp / "hold.csv"),
            "extrapolate": _linear_run(fmu_dir, tmp / "extra.csv", "1e-3", "--extrapolate")}


def test_sample_times_are_t0_plus_k_h_exactly(runs):
    """docs/system-files.md "Time, samples": t_k = t0 + k·h from the integer step count, written %.12g."""
    t = runs["hold"]["time_s"].to_numpy()
    k = np.arange(len(t))
    assert len(t) == 6001
    expected = np.array([float(f"{x:.12g}") for x in 0.0 + k * 1e-3])
    assert np.array_equal(t, expected)


def test_runs_match_the_monolithic_reference(runs, reference):
    """Max |θ − θ_ref| / max |θ_ref| over 6 s at h = 1 ms.

    Measured on the 2-core dev machine (tests/cosim/bus/test_cosim_accuracy.py prints the
    table): hold 1.47e-4, extrapolation 1.45e-7. Bounds: 3.4x and 6.9x above them.
    """
    t, ref = reference
    scale = np.abs(ref).max()
    err = {name: np.abs(df["vehicle.theta_rad"].to_numpy() - ref).max() / scale
           for name, df in runs.items()}
    assert err["hold"] < 5e-4, err
    assert err["extrapolate"] < 1e-6, err
    # extrapolating the torque to the step midpoint must beat holding it by far (1000x measured)
    assert err["extrapolate"] * 100 < err["hold"], err


def test_a_stiff_joint_restores_the_articulation(fmu_dir, tmp_path):
    """θ0 = 3° with k = 1e6 N m/rad: the resisting torque turns the trailer back (M = k θ
    enters the θ equation as −M); with the wrong sign θ would run away."""
    out = tmp_path / "sign.csv"
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
            fmu_dir / "joint_linear.fmu", "--stop-time", "0.2", "--gust-n", "0",
            "--param", "vehicle.theta0_rad=3 deg", "--param", "joint.k_nm_per_rad=1e6",
            "--param", "joint.c_nms_per_rad=0", "--out", out)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    theta, torque = df["vehicle.theta_rad"].to_numpy(), df["joint.torque_nm"].to_numpy()
    assert theta[0] == pytest.approx(np.radians(3.0), rel=1e-12)
    assert torque[1] > 0                                  # resisting: same sign as θ
    assert (df["vehicle.theta_dot_radps"].to_numpy()[1:50] < 0).all()   # turning back
    assert theta[-1] < 0.8 * theta[0]                   # 0.58 theta0 after 0.2 s (measured)


def test_a_system_file_of_the_default_bus_runs_like_the_default(fmu_dir, tmp_path):
    """The default bus system written as a TOML file gives the same columns, bit for bit."""
    default = tmp_path / "default.csv"
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
            fmu_dir / "joint_A.fmu", "--stop-time", "2", "--gust-at", "0.5", "--out", default)
    assert r.returncode == 0, r.stderr
    sys_file = tmp_path / "bus.toml"
    sys_file.write_text(f'''
record = ["vehicle.theta_rad", "vehicle.yaw_rate_radps", "vehicle.gust_force_n",
          "joint.torque_nm", "joint.p_x_pa"]
connections = [{{ from = "vehicle.theta_rad", to = "joint.theta_rad", extrapolate = false }},
               {{ from = "vehicle.theta_dot_radps", to = "joint.theta_dot_radps", extrapolate = false }},
               {{ from = "vehicle.speed_mps", to = "joint.speed_mps", extrapolate = false }},
               "joint.torque_nm -> vehicle.joint_torque_nm"]
[experiment]
stop_s = 2.0
step_s = 1e-3
[components.vehicle]
fmu = "{fmu_dir / 'vehicle.fmu'}"
start = {{ load_case = "empty", speed0_mps = {40 / 3.6!r} }}
[components.joint]
fmu = "{fmu_dir / 'joint_A.fmu'}"
[[events]]
type = "gust"
start_s = 0.5
duration_s = 0.2
force_n = 1000.0
''')
    r = cli("run", "--system", sys_file, "--out", tmp_path / "sys.csv", "--quiet")
    assert r.returncode == 0, r.stderr
    a, b = pd.read_csv(default), pd.read_csv(tmp_path / "sys.csv")
    assert list(b.columns) == ["time_s", "vehicle.theta_rad", "vehicle.yaw_rate_radps",
                               "vehicle.gust_force_n", "joint.torque_nm", "joint.p_x_pa"]
    assert b["vehicle.theta_rad"].abs().max() > 1e-4
    for col in b.columns:
        assert np.array_equal(a[col].to_numpy(), b[col].to_numpy()), col
