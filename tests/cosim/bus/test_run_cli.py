"""`buscosim run` end to end in fresh processes: traces, sidecar, determinism, swaps, errors."""
import json

import numpy as np
import pandas as pd
import pytest

from ..util import BUS_CONNECTIONS, KV_MAP, cli


def _run(fmu_dir, out, *extra, joint="joint_A.fmu"):
    joint_path = joint if "/" in str(joint) else fmu_dir / joint
    return cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", joint_path,
               "--stop-time", "3", "--gust-at", "0.5", "--out", out, *extra)


def test_default_run_writes_traces_and_sidecar(fmu_dir, tmp_path):
    out = tmp_path / "t.csv"
    r = _run(fmu_dir, out, "--plot", tmp_path / "t.png")
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    assert df.columns[0] == "time_s" and len(df) == 3001
    assert "vehicle.theta_rad" in df and "joint.torque_nm" in df
    assert df["vehicle.gust_force_n"].max() == 1000.0
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "ok" and len(side["fmus"]["joint"]["sha256"]) == 64
    assert (tmp_path / "t.png").stat().st_size > 10_000


def test_same_inputs_give_byte_identical_csv(fmu_dir, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert _run(fmu_dir, a, "--joint", fmu_dir / "joint_B.fmu").returncode == 0
    assert _run(fmu_dir, b, "--joint", fmu_dir / "joint_B.fmu").returncode == 0
    assert a.read_bytes() == b.read_bytes()


def test_third_party_joint_with_joint_map_matches_linear_joint(fmu_dir, tmp_path, kv_fmu):
    kv, lin = tmp_path / "kv.csv", tmp_path / "lin.csv"
    r = _run(fmu_dir, kv, "--joint-map", KV_MAP, "--param", "joint.c=5e3",
             "--param", "joint.k=2e4", joint=kv_fmu)
    assert r.returncode == 0, r.stderr
    assert "no speed_mps; skipped" in r.stderr
    r = _run(fmu_dir, lin, "--param", "joint.c_nms_per_rad=5e3", "--param",
             "joint.k_nm_per_rad=2e4", "--param", "joint.input_order=1", joint="joint_linear.fmu")
    assert r.returncode == 0, r.stderr
    a, b = pd.read_csv(kv), pd.read_csv(lin)
    theta_scale = np.abs(b["vehicle.theta_rad"]).max()
    # same arithmetic in C and Python: agreement to round-off
    np.testing.assert_allclose(a["vehicle.theta_rad"], b["vehicle.theta_rad"], rtol=0,
                               atol=1e-9 * theta_scale)
    np.testing.assert_allclose(-a["joint.Mz"], b["joint.torque_nm"], rtol=0,
                               atol=1e-9 * np.abs(b["joint.torque_nm"]).max())


@pytest.mark.parametrize("hook, words", [("nan_at_s", "joint.Mz = nan"),
                                         ("fail_at_s", "failure requested")])
def test_failing_fmu_ends_with_exit_3_and_keeps_traces(fmu_dir, tmp_path, kv_fmu, hook, words):
    out = tmp_path / "f.csv"
    r = _run(fmu_dir, out, "--joint-map", KV_MAP, "--param", f"joint.{hook}=1.0", joint=kv_fmu)
    assert r.returncode == 3
    assert words in r.stderr
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "failed" and side["failed_at_s"] == pytest.approx(1.0, abs=2e-3)
    assert len(pd.read_csv(out)) > 900           # what was computed is kept


def test_jackknife_beyond_the_vehicle_validity_limit_ends_the_run_terminated(fmu_dir, tmp_path):
    """The native vehicle asks to end the run (fmi2Terminated): a result, exit 0 (issue 12)."""
    out = tmp_path / "j.csv"
    r = _run(fmu_dir, out, "--param", "vehicle.theta_limit_deg=0.01", "--gust-n", "5000")
    assert r.returncode == 0, r.stderr
    assert "jackknifed" in r.stderr and "theta_limit_deg = 0.01" in r.stderr
    assert json.loads(out.with_suffix(".json").read_text())["status"] == "terminated"
    theta = pd.read_csv(out)["vehicle.theta_rad"].abs()
    # every kept sample is within the limit: the failed step is not recorded
    assert len(theta) > 500 and theta.max() <= np.radians(0.01)


def test_unwritable_output_is_refused_before_simulating(fmu_dir, tmp_path):
    """A path that cannot be written is a configuration error (exit 2) before any step."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = _run(fmu_dir, blocker / "t.csv")
    assert r.returncode == 2 and "does not exist" in r.stderr and "steps" not in r.stdout
    target = tmp_path / "adir.csv"
    target.mkdir()
    r = _run(fmu_dir, target)
    assert r.returncode == 2 and "is a folder" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir.csv", "file"]


def test_bad_system_file_errors(fmu_dir, tmp_path):
    sys_file = tmp_path / "s.toml"
    sys_file.write_text(f'''
[experiment]
stop_s = 1.0
step_s = 0.0
[components.vehicle]
fmu = "{fmu_dir / 'vehicle.fmu'}"
[components.joint]
fmu = "{fmu_dir / 'joint_A.fmu'}"
[[connections]]
from = "vehicle.theta_radd"
to = "joint.theta_rad"
[[connections]]
from = "vehicle.theta_dot_radps"
to = "joint.torque_nm"
''')
    r = cli("run", "--system", sys_file, "--out", tmp_path / "x.csv")
    assert r.returncode == 2
    for words in ("did you mean theta_rad", "target is a output", "step_s = 0.0"):
        assert words in r.stderr
    assert not (tmp_path / "x.csv").exists()


def test_system_file_runs_like_default(fmu_dir, tmp_path):
    sys_file = tmp_path / "s.toml"
    sys_file.write_text(f'''
record = ["vehicle.theta_rad", "joint.torque_nm"]
{BUS_CONNECTIONS}[experiment]
stop_s = 1.0
step_s = 1e-3
[components.vehicle]
fmu = "{fmu_dir / 'vehicle.fmu'}"
start = {{ speed0_mps = 11.1, load_case = "full" }}
[components.joint]
fmu = "{fmu_dir / 'joint_linear.fmu'}"
start = {{ c_nms_per_rad = 1e4 }}
[[events]]
type = "gust"
start_s = 0.2
''')
    r = cli("run", "--system", sys_file, "--out", tmp_path / "x.csv", "--quiet")
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(tmp_path / "x.csv")
    assert list(df.columns) == ["time_s", "vehicle.theta_rad", "joint.torque_nm"]
    assert df["vehicle.theta_rad"].abs().max() > 0
    side = json.loads((tmp_path / "x.json").read_text())     # units as the FMUs declare them
    assert side["columns"]["joint.torque_nm"]["unit"] == "N.m"
    assert side["columns"]["vehicle.theta_rad"]["unit"] == "rad"


def test_a_bus_system_file_gets_the_verdict_of_the_default_run(fmu_dir, tmp_path):
    """The same bus written as a system file (issue 33, item 11): the same verdict."""
    sys_file = tmp_path / "s.toml"
    sys_file.write_text(f'''
connections = ["vehicle.theta_rad -> joint.theta_rad",
               "vehicle.theta_dot_radps -> joint.theta_dot_radps",
               "joint.torque_nm -> vehicle.joint_torque_nm"]
[experiment]
stop_s = 20.0
[components.vehicle]
fmu = "{fmu_dir / 'vehicle.fmu'}"
[components.joint]
fmu = "{fmu_dir / 'joint_linear.fmu'}"
start = {{ c_nms_per_rad = 5e3 }}
[[events]]
type = "gust"
start_s = 5.0
''')
    r = cli("run", "--system", sys_file, "--out", tmp_path / "f.csv", "--quiet")
    assert r.returncode == 0, r.stderr
    d = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_linear.fmu",
            "--param", "joint.c_nms_per_rad=5e3", "--stop-time", "20", "--out",
            tmp_path / "d.csv", "--quiet")
    assert d.returncode == 0, d.stderr
    file_v, default_v = (json.loads((tmp_path / f"{n}.json").read_text())["verdict"]
                         for n in ("f", "d"))
    assert file_v["word"] == default_v["word"] == "stable"
    # the same equations and steps (the default bus also feeds the joint's speed, unused by
    # the linear joint): the same θ(t), so σ to round-off
    assert file_v["growth_rate_per_s"] == pytest.approx(default_v["growth_rate_per_s"],
                                                        rel=1e-9)
    assert f"verdict: {file_v['sentence']}" in r.stdout


@pytest.mark.slow
def test_paper_manoeuvres_verdicts(fmu_dir, tmp_path):
    r = cli("paper-manoeuvres", "--fmus", fmu_dir, "--out", tmp_path, "--jobs", 2)
    assert r.returncode == 0, r.stderr
    rows = json.loads((tmp_path / "verdicts.json").read_text())
    assert [row["verdict"] for row in rows] == [row["linear_verdict"] for row in rows]
    assert [row["mode"] for row in rows] == [row["linear_mode"] for row in rows]
    for row in rows:      # co-simulated growth rate vs the linear model's, small gust
        assert row["growth_rate_per_s"] == pytest.approx(row["linear_eigenvalue"][0], rel=0.05)
        assert (tmp_path / f"{row['name']}.png").exists()


def test_demo_main_job_writes_everything(tmp_path):
    """README Quick start command 1 (the co-simulation runs in a child process)."""
    out = tmp_path / "out"
    r = cli("demo", "--out", out, "--fmus", tmp_path / "fmus")
    assert r.returncode == 0, r.stderr
    for name in ("traces.csv", "traces.json", "traces.png", "stability_map.png",
                 "stability_thresholds.csv", "paper_claims.txt"):
        assert (out / name).stat().st_size > 0, name
    assert len(list((tmp_path / "fmus").glob("*.fmu"))) == 7
    side = json.loads((out / "traces.json").read_text())
    assert side["status"] == "ok"
    # the verdict in the sidecar and on stdout, the same words (the plot's title has them too)
    assert side["verdict"]["word"] in ("stable", "unstable")
    assert f"verdict: {side['verdict']['sentence']}" in r.stdout


def test_the_plot_draws_the_mapped_torque_named_by_its_source_and_other_systems_columns():
    """The torque panel once drew the first joint.* column (a supplier's raw Mz, or a
    pressure as kN m), and a non-bus system got four empty bus panels."""
    import numpy as np

    from cosim.bus.plots import MAX_OTHER_PANELS, TracePlot
    t = np.linspace(0, 1, 5)
    bus = {"time_s": t, "joint.Mz": -t, "vehicle.theta_rad": t, "joint.torque_nm": t}
    panels, note = TracePlot({"run": bus}, {"joint.torque_nm": "joint.Mz x -1 (joint map)"}
                             ).panels()
    torque = [p for p in panels if p[0] == "joint.torque_nm"]
    assert note == "" and len(panels) == 4 and torque
    assert torque[0][1] == "joint torque [kN m]\n= joint.Mz x -1 (joint map)"
    other = {"time_s": t, **{f"plant.x{i}": t for i in range(MAX_OTHER_PANELS + 2)}}
    panels, note = TracePlot({"run": other}).panels()
    assert [p[0] for p in panels] == [f"plant.x{i}" for i in range(MAX_OTHER_PANELS)]
    assert note == f" (the first {MAX_OTHER_PANELS} of {MAX_OTHER_PANELS + 2} recorded columns)"
