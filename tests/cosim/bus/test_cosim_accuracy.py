"""Co-simulation against references: the monolithic ODE and the linear model's eigenvalues."""
import numpy as np
import pandas as pd
import pytest

from cosim.analysis.reference import monolithic
from cosim.analysis.stability import MapCase, eigenvalues
from cosim.analysis.verdict import verdict
from vehicle_model import load_case

from ..util import cli

C, K = 4e3, 1e4


def _cosim(fmu_dir, out, load, v_kmh, stop, step, gust_at, *extra):
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
            fmu_dir / "joint_linear.fmu", "--load", load, "--speed-kmh", v_kmh, "--stop-time",
            stop, "--step", step, "--gust-at", gust_at, "--param", f"joint.c_nms_per_rad={C}",
            "--param", f"joint.k_nm_per_rad={K}", "--out", out, *extra)
    assert r.returncode == 0, r.stderr
    return pd.read_csv(out)


@pytest.mark.slow
def test_error_falls_with_step_size(fmu_dir, tmp_path, capsys):
    """Max |θ_cosim − θ_ref| over 6 s for h = 4, 2, 1, 0.5 ms, with and without extrapolation."""
    p, v = load_case("empty"), 40 / 3.6
    t = np.linspace(0, 6, 6001)
    ref = monolithic(p, v, C, K, 1000.0, 1.0, 0.2, t)[:, 3]
    scale = np.abs(ref).max()
    table = {}
    for extra in ((), ("--extrapolate",)):
        errs = []
        for h in (4e-3, 2e-3, 1e-3, 0.5e-3):
            df = _cosim(fmu_dir, tmp_path / "e.csv", "empty", 40, 6, h, 1.0, *extra)
            theta = np.interp(t, df["time_s"], df["vehicle.theta_rad"])
            errs.append(np.abs(theta - ref).max() / scale)
        table["extrapolate" if extra else "hold"] = errs
    # measured (2-core dev machine), h = 4/2/1/0.5 ms:
    #   hold         5.91e-04 2.94e-04 1.47e-04 7.33e-05   (order 1.00)
    #   extrapolate  9.12e-06 2.29e-06 1.45e-07 3.63e-08   (order 2.0, 4.0, 2.0)
    orders = {name: np.log2(np.array(e[:-1]) / np.array(e[1:])) for name, e in table.items()}
    assert np.all(np.abs(orders["hold"] - 1.0) <= 0.2), orders     # a one-step hold: first order
    assert np.all(orders["extrapolate"] >= 1.8), orders             # midpoint estimate: second
    assert table["extrapolate"][2] * 100 < table["hold"][2], table  # at 1 ms: >= 100x better
    with capsys.disabled():
        print("\nrelative max error of theta vs monolithic, h = 4/2/1/0.5 ms:")
        for name, errs in table.items():
            print(f"  {name:12s} " + " ".join(f"{e:.2e}" for e in errs))


@pytest.mark.slow
@pytest.mark.parametrize("load, v_kmh", [("empty", 30), ("empty", 48), ("full", 25), ("full", 40)])
def test_decay_or_growth_matches_least_stable_eigenvalue(fmu_dir, tmp_path, load, v_kmh):
    """Linear joint with c = k = 0: θ(t) after a gust follows the critical mode within 5 %."""
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
            fmu_dir / "joint_linear.fmu", "--load", load, "--speed-kmh", v_kmh, "--stop-time", 40,
            "--gust-at", 1.0, "--gust-n", 200, "--out", tmp_path / "g.csv")
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(tmp_path / "g.csv")
    lead = eigenvalues(MapCase(load_case(load)), v_kmh)[0]
    got = verdict(df["time_s"], df["vehicle.theta_rad"], t_from=8.0)
    assert got.growth_rate_per_s == pytest.approx(lead.real, rel=0.05)
    assert got.frequency_hz == pytest.approx(abs(lead.imag) / (2 * np.pi), rel=0.05)
    assert got.word == ("unstable" if lead.real > 0 else "stable") and got.mode == "oscillatory"
