"""`buscosim sweep` on 2 local worker processes (issue 13; forked since issue 42, a Dask
cluster by address: tests/cosim/studies/test_cluster.py)."""
import importlib.util
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from ..util import HANG_ONLY_S, KV_MAP, build_c_fmu, cli, tagged_env, tagged_processes, timeout_for

pytest.importorskip("distributed")


def _sweep_file(tmp_path, fmu_dir, body, name="s.toml"):
    path = tmp_path / name
    path.write_text(f'[sweep]\nvehicle_fmu = "{fmu_dir / "vehicle.fmu"}"\n' + body)
    return path


def test_sweep_results_equal_the_single_runs_and_a_rerun_skips_every_point(fmu_dir, tmp_path):
    sw = _sweep_file(tmp_path, fmu_dir, f'''analysis = "gust"
stop_s = 20.0
[axes]
joint = ["{fmu_dir / 'joint_A.fmu'}", "{fmu_dir / 'joint_D.fmu'}"]
speed_kmh = [40, 60]
"joint.temperature_c" = [20, "60 degC"]
''')
    r = cli("sweep", sw, "--out", tmp_path / "out", "--workers", "2")
    assert r.returncode == 0, r.stderr
    res = pd.read_csv(tmp_path / "out" / "results.csv")
    assert len(res) == 8 and set(res["status"]) == {"ok"} and res["worker"].nunique() == 2
    if importlib.util.find_spec("pyarrow"):      # the same rows, typed (buscosim[parquet])
        typed = pd.read_parquet(tmp_path / "out" / "results.parquet")
        assert list(typed.columns) == list(res.columns) and len(typed) == 8
        assert typed["growth_rate_per_s"].dtype == float
        # the CSV holds repr() of each float; pandas' parser may differ in the last bit
        assert np.allclose(typed["growth_rate_per_s"], res["growth_rate_per_s"], rtol=1e-12, atol=0)
    # one point against `buscosim run` of the same case: the same verdict numbers
    one = cli("run", "--quiet", "--joint", fmu_dir / "joint_A.fmu", "--vehicle",
              fmu_dir / "vehicle.fmu", "--speed-kmh", "60", "--stop-time", "20",
              "--param", "joint.temperature_c=60", "--out", tmp_path / "one.csv")
    assert one.returncode == 0, one.stderr
    verdict = json.loads((tmp_path / "one.json").read_text())["verdict"]
    row = res[(res.joint == "joint_A") & (res.speed_kmh == 60) & (res["joint.temperature_c"] == "60 degC")]
    assert row["verdict"].item() == verdict["word"] and row["mode"].item() == verdict["mode"]
    assert row["growth_rate_per_s"].item() == pytest.approx(verdict["growth_rate_per_s"], rel=1e-9)
    before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "out" / "points").iterdir()}
    again = cli("sweep", sw, "--out", tmp_path / "out", "--workers", "2")
    assert again.returncode == 0 and "0 computed, 8 already done" in again.stdout
    after = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "out" / "points").iterdir()}
    assert before == after                         # no finished point computed twice
    # a point of an older version says σ as sigma_per_s: a resumed sweep reads it as
    # growth_rate_per_s (one name for σ in every output)
    point = next(p for p in (tmp_path / "out" / "points").glob("*.json")
                 if json.loads(p.read_text()).get("growth_rate_per_s") is not None)
    rec = json.loads(point.read_text())
    rec["sigma_per_s"] = rec.pop("growth_rate_per_s")
    point.write_text(json.dumps(rec))
    old = cli("sweep", sw, "--out", tmp_path / "out", "--workers", "2")
    assert old.returncode == 0 and "0 computed, 8 already done" in old.stdout, old.stdout
    assert pd.read_csv(tmp_path / "out" / "results.csv")["growth_rate_per_s"].tolist() == \
        res["growth_rate_per_s"].tolist()


def _long_sweep_with_three_points(fmu_dir, tmp_path):
    """A 12-point sweep started in its own process group, once 3 points are done."""
    sw = _sweep_file(tmp_path, fmu_dir, f'''analysis = "gust"
stop_s = 40.0
[axes]
joint = ["{fmu_dir / 'joint_B.fmu'}"]
speed_kmh = [20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75]
''')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", str(sw), "--out",
                             str(out), "--workers", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 60
    while time.time() < deadline and len(list((out / "points").glob("[!.]*.json"))) < 3:
        time.sleep(0.05)
    return sw, out, proc


