"""Is the step small enough? (issue 35): the bus's growth rate against the eigenvalue at
4, 2, 1, 0.5 ms, Richardson's estimate, and the check's words on the command line."""
import json

import numpy as np
import pandas as pd
import pytest

from cosim.analysis.step_check import StepCheck, coupling_order
from cosim.analysis.cases import build_case
from cosim.analysis.stability import eigenvalues

from ..util import cli

C, K, SPEED_KMH = 5000.0, 20000.0, 60.0


def _sigma(fmu_dir, h_s: float) -> float:
    from cosim.analysis.verdict_run import run_with_verdict
    from cosim.bus.system import RunOptions
    opts = RunOptions(joint_fmu=str(fmu_dir / "joint_linear.fmu"),
                      vehicle_fmu=str(fmu_dir / "vehicle.fmu"), speed_mps=SPEED_KMH / 3.6,
                      stop_s=32.0, step_s=h_s,
                      params=(f"joint.c_nms_per_rad={C}", f"joint.k_nm_per_rad={K}"))
    return run_with_verdict(opts).verdict.growth_rate_per_s


def test_the_coupling_is_first_order_and_richardson_removes_it(fmu_dir):
    """The linear joint, empty, 60 km/h: σ of the co-simulated bus tends to the eigenvalue's
    real part as h -> 0, first order (Gauss-Seidel holds inputs over a step); Richardson's
    estimate from 4 and 2 ms is closer than the 2 ms value by more than 2 (measured 2.5:
    what is left, 4e-5 1/s, is the σ fit's own bias on the nonlinear vehicle, the h -> 0
    limit of the co-simulated σ, 0.08 % of σ)."""
    lam = eigenvalues(build_case("empty", C, K), SPEED_KMH)[0].real
    s4, s2, s1, s05 = (_sigma(fmu_dir, h) for h in (4e-3, 2e-3, 1e-3, 5e-4))
    order = np.log2((s4 - s2) / (s2 - s1))
    assert 0.8 < order < 1.25, order                       # measured 1.0
    assert abs(s05 - lam) < abs(s1 - lam) < abs(s2 - lam) < abs(s4 - lam)
    p = coupling_order("gauss-seidel", False)
    richardson = s2 + (s2 - s4) / (2 ** p - 1)
    assert abs(richardson - lam) < abs(s2 - lam) / 2


def test_the_check_s_words_suggestion_and_flip():
    fine = StepCheck(1e-3, 1, {"growth_rate_per_s": 0.0510}, {"growth_rate_per_s": 0.05103},
                     "unstable", "unstable")
    assert fine.fine and fine.sentence() == "step fine (σ changes 0.06% from 1 ms to 0.5 ms)"
    assert fine.extrapolated["growth_rate_per_s"] == pytest.approx(0.05106, rel=1e-12)
    coarse = StepCheck(64e-3, 1, {"growth_rate_per_s": 0.0467}, {"growth_rate_per_s": 0.0489},
                       "unstable", "unstable")
    # 4.5 % at 64 ms, first order: 1 % needs 64 ms x 0.01/0.045 = 14 ms -> 8 ms on the grid
    assert not coarse.fine and coarse.suggested_step_s() == pytest.approx(8e-3)
    assert coarse.sentence().startswith("**step too coarse**: σ changes 4.50% from 64 ms")
    flip = StepCheck(1e-3, 1, {"growth_rate_per_s": 0.004}, {"growth_rate_per_s": -0.0041},
                     "unstable", "stable")
    # near zero σ has no relative scale: its change counts against 0.01 1/s (marginal)
    assert flip.changes["growth_rate_per_s"] == pytest.approx(0.81, rel=1e-9)
    assert flip.flipped and "the verdict flips from unstable to stable" in flip.sentence()


def _run(fmu_dir, tmp_path, name, *extra):
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_linear.fmu",
            "--param", f"joint.c_nms_per_rad={C}", "--param", f"joint.k_nm_per_rad={K}",
            "--speed-kmh", SPEED_KMH, "--stop-time", "32", "--out", tmp_path / f"{name}.csv",
            "--quiet", *extra)
    assert r.returncode == 0, r.stderr
    return r, json.loads((tmp_path / f"{name}.json").read_text())


