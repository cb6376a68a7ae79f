"""A supplier's convention the other way round (issue 33, items 1-2): a torque that drives, an
angle scaled the wrong way, θ or θ̇ of the other sign — named in one sentence with its fix,
in every command, and never a crash."""
import json

import numpy as np
import pandas as pd
import pytest

from cosim.bus.conventions import NO_TORQUE_C, NO_TORQUE_K, fit_c_k, joint_problem

from ..util import build_c_fmu, cli

#: the equivalent c, k of our designs (`buscosim linearize --amp-deg 0.1`, empty, 40 km/h)
OURS = {"joint_A": (11277, 11.1), "joint_B": (12618, 31071), "joint_Bhi": (14530, 8.715e5),
        "joint_C": (12941, 19.8), "joint_D": (56619, 1082)}


@pytest.mark.parametrize("name", sorted(OURS))
def test_none_of_our_designs_is_flagged(name):
    assert joint_problem(name, *OURS[name]) is None


def test_a_flipped_torque_names_the_label_the_option_and_the_fixed_map_item():
    found = joint_problem("s3/joint", -5000.0, -2e4, "theta_rad=phi,torque_nm=Mz",
                          "--joint-map-for s3/joint")
    assert found.kind == "drives" and found.warning
    assert found.text.startswith("s3/joint: identified c = -5000 N m s/rad, k = -2e+04 N m/rad")
    assert "add *-1 to torque_nm in --joint-map-for s3/joint (torque_nm=Mz*-1)" in found.text
    again = joint_problem("s3/joint", -5000.0, -2e4, "torque_nm=Mz*-1", "--joint-map")
    assert "drop the *-1 of torque_nm in --joint-map (torque_nm=Mz)" in again.text
    # a pure damper (k ≈ 0): θ̇'s sign alone would do the same, so both are named
    damper = joint_problem("d", -11277.0, 11.1)
    assert damper.kind == "drives" and "(or, if only theta_dot_radps has the other sign" \
        in damper.text


def test_one_input_of_the_other_sign_is_told_apart_from_the_torque():
    assert joint_problem("j", -5000.0, 2e4).kind == "theta_dot sign"
    assert "theta_dot_radps=theta_dot_radps*-1" in joint_problem("j", -5000.0, 2e4).text
    assert joint_problem("j", 5000.0, -2e4).kind == "theta sign"


def test_an_angle_scaled_by_180_over_pi_is_always_wrong_and_the_fix_is_pi_over_180():
    found = joint_problem("s2/joint", 1.52, 6.09, "theta_rad=phi*57.2958")
    assert found.kind == "angle scale"
    assert "3283× too small" in found.text and "theta_rad=phi*0.01745329" in found.text
    # whatever c, k came out: the map itself is the mistake
    assert joint_problem("s2/joint", 87.0, 349.0, "theta_rad=phi*57.2958").kind == "angle scale"


def test_a_joint_that_resists_nothing_is_a_warning_with_a_map_and_a_note_without():
    mapped = joint_problem("s1", 0.5 * NO_TORQUE_C, 0.5 * NO_TORQUE_K, "torque_nm=Mz*0.001")
    assert mapped.kind == "no torque" and mapped.warning and "torque_nm=Mz*0.001" in mapped.text
    # joint_linear at its defaults (c = k = 0) is the paper's undamped bus: no false alarm
    plain = joint_problem("joint_linear", 0.0, 0.0)
    assert plain.kind == "no torque" and not plain.warning and "undamped bus" in plain.text


def test_fit_c_k_recovers_a_kelvin_voigt_law():
    t = np.linspace(0, 10, 2001)
    theta, theta_dot = 0.01 * np.sin(2 * t) * np.exp(-0.1 * t), None
    theta_dot = np.gradient(theta, t)
    c, k = fit_c_k(theta, theta_dot, 5000 * theta_dot + 2e4 * theta)
    # an exact linear law on the same samples: least squares returns it to rounding
    assert (c, k) == (pytest.approx(5000, rel=1e-9), pytest.approx(2e4, rel=1e-9))
    assert all(np.isnan(fit_c_k(np.zeros(5), np.zeros(5), np.zeros(5))))


