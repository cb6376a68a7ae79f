"""``compare --ref LABEL:LOAD:SPEED=FILE``: a supplier's own trace beside our run, judged as
``buscosim diff`` judges it.

The supplier traces are made from our own run's trace: one the same in degrees with a units
row (it must reproduce), one whose θ is 30 % larger after 15 s (it must differ from the first
sample after 15 s on), one with a column of another name (named as not in our trace).
"""
import csv
import json
import math

import pytest

from tests.cosim.util import cli

CASE = ("--no-step-check", "--loads", "empty", "--speeds-kmh", "60", "--stop-time", "20")


def _supplier(ours, path, scale_after_s=None, deg=False, rename=False):
    rows = list(csv.DictReader(ours.open()))
    name = "theta_supplier" if rename else "vehicle.theta_rad"
    lines = [f"time_s,{name},joint.torque_nm"] + (["s,deg,N.m"] if deg else [])
    for r in rows:
        t, theta = float(r["time_s"]), float(r["vehicle.theta_rad"])
        if scale_after_s is not None and t > scale_after_s:
            theta *= 1.3
        lines.append(f"{r['time_s']},{math.degrees(theta) if deg else theta!r},"
                     f"{r['joint.torque_nm']}")
    path.write_text("\n".join(lines) + "\n")
    return [float(r["time_s"]) for r in rows]


@pytest.mark.slow          # two compare runs of one case (the second resumes)
def test_supplier_traces_in_the_report_with_the_diff_verdict(fmu_dir, tmp_path):
    out, joint = tmp_path / "cmp", fmu_dir / "joint_A.fmu"
    args = ("compare", joint, "--vehicle", fmu_dir / "vehicle.fmu", *CASE, "--out", out)
    first = cli(*args)
    assert first.returncode == 0, first.stderr
    ours = out / "traces" / "joint_A_empty_60.csv"
    _supplier(ours, tmp_path / "same.csv", deg=True)
    times = _supplier(ours, tmp_path / "grown.csv", scale_after_s=15.0)
    bad = cli("compare", joint, *CASE, "--out", out, "--vehicle", fmu_dir / "vehicle.fmu",
              "--ref", f"joint_B:empty:60={tmp_path / 'same.csv'}",
              "--ref", f"joint_A:full:50={tmp_path / 'nope.csv'}")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr, bad.stderr
    for word in ("'joint_B'", "load 'full'", "speed '50'", "nope.csv"):   # all at once
        assert word in bad.stderr, (word, bad.stderr)
    r = cli(*args, "--ref", f"joint_A:empty:60={tmp_path / 'grown.csv'}")
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    row = next(line for line in report.splitlines() if "`grown.csv`" in line)
    first_after = min(t for t in times if t > 15.0)          # our samples: the run's
    assert "**differs**" in row and f"{first_after:.4g} s (vehicle.theta_rad)" in row
    verdict = json.loads((out / "refs" / "joint_A_empty_60" / "diff.json").read_text())
    by = {s["signal"]: s for s in verdict["signals"]}
    assert by["joint.torque_nm"]["result"] == "pass"
    assert by["vehicle.theta_rad"]["first_violation_s"] == pytest.approx(first_after, abs=1e-9)
    html = (out / "report.html").read_text()
    figures = json.loads(html.split('id="chart-data">', 1)[1].split("</script>", 1)[0])
    names = [t["name"] for f in figures for t in f["data"]]
    assert "joint_A: the supplier's trace" in names
    # the same trace in degrees (a units row) reproduces; a renamed column is named
    _supplier(ours, tmp_path / "renamed.csv", rename=True)
    r = cli(*args, "--ref", f"joint_A:empty:60={tmp_path / 'same.csv'}")
    assert r.returncode == 0 and "| reproduces |" in (out / "report.md").read_text()
    r = cli(*args, "--ref", f"joint_A:empty:60={tmp_path / 'renamed.csv'}")
    assert r.returncode == 0
    row = next(line for line in (out / "report.md").read_text().splitlines()
               if "`renamed.csv`" in line)
    assert "**differs**" in row and "not in our trace: theta_supplier" in row