def test_64_ms_is_too_coarse_1_ms_is_fine_and_auto_finds_a_step(fmu_dir, tmp_path):
    r, side = _run(fmu_dir, tmp_path, "c", "--step", "0.064", "--step-check")
    check = side["step_check"]
    assert "step check: **step too coarse**: σ changes" in r.stdout and not check["fine"]
    # the measurement: σ 0.0467 at 64 ms, 0.0489 at 32 ms (4.5 %); 30 % tolerance
    assert check["changes"]["growth_rate_per_s"] == pytest.approx(0.045, rel=0.3)
    r, side = _run(fmu_dir, tmp_path, "f", "--step-check")
    assert "step check: step fine (σ changes" in r.stdout and side["step_check"]["fine"]
    hyd = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_A.fmu",
              "--stop-time", "20", "--step-check", "--out", tmp_path / "h.csv", "--quiet")
    assert hyd.returncode == 0, hyd.stderr
    changes = json.loads((tmp_path / "h.json").read_text())["step_check"]["changes"]
    assert "peak_pressure_bar" in changes          # a hydraulic joint's line pressures
    r, side = _run(fmu_dir, tmp_path, "a", "--step", "auto", "--step-tolerance", "0.05%")
    auto = side["step_auto"]
    assert auto["chosen_step_s"] == 5e-4 and [c["fine"] for c in auto["checks"]] == [False, True]
    assert side["configuration"]["experiment"]["step_s"] == 5e-4


def test_a_step_check_of_a_system_file_is_refused(tmp_path):
    (tmp_path / "s.toml").write_text("[experiment]\nstop_s = 1.0\n")
    r = cli("run", "--system", tmp_path / "s.toml", "--step-check", "--out", tmp_path / "x.csv")
    assert r.returncode == 2 and "not with --system" in r.stderr


def test_compare_step_check_fills_the_summary_and_the_report_s_first_lines(fmu_dir, tmp_path):
    import csv
    out = tmp_path / "cmp"
    r = cli("compare", fmu_dir / "joint_linear.fmu", "--vehicle", fmu_dir / "vehicle.fmu",
            "--param", f"joint_linear.c_nms_per_rad={C}", "--param",
            f"joint_linear.k_nm_per_rad={K}", "--loads", "empty", "--speeds-kmh", "60",
            "--stop-time", "20", "--out", out, "--quiet")       # the check is compare's default
    assert r.returncode == 0, r.stderr
    row = next(csv.DictReader((out / "summary.csv").open()))
    assert row["step_fine"] == "True" and row["step_check"].startswith("step fine (σ changes")
    # Richardson's σ beside the 1 ms one: first order, σ(h/2) + (σ(h/2) - σ(h)); rtol 1e-12
    # for the CSV's 17 digits
    s1, s05 = float(row["growth_rate_per_s"]), float(row["sigma_half_step_per_s"])
    assert float(row["sigma_extrapolated_per_s"]) == pytest.approx(2 * s05 - s1, rel=1e-12)
    first = (out / "report.md").read_text().split("## Summary")[0]
    assert "**Step check:** all 1 gust cases step fine at 1 ms" in first


def test_a_coarse_case_is_named_first_in_the_report():
    from cosim.studies.compare.report import step_check_lines
    rows = [dict(design="s1/joint", load="full", speed_kmh=60.0, step_fine=False,
                 step_check="**step too coarse**: σ changes 40.00% from 1 ms to 0.5 ms"),
            dict(design="s2/joint", load="full", speed_kmh=60.0, step_fine=True,
                 step_check="step fine (σ changes 0.10% from 1 ms to 0.5 ms)")]
    text = step_check_lines(rows)
    assert "s1/joint, full, 60 km/h: **step too coarse**: σ changes 40.00%" in text
    assert "s2/joint" not in text


def test_a_joint_whose_own_step_is_too_coarse_fails_the_check_and_auto_finds_its_step(
        tmp_path, fmu_dir):
    """tests/data/stiff_joint: one explicit Euler step of a 0.45 ms lag per communication
    step; at 1 ms it is unstable (the run jackknifes), at 0.5 ms fine."""
    from ..util import build_c_fmu
    joint = build_c_fmu(tmp_path, "stiff_joint")
    common = ("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", joint, "--stop-time", "32",
              "--quiet")
    r = cli(*common, "--step-check", "--out", tmp_path / "c.csv")
    assert "step check: **step too coarse**" in r.stdout, r.stdout
    assert "the verdict flips from jackknifed to stable — use --step 0.5 ms and check again" \
        in r.stdout
    a = cli(*common, "--step", "auto", "--out", tmp_path / "a.csv")
    assert a.returncode == 0 and "--step auto: 0.5 ms" in a.stderr, a.stderr
    side = json.loads((tmp_path / "a.json").read_text())
    assert side["step_auto"]["chosen_step_s"] == 5e-4 and side["step_check"]["fine"]
    assert "verdict: stable" in a.stdout