def test_a_killed_driver_resumes_without_recomputing(fmu_dir, tmp_path):
    sw, out, proc = _long_sweep_with_three_points(fmu_dir, tmp_path)
    os.killpg(proc.pid, signal.SIGKILL)            # the driver and its cluster, at once
    proc.wait()
    # (a write cut short by the kill leaves a hidden temp file: not a point)
    first = {p.name: p.read_text() for p in (out / "points").glob("[!.]*.json")}
    assert 3 <= len(first) < 12
    r = cli("sweep", sw, "--out", out, "--workers", "2")
    assert r.returncode == 0, r.stderr
    assert f"{12 - len(first)} computed, {len(first)} already done" in r.stdout
    for name, text in first.items():               # untouched
        assert (out / "points" / name).read_text() == text
    assert len(pd.read_csv(out / "results.csv")) == 12


def _descendants(pid: int) -> set:
    """Processes whose parent chain reaches ``pid`` (read from /proc)."""
    parents = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    parents[int(d)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - found
        found |= frontier
    return found


@pytest.mark.slow
def test_ctrl_c_keeps_finished_points_writes_results_and_leaves_no_process(fmu_dir, tmp_path):
    sw, out, proc = _long_sweep_with_three_points(fmu_dir, tmp_path)
    family = _descendants(proc.pid)
    assert family                                   # the cluster's processes
    os.killpg(proc.pid, signal.SIGINT)              # Ctrl-C on a terminal: the whole group
    started, deadline = set(), time.time() + 60     # (a hang guard, not a speed goal)
    while proc.poll() is None and time.time() < deadline:
        started |= _descendants(proc.pid) - family
        time.sleep(0.05)
    _, err = proc.communicate(timeout=5)
    assert proc.returncode == 130, err
    # the workers never see Ctrl-C, the driver ends them: no worker dies of it, prints a
    # traceback or is started again by its nanny (which the driver's close then waited for)
    assert not started, f"processes started after Ctrl-C: {started}"
    assert b"Traceback" not in err and b"KeyboardInterrupt" not in err, err.decode()
    done = list((out / "points").glob("[!.]*.json"))
    assert 3 <= len(done) < 12
    res = pd.read_csv(out / "results.csv")          # rewritten after the interrupt
    assert len(res) == len(done) and set(res["status"]) == {"ok"}
    def alive():
        out = []
        for p in family:
            try:
                if open(f"/proc/{p}/stat").read().rsplit(")", 1)[1].split()[0] != "Z":
                    out.append(p)
            except OSError:                      # gone
                pass
        return out
    guard = time.monotonic() + 60                # the driver's exit may outrun its workers'
    while alive() and time.monotonic() < guard:  # (a hang guard, not a speed goal)
        time.sleep(0.05)
    assert not alive(), f"processes left after Ctrl-C: {alive()}"
    r = cli("sweep", sw, "--out", out, "--workers", "2")
    assert r.returncode == 0 and f"{len(done)} already done" in r.stdout, r.stderr


def _kv_sweep(tmp_path, fmu_dir, kv_fmu, more: str = ""):
    """Gust points of the test FMU kv_joint: one healthy, one that hangs at 2 s (+ ``more``)."""
    return _sweep_file(tmp_path, fmu_dir, f'''analysis = "gust"
stop_s = 12.0
joint_map = "{KV_MAP}"
[axes]
joint = ["{kv_fmu}"]
"joint.hang_at_s" = [1e300, 2.0]
''' + more)


@pytest.mark.slow          # 12 s: two timed-out points wait for their deadline
def test_point_timeout_and_crash_in_an_isolated_point(fmu_dir, kv_fmu, tmp_path):
    t0 = time.monotonic()        # the baseline: the healthy point's run as a command of its own
    base = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", kv_fmu,
               "--joint-map", KV_MAP, "--stop-time", "12", "--out", tmp_path / "base.csv")
    assert base.returncode == 0, base.stderr
    timeout = timeout_for(time.monotonic() - t0, floor_s=8)
    sw = _kv_sweep(tmp_path, fmu_dir, kv_fmu, '"joint.crash_at_s" = [1e300, 3.0]\n')
    (tmp_path / "tmp").mkdir()
    env = {**tagged_env(str(tmp_path)), "TMPDIR": str(tmp_path / "tmp")}
    r = cli("sweep", sw, "--out", tmp_path / "out", "--workers", "2", "--point-timeout",
            str(timeout), env=env)
    assert r.returncode == 3, r.stderr                  # failed points: exit 3
    # the timed-out point's process and its case child were killed: what they extracted is
    # removed before the command returns (issue 43: buscosim_fmu_<pid>_* were left)
    assert sorted(p.name for p in (tmp_path / "tmp").iterdir()) == []
    res = pd.read_csv(tmp_path / "out" / "results.csv")
    assert len(res) == 4
    by = {(h, c): row for (h, c), row in zip(zip(res["joint.hang_at_s"], res["joint.crash_at_s"]),
                                             res.to_dict("records"))}
    assert by[(1e300, 1e300)]["status"] == "ok"         # the others complete
    assert by[(2.0, 1e300)]["status"] == "failed"
    assert f"timed out after {timeout} s" in by[(2.0, 1e300)]["error"]
    # the third-party FMU's crash costs its point only, named
    assert by[(1e300, 3.0)]["status"] == "failed"
    assert "crashed with signal 11" in by[(1e300, 3.0)]["error"]