@pytest.fixture(scope="module")
def modelica(tmp_path_factory):
    return build_c_fmu(tmp_path_factory.mktemp("conv"), "modelica_joint")


FLIPPED = ("--joint-map", "torque_nm=torque_nm*-1", "--param", "joint.c=5000",
           "--param", "joint.k=20000")


def test_run_warns_of_a_driving_joint_and_records_the_mapped_torque(fmu_dir, modelica, tmp_path):
    """A map of a variable that has the standard name (torque_nm=torque_nm*-1) records the
    mapped torque under joint.torque_nm (it once recursed forever while plotting)."""
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", modelica, *FLIPPED,
            "--stop-time", "8", "--gust-at", "1", "--out", tmp_path / "r.csv",
            "--plot", tmp_path / "r.png", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "warning: modelica_joint.fmu: identified c = " in r.stderr
    assert "drop the *-1 of torque_nm in --joint-map (torque_nm=torque_nm)" in r.stderr
    d = pd.read_csv(tmp_path / "r.csv")
    c, k = fit_c_k(d["vehicle.theta_rad"], d["vehicle.theta_dot_radps"], d["joint.torque_nm"])
    # the FMU's law is M = c s + k (θ + s h) on inputs held over a step of h = 1 ms: the fit
    # of the mapped (negated) torque is -c, -k to within k h / c = 0.4 %
    assert c == pytest.approx(-5000, rel=1e-2) and k == pytest.approx(-2e4, rel=1e-2)
    side = json.loads((tmp_path / "r.json").read_text())
    assert "drives the articulation" in side["joint_check"]
    assert (tmp_path / "r.png").stat().st_size > 0


def test_linearize_and_map_from_a_driving_joint_warn_and_still_answer(modelica, tmp_path):
    r = cli("linearize", "--joint", modelica, "--joint-map", "torque_nm=torque_nm*-1",
            "--param", "c=5000", "--param", "k=20000", "--freq", "0.185", "--amp-deg", "0.1",
            "--json", tmp_path / "lin.json", "--quiet")
    assert r.returncode == 0, r.stderr
    lin = json.loads((tmp_path / "lin.json").read_text())
    assert lin["c_nms_per_rad"] < 0 and "drives the articulation" in lin["joint_check"]
    assert "warning: " in r.stderr
    m = cli("map", "--from", tmp_path / "lin.json", "--csv", tmp_path / "m.csv",
            "--v0", "0:150:31", "--c3", "100e3:200e3:5")
    assert m.returncode == 0, m.stderr               # once: "c = -4999.99… must be >= 0"
    assert "drives the articulation" in m.stderr
    assert len(pd.read_csv(tmp_path / "m.csv")) > 0


