"""Two suppliers' files with the same name are two labelled designs (issue 12)."""
import csv
import hashlib
import json
import shutil

import pytest

from cosim.studies.compare.cases import make_joints
from cosim.studies.kernel import unique_labels

from ..util import cli


def test_labels_are_the_shortest_unique_path_suffixes():
    assert unique_labels(["s1/joint.fmu", "s2/joint.fmu", "x/other.fmu"]) == \
        ["s1/joint", "s2/joint", "other"]
    assert unique_labels(["a/b/joint.fmu", "c/b/joint.fmu"]) == ["a/b/joint", "c/b/joint"]


def test_a_duplicate_label_is_an_error(fmu_dir, tmp_path):
    from cosim.master.errors import ConfigError
    with pytest.raises(ConfigError, match="name more than one joint"):
        make_joints([str(fmu_dir / "joint_A.fmu"), str(fmu_dir / "joint_B.fmu")],
                    labels=[f"X={fmu_dir / 'joint_A.fmu'}", f"X={fmu_dir / 'joint_B.fmu'}"])


def test_one_fmu_under_two_labels_is_two_joints_with_their_own_parameters(fmu_dir):
    """Cold and hot oil of one supplier's FMU, compared side by side (issue 33, item 6)."""
    fmu = str(fmu_dir / "joint_A.fmu")
    joints = make_joints([fmu], labels=[f"cold={fmu}", f"hot={fmu}"],
                         params=["cold.temperature_c=-20 degC", "hot.temperature_c=80 degC"])
    assert [(j.name, j.fmu, j.params) for j in joints] == [
        ("cold", fmu, ("temperature_c=-20 degC",)), ("hot", fmu, ("temperature_c=80 degC",))]
    # a label given for one path and again for another is still refused, naming the label
    from cosim.master.errors import ConfigError
    with pytest.raises(ConfigError, match=r"labels \['cold'\]"):
        make_joints([fmu], labels=[f"cold={fmu}", f"cold={fmu_dir / 'joint_B.fmu'}"])