def test_invalid_sweep_files_report_everything_before_running(fmu_dir, tmp_path):
    sw = _sweep_file(tmp_path, fmu_dir, f'''analysis = "gust"
stop_time = 3
[axes]
joint = ["{fmu_dir / 'joint_A.fmu'}", "{tmp_path / 'missing.fmu'}"]
load = []
speed_kmh = [40]
"joint.nope" = [1]
''')
    r = cli("sweep", sw, "--out", tmp_path / "out")
    assert r.returncode == 2
    for words in ("sweep.stop_time: unknown option", "axes.load: give a non-empty list",
                  "missing.fmu: no such FMU file"):
        assert words in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
    # a problem of an FMU names it by its path and says how a sweep file sets parameters
    sw = _sweep_file(tmp_path, fmu_dir, f'''analysis = "gust"
[axes]
joint = ["{fmu_dir / 'joint_A.fmu'}"]
"joint.nope" = [1]
''', "nope.toml")
    r = cli("sweep", sw, "--out", tmp_path / "out")
    assert r.returncode == 2
    assert f"joint {fmu_dir / 'joint_A.fmu'}: joint_A.fmu: unknown parameter 'nope'" in r.stderr
    assert 'set FMU parameters as axes."joint.NAME"' in r.stderr
    # a missing vehicle FMU is said before any worker starts
    (tmp_path / "novehicle.toml").write_text(
        f'[sweep]\nvehicle_fmu = "nope/vehicle.fmu"\n[axes]\njoint = ["{fmu_dir / "joint_A.fmu"}"]\n')
    r = cli("sweep", tmp_path / "novehicle.toml", "--out", tmp_path / "out")
    assert r.returncode == 2 and "sweep.vehicle_fmu:" in r.stderr and "workers" not in r.stderr


def test_a_linearize_sweep_equals_buscosim_linearize(fmu_dir, tmp_path):
    sw = _sweep_file(tmp_path, fmu_dir, f'''analysis = "critical-speed"
[axes]
joint = ["{fmu_dir / 'joint_B.fmu'}"]
speed_kmh = [40]
''')
    r = cli("sweep", sw, "--out", tmp_path / "out", "--workers", "2")
    assert r.returncode == 0, r.stderr
    row = pd.read_csv(tmp_path / "out" / "results.csv").iloc[0]
    lin = cli("linearize", "--joint", fmu_dir / "joint_B.fmu", "--freq", "0.05,2", "--amp-deg",
              "0.1", "--json", tmp_path / "lin.json", "--quiet")
    assert lin.returncode == 0, lin.stderr
    ref = json.loads((tmp_path / "lin.json").read_text())
    # the same experiments on the same FMU: the same numbers (rel 1e-12, CSV round trip)
    assert row["c_nms_per_rad"] == pytest.approx(ref["c_nms_per_rad"], rel=1e-12)
    assert row["k_nm_per_rad"] == pytest.approx(ref["k_nm_per_rad"], rel=1e-12)
    cs = cli("critical-speed", "--c", repr(ref["c_nms_per_rad"]), "--k",
             repr(ref["k_nm_per_rad"]), "--json")
    assert row["v_crit_kmh"] == pytest.approx(json.loads(cs.stdout)["v_crit_kmh"], rel=1e-12)


def test_a_driver_killed_while_a_point_hangs_leaves_no_process_and_no_folder(fmu_dir, kv_fmu,
                                                                            tmp_path):
    """SIGKILL of the driver alone (issue 21, item 4): the hanging point's process and its FMU
    worker end with the cluster; the next sweep removes the dead driver's temp folders."""
    (tmp_path / "tmp").mkdir()
    env = {**tagged_env(str(tmp_path)), "TMPDIR": str(tmp_path / "tmp")}
    sw = _kv_sweep(tmp_path, fmu_dir, kv_fmu)
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", str(sw), "--out",
                             str(tmp_path / "out"), "--workers", "2", "--point-timeout", str(HANG_ONLY_S)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    deadline = time.time() + 120                   # until the healthy point is done
    while time.time() < deadline and not list((tmp_path / "out" / "points").glob("[!.]*.json")):
        time.sleep(0.1)
    assert tagged_processes(str(tmp_path), "cosim.studies.point"), "no hanging point"
    proc.kill()
    proc.wait()
    deadline = time.time() + 60
    while time.time() < deadline and tagged_processes(str(tmp_path), "python"):
        time.sleep(0.2)
    assert tagged_processes(str(tmp_path), "python") == []
    one = _sweep_file(tmp_path, fmu_dir, f'''analysis = "gust"
stop_s = 3.0
[axes]
joint = ["{fmu_dir / 'joint_B.fmu'}"]
''', "one.toml")
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(one), "--out",
                        str(tmp_path / "one"), "--workers", "1"], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "tmp").iterdir()) == []