def test_compare_flags_the_driving_supplier_and_reports_every_other(fmu_dir, modelica, tmp_path):
    """Once `compare` ran every case, then died on c < 0 with no summary and no report."""
    r = cli("compare", "--no-step-check", modelica, fmu_dir / "joint_linear.fmu",
            "--joint-map-for", "modelica_joint=torque_nm=torque_nm*-1",
            "--param", "modelica_joint.c=5000", "--param", "modelica_joint.k=20000",
            "--loads", "empty", "--speeds-kmh", "40", "--stop-time", "18",
            "--vehicle", fmu_dir / "vehicle.fmu", "--jobs", "1", "--quiet",
            "--out", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    assert "warning: modelica_joint: identified c = -" in r.stderr
    assert "note: joint_linear:" in r.stderr            # c = k = 0 without a map: no alarm
    rows = pd.read_csv(tmp_path / "cmp" / "summary.csv").set_index("design")
    assert "drives the articulation" in rows.loc["modelica_joint", "joint_check"]
    assert pd.isna(rows.loc["joint_linear", "joint_check"])
    assert rows.loc["modelica_joint", "v_crit_kmh"] > 0          # the map of what it does
    report = (tmp_path / "cmp" / "report.md").read_text().splitlines()
    assert report[2].startswith("**Check the joint map:** modelica_joint")
    assert "`torque_nm=torque_nm`" in report[2]         # code: its '*' is no emphasis
    assert not any("Check the joint map:** joint_linear" in line for line in report)
    assert any(line.startswith("| modelica_joint ⚠ check the joint map") for line in report)


@pytest.mark.parametrize("text, fix", [
    ("theta_rad=phi;torque_nm=Mz", "separated by ',' (not ';')"),
    ("theta_rad=phi/57.2958", "write theta_rad=phi*0.0174533"),
    ("torque_nm=-Mz", "write torque_nm=Mz*-1"),
    ("torque_nm=Mz*x", "scale 'x' is not a number"),
    ("torque_nm=Mz,torque_nm=M", "torque_nm is mapped twice"),
    ("torq=Mz", "unknown standard name 'torq'"),
])
def test_a_joint_map_mistake_is_named_with_its_fix_and_the_syntax(text, fix):
    from cosim.bus.interface import JOINT_MAP_SYNTAX, parse_joint_map
    from cosim.master.errors import ConfigError
    with pytest.raises(ConfigError) as exc:
        parse_joint_map(text)
    assert fix in str(exc.value) and JOINT_MAP_SYNTAX in str(exc.value)


def test_a_large_motion_of_our_own_joint_is_no_convention_alarm(fmu_dir, tmp_path):
    """Joint A, full, 90 km/h, a 5 kN gust: θ grows to the jackknife through the relief valves
    and the end stop; a straight-line fit of the whole trace read them as a negative stiffness
    ('add *-1 to theta_rad', issue 41). The check reads the small-amplitude part: silent."""
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_A.fmu",
            "--load", "full", "--speed-kmh", "90", "--gust-n", "5000",
            "--out", tmp_path / "a.csv", "--quiet")
    assert r.returncode == 0 and "verdict: jackknifed" in r.stdout, r.stderr
    assert "warning:" not in r.stderr and "theta_rad" not in r.stderr, r.stderr
    assert json.loads((tmp_path / "a.json").read_text())["joint_check"] is None


def test_a_trace_that_never_is_small_is_a_nonlinearity_not_a_sign():
    """No sample of the linear range after the gust: a note naming the nonlinearity and the
    peak, never a sign (the fit of the large motion says 'negative stiffness' here)."""
    from cosim.analysis.verdict_run import joint_check_on
    t = np.arange(0.0, 20.0, 1e-3)
    theta = np.radians(30.0) * np.sin(2 * np.pi * 0.2 * t)           # ±30°, never small
    rate = np.gradient(theta, t)
    torque = 2e4 * np.tanh(rate / 0.05) - 5e5 * theta              # relief + a soft end
    data = {"time_s": t, "vehicle.theta_rad": theta, "vehicle.theta_dot_radps": rate,
            "joint.torque_nm": torque}
    c, k = fit_c_k(theta[t >= 1], rate[t >= 1], torque[t >= 1])
    assert joint_problem("x.fmu", c, k).kind == "theta sign"          # what the old fit said
    found = joint_check_on(data, 1.0, "x.fmu")
    assert found.kind == "nonlinear" and not found.warning
    assert "left the linear range (|θ| up to 30.00°" in found.text


def test_a_run_too_short_after_its_gust_has_no_check_rather_than_a_false_one():
    """The gust after the stop time, or too few samples after it, none large: nothing to
    judge (it said "left the linear range (|θ| up to 0.00°, beyond 1°…)")."""
    from cosim.analysis.verdict_run import joint_check_on
    t = np.arange(0.0, 1.0, 1e-3)
    theta = 1e-4 * np.sin(2 * np.pi * t)
    data = {"time_s": t, "vehicle.theta_rad": theta, "vehicle.theta_dot_radps":
            np.gradient(theta, t), "joint.torque_nm": 1e4 * theta}
    assert joint_check_on(data, 5.0, "x.fmu") is None           # the gust never acted
    assert joint_check_on(data, 0.9, "x.fmu") is None           # 100 samples after it
