"""Linearization of joint FMUs (CLI), maps from it, coupled linearization, comparison report."""
import csv
import json

import pytest

from cosim.analysis.coupled import compare
from vehicle_model import load_case

from ..util import KV_MAP, cli


def test_third_party_fmu_linearizes_through_joint_map(kv_fmu, tmp_path):
    out = tmp_path / "lin.json"
    r = cli("linearize", "--joint", kv_fmu, "--joint-map", KV_MAP, "--param", "c=5e3", "--param",
            "k=2e4", "--freq", "0.2,0.5", "--amp-deg", "0.1", "--json", out)
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    # a plain zero-order-hold FMU: k is off by c ω² h (0.25 % at 0.5 Hz, 1 ms)
    for row in data["table"]:
        assert row["k"] == pytest.approx(2e4, rel=5e-3)
        assert row["c"] == pytest.approx(5e3, rel=5e-3)
    bad = cli("linearize", "--joint", kv_fmu, "--joint-map", KV_MAP, "--param", "nope=1",
              "--json", out)
    assert bad.returncode == 2 and "unknown parameter" in bad.stderr


def test_linearize_json_and_map_from_it(fmu_dir, tmp_path):
    out = tmp_path / "lin.json"
    r = cli("linearize", "--joint", fmu_dir / "joint_B.fmu", "--freq", "0.2,2", "--amp-deg", "0.1,1",
            "--json", out, "--plot", tmp_path / "lin.png")
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert {"c_nms_per_rad", "k_nm_per_rad", "frequency_hz", "amplitude_rad", "table", "trim"} <= set(data)
    assert data["trim"]["settled"]
    # B's static stiffness 3.1e4 N m/rad (../shared/specs/joint.md §7); friction adds damping at 0.1°
    assert data["k_nm_per_rad"] == pytest.approx(3.11e4, rel=0.02)
    assert len(data["table"]) >= 3
    m = cli("map", "--from", out, "--v0", "0:150:151", "--c3", "50e3:300e3:26", "--csv",
            tmp_path / "m.csv", "--plot", tmp_path / "m.png")
    assert m.returncode == 0, m.stderr
    assert "from" in m.stderr and (tmp_path / "m.png").exists()
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert cli("map", "--from", bad).returncode == 2


@pytest.mark.parametrize("design", ["A", "B", "D"])
def test_coupled_linearization_close_to_reduction_for_the_critical_mode(design):
    r = compare(design, load_case("empty"), 60.0)
    # the (c, k) reduction at the critical-mode frequency keeps the growth rate of the
    # critical mode (within 1e-3 1/s; D's oil-compliance Maxwell corner is farthest)
    assert abs(r.lead_coupled.real - r.lead_reduced.real) < 1e-3
    assert abs(r.lead_coupled.imag - r.lead_reduced.imag) < 1e-2


@pytest.mark.slow
def test_compare_report(fmu_dir, tmp_path, kv_fmu):
    # a third-party joint (joint map, parameters) that fails at 12 s: its cases are reported
    # as failed, the others complete, the exit code says a case failed (3)
    r = cli("compare", "--no-step-check", fmu_dir / "joint_A.fmu", fmu_dir / "joint_linear.fmu", kv_fmu,
            "--vehicle", fmu_dir / "vehicle.fmu", "--loads", "empty,full", "--speeds-kmh", "40,80",
            "--joint-map-for", f"kv_joint={KV_MAP}", "--param-for", "kv_joint.fail_at_s=12",
            "--param-for", "joint_linear.c_nms_per_rad=1e4",
            "--stop-time", "20", "--out", tmp_path, "--jobs", "2")
    assert r.returncode == 3, r.stderr + r.stdout
    assert "FAILED" in r.stdout
    rows = list(csv.DictReader((tmp_path / "summary.csv").open()))
    assert len(rows) == 3 * 2 * 2
    good = [row for row in rows if row["design"] != "kv_joint"]
    assert {row["status"] for row in good} == {"ok"}
    # one vocabulary with `buscosim run`: the word, its mode beside it
    assert {row["verdict"] for row in good} <= {"stable", "unstable", "jackknifed"}
    assert {row["mode"] for row in good} <= {"oscillatory", "non-oscillatory"}
    assert all(row["status"] == "failed" and "fail_at_s" in row["error"]
               for row in rows if row["design"] == "kv_joint")
    # the linear joint's parameter reached the FMU: its identified c is 1e4 (0.5 %)
    lin = [row for row in rows if row["design"] == "joint_linear"]
    assert all(float(row["c_eq_nms_per_rad"]) == pytest.approx(1e4, rel=5e-3) for row in lin)
    report = (tmp_path / "report.md").read_text()
    assert "## joint_A" in report and "overlay_empty.png" in report
    assert "Coupled linearization" in report and "Identification of c, k FAILED" in report
    assert "## Amplitude dependence" in report and "| joint_A | " in report
    assert report.index("## Summary") < report.index("## joint_A")
    assert (tmp_path / "overlay_full.png").exists()
    bad = cli("compare", "--no-step-check", fmu_dir / "joint_A.fmu", "--loads", "heavy", "--out", tmp_path / "x")
    assert bad.returncode == 2 and "unknown" in bad.stderr