def test_a_suppliers_fmu_crashing_in_a_sweep_fails_its_point_named_and_leaves_nothing(
        fmu_dir, kv_fmu, tmp_path):
    """Without --point-timeout a third-party FMU's case runs in a forked child of its worker,
    every FMU in it on the core: its segfault fails that point with the call named, the
    other point completes, nothing is left in TMPDIR (issue 31)."""
    (tmp_path / "tmp").mkdir()
    env = {**tagged_env(str(tmp_path)), "TMPDIR": str(tmp_path / "tmp")}
    sw = _sweep_file(tmp_path, fmu_dir, f'''analysis = "gust"
stop_s = 12.0
joint_map = "{KV_MAP}"
[axes]
joint = ["{kv_fmu}"]
"joint.crash_at_s" = [1e300, 3.0]
''')
    r = cli("sweep", sw, "--out", tmp_path / "out", "--workers", "2", env=env)
    assert r.returncode == 3, r.stderr
    res = pd.read_csv(tmp_path / "out" / "results.csv")
    by = dict(zip(res["joint.crash_at_s"], res.to_dict("records")))
    assert by[1e300]["status"] == "ok"
    assert by[3.0]["status"] == "failed"
    assert "joint (kv_joint.fmu): the FMU crashed with signal 11 (SIGSEGV) in fmi2DoStep(" \
           "t = 3 s" in by[3.0]["error"], by[3.0]["error"]
    assert list((tmp_path / "tmp").glob("buscosim_fmu_*")) == []
    assert tagged_processes(str(tmp_path), "cosim") == []


def test_a_sweep_point_of_a_driving_joint_carries_the_same_sentence(fmu_dir, tmp_path):
    """A flipped torque in the sweep file's joint map: each point is computed (once: a
    ConfigError 'c = … must be >= 0') and says what is wrong, naming the file's key."""
    modelica = build_c_fmu(tmp_path, "modelica_joint")
    sw = _sweep_file(tmp_path, fmu_dir, f'''analysis = "critical-speed"
joint_map = "torque_nm=torque_nm*-1"
[axes]
joint = ["{modelica}"]
"joint.c" = [5000]
"joint.k" = [20000]
''')
    r = cli("sweep", sw, "--out", tmp_path / "out", "--workers", "1")
    assert r.returncode == 0, r.stderr
    row = pd.read_csv(tmp_path / "out" / "results.csv").iloc[0]
    assert row["status"] == "ok" and row["c_nms_per_rad"] < 0 and row["v_crit_kmh"] > 0
    assert "drop the *-1 of torque_nm in the sweep file's joint_map" in row["joint_check"]
    # counted on stdout beside the failed points (issue 41), with a warning on stderr
    assert "0 failed, 1 flagged by the joint's convention check" in r.stdout, r.stdout
    assert "warning: 1 point(s) ran with a joint whose convention looks wrong" in r.stderr


def test_a_sweep_with_a_step_check_says_it_per_point(fmu_dir, tmp_path):
    """step_check = true (issue 35): each gust point again at half the step (the point's
    function, as a worker runs it; the file's option checked by the sweep command)."""
    from cosim.studies.case import Case, Fmu, Joint
    from cosim.studies.point import evaluate
    case = Case("gust", Joint("joint_linear", str(fmu_dir / "joint_linear.fmu")),
                Fmu(str(fmu_dir / "vehicle.fmu")),
                {"options": {"stop_s": 20.0, "gust_n": 1000.0, "gust_at_s": 5.0,
                             "step_s": 1e-3, "step_check": 1.0},
                 "point": {"load": "empty", "speed_kmh": 60.0,
                           "params": {"c_nms_per_rad": 5000.0}}})
    rec = evaluate(case)
    assert rec["status"] == "ok", rec
    assert rec["step_check"].startswith("step fine (σ changes") and rec["step_fine"]
    bad = _sweep_file(tmp_path, fmu_dir, f'''analysis = "linearize"
step_check = true
[axes]
joint = ["{fmu_dir / 'joint_linear.fmu'}"]
''')
    r = cli("sweep", bad, "--out", tmp_path / "bad")
    assert r.returncode == 2 and "sweep.step_check" in r.stderr