@pytest.mark.slow          # 10 s: three suppliers over loads and speeds
def test_same_file_names_from_two_suppliers_give_two_labelled_rows(fmu_dir, tmp_path):
    for sup, design in (("s1", "A"), ("s2", "D")):
        (tmp_path / sup).mkdir()
        shutil.copy(fmu_dir / f"joint_{design}.fmu", tmp_path / sup / "joint.fmu")
    out = tmp_path / "cmp"
    r = cli("compare", "--no-step-check", tmp_path / "s1" / "joint.fmu", tmp_path / "s2" / "joint.fmu",
            "--vehicle", fmu_dir / "vehicle.fmu", "--loads", "empty", "--speeds-kmh", "30,60",
            "--stop-time", "20", "--param", "s2/joint.temperature_c=60 degC", "--out", out)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [(r["design"], r["speed_kmh"]) for r in rows] == \
        [("s1/joint", "30.0"), ("s1/joint", "60.0"), ("s2/joint", "30.0"), ("s2/joint", "60.0")]
    c = {r["design"]: float(r["c_eq_nms_per_rad"]) for r in rows}
    assert c["s2/joint"] > 2 * c["s1/joint"]          # design D damps far more than A
    assert {r["verdict"] for r in rows} <= {"stable", "unstable", "jackknifed"}
    assert {r["mode"] for r in rows} <= {"oscillatory", "non-oscillatory"}
    traces = sorted(p.name for p in (out / "traces").glob("*.csv"))
    assert traces == ["s1_joint_empty_30.csv", "s1_joint_empty_60.csv",
                      "s2_joint_empty_30.csv", "s2_joint_empty_60.csv"]
    for name in traces:                              # each sidecar hashes its CSV's bytes
        trace = out / "traces" / name
        meta = json.loads(trace.with_suffix(".json").read_text())
        assert meta["csv_sha256"] == hashlib.sha256(trace.read_bytes()).hexdigest(), name
    report = (out / "report.md").read_text()
    assert "## s1/joint" in report and "## s2/joint" in report
    # traceable: each row's FMU as given and its sha256, traces relative to the folder, the
    # inputs in the report and in inputs.json with the command and date (issue 24, item 4)
    sha = {s: hashlib.sha256((tmp_path / s / "joint.fmu").read_bytes()).hexdigest()
           for s in ("s1", "s2")}
    assert [(r["fmu"], r["fmu_sha256"], r["csv"]) for r in rows][:1] == \
        [(str(tmp_path / "s1" / "joint.fmu"), sha["s1"], "traces/s1_joint_empty_30.csv")]
    inputs = json.loads((out / "inputs.json").read_text())
    assert [j["sha256"] for j in inputs["joints"]] == [sha["s1"], sha["s2"]]
    assert inputs["command"].startswith("buscosim compare ") and inputs["date_utc"][:2] == "20"
    assert inputs["vehicle"]["sha256"] == hashlib.sha256(
        (fmu_dir / "vehicle.fmu").read_bytes()).hexdigest()
    assert "## Inputs" in report and f"`{sha['s2'][:16]}…`" in report
    trace = json.loads((out / "traces" / "s1_joint_empty_30.json").read_text())
    assert trace["fmus"]["joint"]["sha256"] == sha["s1"] and trace["fmus"]["joint"]["guid"]
    assert "temperature_c = 60 degC" in report
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 2 and "<table>" in html
    # interactive: the growth rate and one overlay per speed, each design's θ and torque
    assert html.count('class="chart"') == 1 + 2 and 'class="v-' in html
    figures = json.loads(html.split('id="chart-data">', 1)[1].split("</script>", 1)[0])
    assert [t.get("yaxis") for t in figures[1]["data"]] == [None, "y2", None, "y2"]
    # the same comparison again resumes: every case is a kept point, nothing recomputed
    before = {p.name: p.stat().st_mtime_ns for p in (out / "points").iterdir()}
    summary = (out / "summary.csv").read_text()
    again = cli("compare", "--no-step-check", tmp_path / "s1" / "joint.fmu", tmp_path / "s2" / "joint.fmu",
                "--vehicle", fmu_dir / "vehicle.fmu", "--loads", "empty", "--speeds-kmh",
                "30,60", "--stop-time", "20", "--param", "s2/joint.temperature_c=60 degC",
                "--out", out)
    assert again.returncode == 0 and "6 of 6 cases done before" in again.stderr, again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in (out / "points").iterdir()} == before
    assert (out / "summary.csv").read_text() == summary
    # the traces are every 10th step (100 Hz) and the last; --decimation 1 recomputes the
    # gust cases (not the identifications) at every step, with the same metrics
    import pandas as pd
    t = pd.read_csv(out / "traces" / "s1_joint_empty_30.csv")["time_s"].to_numpy()
    assert len(t) == 2001 and t[-1] == pytest.approx(20.0) and t[1] == pytest.approx(0.01)
    full = cli("compare", "--no-step-check", tmp_path / "s1" / "joint.fmu", tmp_path / "s2" / "joint.fmu",
               "--vehicle", fmu_dir / "vehicle.fmu", "--loads", "empty", "--speeds-kmh",
               "30,60", "--stop-time", "20", "--param", "s2/joint.temperature_c=60 degC",
               "--decimation", "1", "--out", out)
    assert full.returncode == 0 and "2 of 6 cases done before" in full.stderr, full.stderr
    assert len(pd.read_csv(out / "traces" / "s1_joint_empty_30.csv")) == 20001
    fine = list(csv.DictReader((out / "summary.csv").open()))
    for a, b in zip(rows, fine):
        assert a["verdict"] == b["verdict"] and a["c_eq_nms_per_rad"] == b["c_eq_nms_per_rad"]
        # a peak sampled at 100 Hz: within 1e-3 of the 1 kHz one (measured: 1e-5 and less)
        assert float(a["peak_theta_deg"]) == pytest.approx(float(b["peak_theta_deg"]), rel=1e-3)
        assert float(a["peak_torque_nm"]) == pytest.approx(float(b["peak_torque_nm"]), rel=1e-3)
    bad = cli("compare", "--no-step-check", tmp_path / "s1" / "joint.fmu", "--decimation", "0", "--out",
              tmp_path / "bad")
    assert bad.returncode == 2 and "--decimation 0" in bad.stderr and not (tmp_path / "bad").exists()


