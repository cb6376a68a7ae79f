"""Two suppliers' files with the same name are two labelled designs (issue 12)."""
import csv
import shutil

import pytest

from cosim.studies.compare_cases import make_joints, unique_labels

from ..util import cli


def test_labels_are_the_shortest_unique_path_suffixes():
    assert unique_labels(["s1/joint.fmu", "s2/joint.fmu", "x/other.fmu"]) == \
        ["s1/joint", "s2/joint", "other"]
    assert unique_labels(["a/b/joint.fmu", "c/b/joint.fmu"]) == ["a/b/joint", "c/b/joint"]


def test_a_duplicate_label_is_an_error(fmu_dir, tmp_path):
    from cosim.master.errors import ConfigError
    with pytest.raises(ConfigError, match="name more than one FMU"):
        make_joints([str(fmu_dir / "joint_A.fmu"), str(fmu_dir / "joint_B.fmu")],
                    labels=[f"X={fmu_dir / 'joint_A.fmu'}", f"X={fmu_dir / 'joint_B.fmu'}"])


def test_same_file_names_from_two_suppliers_give_two_labelled_rows(fmu_dir, tmp_path):
    for sup, design in (("s1", "A"), ("s2", "D")):
        (tmp_path / sup).mkdir()
        shutil.copy(fmu_dir / f"joint_{design}.fmu", tmp_path / sup / "joint.fmu")
    out = tmp_path / "cmp"
    r = cli("compare", tmp_path / "s1" / "joint.fmu", tmp_path / "s2" / "joint.fmu",
            "--vehicle", fmu_dir / "vehicle.fmu", "--loads", "empty", "--speeds-kmh", "30,60",
            "--stop-time", "20", "--param", "s2/joint.temperature_c=60 degC", "--out", out)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [(r["design"], r["speed_kmh"]) for r in rows] == \
        [("s1/joint", "30.0"), ("s1/joint", "60.0"), ("s2/joint", "30.0"), ("s2/joint", "60.0")]
    c = {r["design"]: float(r["c_eq_nms_per_rad"]) for r in rows}
    assert c["s2/joint"] > 2 * c["s1/joint"]          # design D damps far more than A
    assert {r["outcome"] for r in rows} <= {"stable", "unstable", "jackknifed"}
    traces = sorted(p.name for p in (out / "traces").glob("*.csv"))
    assert traces == ["s1_joint_empty_30.csv", "s1_joint_empty_60.csv",
                      "s2_joint_empty_30.csv", "s2_joint_empty_60.csv"]
    report = (out / "report.md").read_text()
    assert "## s1/joint" in report and "## s2/joint" in report
    assert "temperature_c = 60 degC" in report
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 2 and "<table>" in html
    # the same comparison again resumes: every case is a kept point, nothing recomputed
    before = {p.name: p.stat().st_mtime_ns for p in (out / "points").iterdir()}
    summary = (out / "summary.csv").read_text()
    again = cli("compare", tmp_path / "s1" / "joint.fmu", tmp_path / "s2" / "joint.fmu",
                "--vehicle", fmu_dir / "vehicle.fmu", "--loads", "empty", "--speeds-kmh",
                "30,60", "--stop-time", "20", "--param", "s2/joint.temperature_c=60 degC",
                "--out", out)
    assert again.returncode == 0 and "6 of 6 cases done before" in again.stderr, again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in (out / "points").iterdir()} == before
    assert (out / "summary.csv").read_text() == summary