def test_an_fmu_that_takes_only_its_own_step_limits_auto_and_refuses_a_check(fmu_dir,
                                                                           tmp_path):
    """canHandleVariableCommunicationStepSize false with a default step of 1 ms: --step auto
    stays at 1 ms and says why; --step-check at 1 ms cannot run 0.5 ms (exit 2, nothing run)."""
    from ..util import rewrite_fmu
    fixed = rewrite_fmu(fmu_dir / "joint_linear.fmu", tmp_path / "fixed.fmu", lambda n, d: d.replace(
        b'canHandleVariableCommunicationStepSize="true"',
        b'canHandleVariableCommunicationStepSize="false"') if n == "modelDescription.xml" else d)
    common = ("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fixed, "--stop-time", "10",
              "--quiet")
    a = cli(*common, "--step", "auto", "--out", tmp_path / "a.csv")
    assert a.returncode == 0, a.stderr
    assert "--step auto: 1 ms (fixed.fmu takes multiples of its own step 0.001 s" in a.stderr
    c = cli(*common, "--step-check", "--out", tmp_path / "c.csv")
    assert c.returncode == 2 and "check at --step 0.002" in c.stderr
    assert not (tmp_path / "c.csv").exists()


def test_richardson_only_in_the_asymptotic_range():
    """Two stable σ (−0.48 at 1 ms, −0.16 at 0.5 ms) are not in the asymptotic range: no
    h → 0 estimate (it was +0.163: an invented instability), the sentence says so."""
    far = StepCheck(1e-3, 1, {"growth_rate_per_s": -0.48}, {"growth_rate_per_s": -0.16},
                    "stable", "stable")
    assert not far.asymptotic("growth_rate_per_s") and "growth_rate_per_s" not in far.extrapolated
    assert "σ not in the asymptotic range of the step (no h → 0 estimate)" in far.sentence()
    assert far.as_dict()["not_asymptotic"] == ["growth_rate_per_s"]
    # of one sign and within 50 %: the estimate, and it keeps the sign
    near = StepCheck(1e-3, 1, {"growth_rate_per_s": -0.30}, {"growth_rate_per_s": -0.21},
                     "stable", "stable")
    assert near.asymptotic("growth_rate_per_s")
    assert near.extrapolated["growth_rate_per_s"] == pytest.approx(-0.12, rel=1e-12)
    # two signs are never in the asymptotic range, however close
    assert not StepCheck(1e-3, 1, {"growth_rate_per_s": 1e-4}, {"growth_rate_per_s": -1e-4},
                         "unstable", "stable").asymptotic("growth_rate_per_s")


def test_the_same_jackknife_at_both_steps_needs_no_step_advice():
    """joint_C, front_empty_trailer_full, 80 km/h jackknifes at 1 ms and at 0.5 ms: the peak
    torque's change is the jackknife's, not the step's (issue 41)."""
    check = StepCheck(1e-3, 1, {"peak_torque_nm": 1.0e5}, {"peak_torque_nm": 1.4e5},
                      "jackknifed", "jackknifed")
    assert check.fine and check.same_jackknife
    assert check.sentence().startswith("step fine (jackknifed at 1 ms and at 0.5 ms")
    assert "use --step" not in check.sentence()