def test_report_cells_keep_the_verdict_of_runs_that_ended_the_model_validity():
    from cosim.studies.compare.report import _agreement, _cell
    rows = [dict(design="X", load="empty", speed_kmh=80.0, v_crit_kmh=47.2, kind="hopf",
                 status="failed", failed_at_s=25.4, verdict="oscillatory", growth_rate_per_s=0.32,
                 error="vehicle: doStep returned discard; FMU log: [error] doStep at t = 25.4 s "
                       "failed: jackknifed: |theta| = 60.1 deg"),
            dict(design="X", load="empty", speed_kmh=40.0, v_crit_kmh=47.2, kind="hopf",
                 status="ok", verdict="oscillatory", growth_rate_per_s=0.01),
            dict(design="X", load="full", speed_kmh=40.0, v_crit_kmh=None, kind="error",
                 status="error", error="boom")]
    cell = _cell(rows, "X", "empty", 80)
    assert cell.startswith("**unstable** (oscillatory") and "stopped at 25.4 s: jackknifed" in cell
    assert _cell(rows, "X", "full", 40) == "failed (boom)"
    text = _agreement(rows, "X", ())
    assert "in 1 of 2 cases" in text and "empty 40 km/h (map: stable, co-simulation: unstable)" in text


def test_reduction_verdict_flags_kind_and_growth_changes():
    from cosim.studies.compare.report import _reduction_verdict
    assert _reduction_verdict(-0.1 + 1j, -0.1005 + 1j) == "adequate"
    assert "kind" in _reduction_verdict(0.003 + 0.01j, 0.006 + 0j)
    assert _reduction_verdict(-0.05 + 1j, -0.1 + 1j) == "**differs**"


def test_coupled_match_is_never_a_structural_zero():
    # Bhi, full, 80 km/h: the reduced divergence root meets the joint's slow bleed mode
    r = compare("Bhi", load_case("full"), 80.0)
    assert abs(r.lead_coupled) > 1e-6
    assert abs(r.lead_coupled.imag) > 1e-4 and abs(r.lead_reduced.imag) < 1e-9


def test_speed_scheduled_joint_is_detected_and_identified_per_speed(fmu_dir):
    from cosim.studies.compare.tasks import identify_task
    from cosim.studies.case import Case
    from cosim.studies.case import Joint
    per_speed = [["empty", 30.0, 0.18], ["empty", 80.0, 0.17]]
    c_res, a_res = (identify_task(Case("compare-identify",
                                       Joint(n, str(fmu_dir / f"{n}.fmu")),
                                       inputs={"loads_f": [["empty", 0.18]],
                                               "per_speed": per_speed}))
                    for n in ("joint_C", "joint_A"))
    assert a_res["scheduled"] is None                    # A ignores the speed
    sched = {(load, v): (c, k, f) for load, v, c, k, f in c_res["scheduled"]}
    assert set(sched) == {("empty", 30.0), ("empty", 80.0)}
    # C schedules more damping at higher speed (design C.toml): c(80) > 1.2 c(30)
    assert sched[("empty", 80.0)][0] > 1.2 * sched[("empty", 30.0)][0]


def test_amplitude_section_handles_zero_small_signal_values():
    from cosim.studies.case import Joint
    from cosim.studies.compare.report import _amplitude_section
    idents = [{"amplitude": [(0.1, 0.0, 0.0), (1.0, 0.0, 0.0), (5.0, 0.0, 0.0)]},
              {"amplitude": [(0.1, 1e4, 2e4), (1.0, 9e3, 2e4), (5.0, 5e3, 1e4)]},
              {"status": "failed", "error": "identification failed"}]
    lines = _amplitude_section([Joint("lin", "x"), Joint("B", "y"), Joint("bad", "z")],
                               idents, "empty")
    rows = [ln for ln in lines if ln.startswith("| lin |") or ln.startswith("| B |")]
    assert len(rows) == 2 and "0.50×" in rows[1] and "×" not in rows[0]