def test_a_gust_case_that_fails_is_no_verdict(fmu_dir, kv_fmu, tmp_path):
    """A joint that fails at 2 s (before the verdict window): the case is 'failed' with the
    reason and no growth rate, never 'stable, σ = 0' (issue 21, item 9)."""
    from cosim.studies.compare.cases import make_joints
    from cosim.studies.compare.tasks import gust_task
    from cosim.studies.case import Case, Fmu
    from cosim.studies.kernel import outcome
    from tests.cosim.util import KV_MAP
    [joint] = make_joints([str(kv_fmu)], [f"kv_joint={KV_MAP}"],
                          ["kv_joint.c=5e3", "kv_joint.k=2e4", "kv_joint.fail_at_s=2"])
    res = gust_task(Case("compare-gust", joint, Fmu(str(fmu_dir / "vehicle.fmu")),
                         {"load": "full", "speed_kmh": 60.0, "stop_s": 12.0},
                         trace=str(tmp_path / "g.csv")))
    assert res["run_status"] == "failed" and "fail_at_s" in res["error"]
    assert res["verdict"] is None and res["growth_rate_per_s"] is None
    row = {"status": res["run_status"], "error": res["error"], "verdict": res["verdict"],
           "failed_at_s": res["failed_at_s"]}
    assert outcome(row) == "failed"
    # an unstable run that reached the vehicle's jackknife limit stays a result
    assert outcome(dict(row, verdict="oscillatory", error="vehicle: jackknifed: |theta| = "
                        "61 deg beyond theta_limit_deg = 60")) == "unstable"


def test_a_crashing_fmu_among_good_ones_is_failed_and_named(fmu_dir, kv_fmu, tmp_path):
    """The crashing design's row: failed with the reason, no verdict, no growth rate; stderr
    names the design, load and speed; the good design's row is a verdict (issue 21, item 9);
    the crashed case's process leaves nothing in TMPDIR (issue 31)."""
    import os
    from tests.cosim.util import KV_MAP
    out = tmp_path / "cmp"
    (tmp_path / "tmp").mkdir()
    r = cli("compare", "--no-step-check", fmu_dir / "joint_B.fmu", kv_fmu, "--vehicle", fmu_dir / "vehicle.fmu",
            "--joint-map-for", f"kv_joint={KV_MAP}", "--param", "kv_joint.c=5e3", "--param",
            "kv_joint.k=2e4", "--param", "kv_joint.crash_at_s=6", "--loads", "full",
            "--speeds-kmh", "60", "--stop-time", "20", "--jobs", "2", "--out", out,
            env={**os.environ, "TMPDIR": str(tmp_path / "tmp")})
    assert r.returncode == 3, r.stderr
    assert "FAILED: kv_joint, load full, 60 km/h:" in r.stderr
    assert "crashed with signal 11 (SIGSEGV) in fmi2DoStep" in r.stderr
    assert list((tmp_path / "tmp").glob("buscosim_*")) == []
    rows = {row["design"]: row for row in csv.DictReader((out / "summary.csv").open())}
    assert rows["kv_joint"]["verdict"] == "failed" and rows["kv_joint"]["error"]
    assert rows["kv_joint"]["mode"] == "" and rows["kv_joint"]["growth_rate_per_s"] == ""
    assert rows["joint_B"]["verdict"] in ("stable", "unstable")
    assert rows["joint_B"]["growth_rate_per_s"] != ""