@pytest.mark.slow          # 35 s: PythonFMU runs, a process each
def test_a_pythonfmu_joint_gets_its_half_step_run_in_a_fresh_process(tmp_path):
    """A PythonFMU joint allows one instance per process: run --step-check, --step auto and
    compare's default step check run h/2 in a fresh process, never an error (issue 41: every
    gust case failed with 'run it in a new process' while the report said 'step fine')."""
    from cosim.bus.build import build_linear_joint, build_vehicle
    joint = build_linear_joint(tmp_path, backend="pythonfmu")
    vehicle = build_vehicle(tmp_path)
    common = ("--vehicle", vehicle, "--stop-time", "20", "--quiet")
    params = ("--param", "joint.c_nms_per_rad=5000", "--param", "joint.k_nm_per_rad=20000")
    r = cli("run", "--joint", joint, *params, *common, "--step-check", "--out", tmp_path / "r.csv")
    assert r.returncode == 0, r.stderr
    assert "verdict: stable (oscillatory)" in r.stdout and "step check: step fine" in r.stdout
    a = cli("run", "--joint", joint, *params, *common, "--step", "auto", "--out", tmp_path / "a.csv")
    assert a.returncode == 0 and "--step auto: 1 ms" in a.stderr, a.stderr
    c = cli("compare", joint, "--param", "joint_linear.c_nms_per_rad=5000", "--loads", "empty",
            "--speeds-kmh", "40", *common, "--out", tmp_path / "cmp")
    assert c.returncode == 0, c.stderr
    row = pd.read_csv(tmp_path / "cmp" / "summary.csv").iloc[0]
    assert row["status"] == "ok" and row["step_fine"] and row["verdict"] == "stable", row
    assert "all 1 gust cases step fine" in (tmp_path / "cmp" / "report.md").read_text()


def test_the_api_checks_and_chooses_the_step_as_the_cli_does(fmu_dir, tmp_path):
    """`cosim.run_bus(step_check=True)` at 64 ms: the coarse step is a BuscosimWarning and
    the outcome's check; `step_s="auto"` chooses the step the CLI chooses (the truth: the
    same case's `buscosim run --step auto`, above: 0.5 ms at 0.05 %)."""
    import warnings

    import cosim
    from cosim.master import BuscosimWarning, ConfigError
    common = dict(joint_fmu=str(fmu_dir / "joint_linear.fmu"),
                  vehicle_fmu=str(fmu_dir / "vehicle.fmu"), speed_mps=SPEED_KMH / 3.6,
                  stop_s=32.0, params=(f"joint.c_nms_per_rad={C}", f"joint.k_nm_per_rad={K}"))
    with pytest.warns(BuscosimWarning, match=r"step check: \*\*step too coarse\*\*"):
        coarse = cosim.run_bus(step_s=0.064, step_check=True, **common)
    assert not coarse.step_check.fine and coarse.step_check.step_s == 0.064
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BuscosimWarning)
        auto = cosim.run_bus(step_s="auto", step_tolerance=0.0005, csv_path=tmp_path / "a.csv",
                             **common)
    side = json.loads((tmp_path / "a.json").read_text())
    assert side["step_auto"]["chosen_step_s"] == 5e-4 and auto.step_check.fine
    assert side["configuration"]["experiment"]["step_s"] == 5e-4
    assert any(n.startswith("--step auto: 0.5 ms") for n in auto.notices)
    with pytest.raises(ConfigError, match="step tolerance"):
        cosim.run_bus(step_check=True, step_tolerance=2.0, **common)


def test_an_interrupted_step_check_loses_nothing_of_the_run(fmu_dir, tmp_path, monkeypatch):
    """A Ctrl-C in the run at h/2 (a KeyboardInterrupt here; in a supervised child the
    run's stop, which ends the h/2 run 'interrupted'): the run's pair is written, complete
    but for the check, and the interrupt goes on (or a notice says the check is missing)."""
    import cosim.analysis.verdict_run as vr
    from cosim.analysis.step_check import StepChoice
    from cosim.bus.system import RunOptions
    opts = RunOptions(joint_fmu=str(fmu_dir / "joint_A.fmu"),
                      vehicle_fmu=str(fmu_dir / "vehicle.fmu"), stop_s=3.0)

    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(vr, "check_at_half", interrupted)
    with pytest.raises(KeyboardInterrupt):
        vr.run_with_verdict(opts, vr.RunOutputs(tmp_path / "k.csv"), step=StepChoice(True))
    side = json.loads((tmp_path / "k.json").read_text())
    assert side["status"] == "ok" and "step_check" not in side and "verdict" in side
    assert len(pd.read_csv(tmp_path / "k.csv")) == 3001

    def stopped(opts, run, tol):
        return StepCheck(opts.step_s, 1, {}, {}, run.word, "interrupted", tol)
    monkeypatch.setattr(vr, "check_at_half", stopped)
    bus = vr.run_with_verdict(opts, vr.RunOutputs(tmp_path / "s.csv"), step=StepChoice(True))
    assert bus.step_check is None and "step_check" not in json.loads(
        (tmp_path / "s.json").read_text())
    assert any("h/2 was interrupted" in n for n in bus.outcome.notices)