def test_every_problem_of_a_comparison_names_the_supplier_and_this_commands_option(
        fmu_dir, kv_fmu, tmp_path):
    """Three suppliers' joint.fmu: a typo in one's parameter and another without our names are
    both reported at once, each with its label, path and the option of `compare` (issue 24)."""
    from cosim.master.errors import ConfigError
    from cosim.studies.compare.cases import make_joints
    for sup, src in (("s1", fmu_dir / "joint_A.fmu"), ("s2", fmu_dir / "joint_D.fmu"),
                     ("s3", kv_fmu)):
        (tmp_path / sup).mkdir()
        shutil.copy(src, tmp_path / sup / "joint.fmu")
    paths = [str(tmp_path / s / "joint.fmu") for s in ("s1", "s2", "s3")]
    with pytest.raises(ConfigError) as exc:
        make_joints(paths, params=["s2/joint.temperatur_c=80"])
    text = str(exc.value)
    assert f"s2/joint ({paths[1]}): joint.fmu: unknown parameter 'temperatur_c' (did you " \
           "mean temperature_c?)" in text
    assert "(set it as --param s2/joint.NAME=VALUE)" in text
    assert f"s3/joint ({paths[2]}): joint.fmu has no variable 'theta_rad'" in text
    assert "map it with --joint-map-for s3/joint=theta_rad=NAME" in text


def test_a_joint_that_resists_nothing_or_drives_is_flagged():
    """A joint map written the wrong way round (phi*57.3) identifies c, k ≈ 0; a flipped torque
    sign identifies c, k < 0: both said before any map is trusted (issue 24, item 4); an
    unmapped joint resisting nothing (joint_linear's c = k = 0) is a note, not an alarm."""
    from cosim.studies.provenance import torque_warnings
    rows = [{"design": "s1/joint", "c_eq_nms_per_rad": 11285.0, "k_eq_nm_per_rad": 7.4},
            {"design": "s3/joint", "c_eq_nms_per_rad": 1.52, "k_eq_nm_per_rad": 6.09,
             "joint_map": "theta_rad=phi*57.3"},
            {"design": "s3/joint", "c_eq_nms_per_rad": 1.52, "k_eq_nm_per_rad": 6.09,
             "joint_map": "theta_rad=phi*57.3"},
            {"design": "s4/joint", "c_eq_nms_per_rad": -5000.0, "k_eq_nm_per_rad": -2e4},
            {"design": "joint_linear", "c_eq_nms_per_rad": 0.0, "k_eq_nm_per_rad": 0.0}]
    found = torque_warnings(rows)
    assert len(found) == 3                        # one per design; design A's k ≈ 0 is fine
    assert found[0].text.startswith("s3/joint: identified c = 1.52") and found[0].warning \
        and "--joint-map-for s3/joint" in found[0].text and "phi*0.01745" in found[0].text
    assert found[1].kind == "drives" and "--joint-map-for s4/joint" in found[1].text
    assert found[2].kind == "no torque" and not found[2].warning


def test_a_label_that_prefixes_another_gets_only_its_own_parameters(fmu_dir):
    """Labels s3 and s3.hot (one FMU, two oil temperatures): s3.hot.temperature_c belongs to
    s3.hot, the longest label that prefixes it, not to s3 as 'hot.temperature_c' (issue 46)."""
    from cosim.studies.compare.cases import make_joints
    fmu = str(fmu_dir / "joint_A.fmu")
    joints = make_joints((), (), ("s3.temperature_c=20", "s3.hot.temperature_c=80 degC"),
                         (f"s3={fmu}", f"s3.hot={fmu}"))
    by_name = {j.name: j.params for j in joints}
    assert by_name == {"s3": ("temperature_c=20",), "s3.hot": ("temperature_c=80 degC",)}
