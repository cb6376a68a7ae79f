"""`compare --scheduler` on a real cluster of separate processes started here (issue 23): a
`dask scheduler` on 127.0.0.1 and two `dask worker` processes, each in a folder of its own;
traces come back through Dask (the gust tasks name no path of the driver's)."""
import csv
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from ..util import cli, tagged_env, tagged_processes

pytest.importorskip("distributed")      # the fixture `cluster` is in tests/conftest.py


def _rows(path):
    return list(csv.DictReader(path.open()))


@pytest.mark.slow
def test_compare_on_a_cluster_equals_the_local_run(cluster, fmu_dir, tmp_path):
    addr, _ = cluster
    common = (fmu_dir / "joint_A.fmu", fmu_dir / "joint_D.fmu", "--vehicle",
              fmu_dir / "vehicle.fmu", "--loads", "full", "--speeds-kmh", "40,60",
              "--stop-time", "12")
    remote = cli("compare", "--no-step-check", *common, "--scheduler", addr, "--out", tmp_path / "remote",
                 env=tagged_env(str(tmp_path)))
    assert remote.returncode == 0, remote.stderr
    assert f"6 cases on the Dask cluster at {addr}" in remote.stderr
    local = cli("compare", "--no-step-check", *common, "--jobs", "2", "--out", tmp_path / "local")
    assert local.returncode == 0, local.stderr
    # the same cases, numbers and verdicts; the same trace bytes, written by the driver
    assert _rows(tmp_path / "remote" / "summary.csv") == _rows(tmp_path / "local" / "summary.csv")
    for name in ("joint_A_full_40.csv", "joint_D_full_60.csv"):
        assert (tmp_path / "remote" / "traces" / name).read_bytes() == \
            (tmp_path / "local" / "traces" / name).read_bytes()
    # the workers' folders hold no trace and no shipped FMU after the run
    for w in ("w1", "w2"):
        left = [p.name for p in (tmp_path / w).rglob("*") if p.suffix in (".csv",)
                or p.name.startswith("buscosim_sweep_")]
        assert left == [], left
    again = cli("compare", "--no-step-check", *common, "--scheduler", addr, "--out", tmp_path / "remote")
    assert again.returncode == 0 and "6 of 6 cases done before" in again.stderr


def test_a_worker_killed_mid_run_is_survived(cluster, fmu_dir, tmp_path):
    addr, workers = cluster
    out = tmp_path / "cmp"
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "compare", "--no-step-check",
                             str(fmu_dir / "joint_A.fmu"), "--vehicle",
                             str(fmu_dir / "vehicle.fmu"), "--loads", "full", "--speeds-kmh",
                             "30,40,50,60", "--stop-time", "12", "--scheduler", addr, "--out",
                             str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=tagged_env(str(tmp_path)))
    deadline = time.monotonic() + 120          # readiness: the first finished case
    while time.monotonic() < deadline and not list((out / "points").glob("[!.]*.json")):
        time.sleep(0.1)
    os.killpg(workers[0].pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    rows = _rows(out / "summary.csv")
    assert len(rows) == 4 and {r["status"] for r in rows} == {"ok"}
    assert tagged_processes(str(tmp_path), "cosim.studies") == []


@pytest.mark.slow
def test_workers_that_cannot_see_the_drivers_files_run_every_study(blind_cluster, fmu_dir,
                                                                   tmp_path):
    """On a real cluster the workers share no folder with the driver: compare, postcritical
    and tune must run from the FMU copies shipped with the tasks, never the driver's paths."""
    from distributed import Client
    addr, _, driver = blind_cluster
    for name in ("joint_linear.fmu", "vehicle.fmu"):
        shutil.copy(fmu_dir / name, driver / name)
    joint, vehicle = driver / "joint_linear.fmu", driver / "vehicle.fmu"
    with Client(addr) as client:                       # the harness hides them indeed
        assert client.submit(os.path.exists, str(joint), pure=False).result() is False
    lin = ("--param", "joint.c_nms_per_rad=5000", "--param", "joint.k_nm_per_rad=20000")
    r = cli("compare", "--no-step-check", joint, "--vehicle", vehicle, "--loads", "empty", "--speeds-kmh", "40",
            "--stop-time", "18", *[a.replace("joint.", "joint_linear.") for a in lin],
            "--scheduler", addr, "--out", tmp_path / "cmp", env=tagged_env(str(tmp_path)))
    assert r.returncode == 0, r.stderr
    assert {row["status"] for row in _rows(tmp_path / "cmp" / "summary.csv")} == {"ok"}
    r = cli("postcritical", "--joint", joint, "--vehicle", vehicle, *lin, "--speeds-kmh",
            "40,60", "--gusts-n", "1e4:1e5:2", "--scheduler", addr, "--out", tmp_path / "post",
            env=tagged_env(str(tmp_path)))
    assert r.returncode == 0, r.stderr
    tune = tmp_path / "t.toml"
    tune.write_text(f'[tune]\njoint = "{joint}"\nvehicle_fmu = "{vehicle}"\nloads = ["empty"]\n'
                    'trials = 8\n[free]\n"c_nms_per_rad" = [1e3, 1e5, "log"]\n[fixed]\n'
                    '"k_nm_per_rad" = 0\n[require]\nv_crit_kmh = ">= 40"\n'
                    '[minimize]\nobjective = "c_eq_nms_per_rad"\n')
    r = cli("tune", tune, "--scheduler", addr, "--out", tmp_path / "tune",
            env=tagged_env(str(tmp_path)))
    assert r.returncode in (0, 3), r.stderr            # 3: no feasible design in 8 trials
    rows = _rows(tmp_path / "tune" / "trials.csv")
    assert rows and all(row["status"] == "ok" for row in rows), rows


def _unused_port() -> int:
    """A port of this machine nobody listens on (bound, then released)."""
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow            # four commands of ≈ 2 s each
def test_an_unreachable_scheduler_is_a_configuration_error_before_any_case(fmu_dir, tmp_path):
    """A typo or a cluster not up yet: once a 30 s wait, Dask's traceback, "internal error"
    and exit 1 in compare, sweep, tune and postcritical; now exit 2 naming the address and
    the fix after --scheduler-timeout, and no output folder."""
    address = f"tcp://127.0.0.1:{_unused_port()}"
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[sweep]\nvehicle_fmu = "{fmu_dir / "vehicle.fmu"}"\nanalysis = "linearize"'
                     f'\n[axes]\njoint = ["{fmu_dir / "joint_A.fmu"}"]\n')
    tune = tmp_path / "t.toml"
    tune.write_text(f'[tune]\njoint = "{fmu_dir / "joint_linear.fmu"}"\nvehicle_fmu = '
                    f'"{fmu_dir / "vehicle.fmu"}"\nloads = ["empty"]\ntrials = 8\n[free]\n'
                    'c_nms_per_rad = [1e3, 1e5]\n[require]\nv_crit_kmh = ">= 60"\n'
                    '[minimize]\nobjective = "c_eq_nms_per_rad"\n')
    commands = {"compare": ["compare", "--no-step-check", fmu_dir / "joint_A.fmu", "--vehicle",
                            fmu_dir / "vehicle.fmu"],
                "sweep": ["sweep", sweep], "tune": ["tune", tune],
                "postcritical": ["postcritical", "--joint", fmu_dir / "joint_A.fmu",
                                 "--vehicle", fmu_dir / "vehicle.fmu"]}
    for name, args in commands.items():
        out = tmp_path / f"out_{name}"
        r = cli(*args, "--out", out, "--scheduler", address, "--scheduler-timeout", "1")
        assert r.returncode == 2, (name, r.stderr)
        assert f"error: --scheduler {address}: cannot reach the Dask scheduler within 1 s" \
            in r.stderr and "dask scheduler" in r.stderr, (name, r.stderr)
        assert "Traceback" not in r.stderr and "internal error" not in r.stderr, name
        assert not out.exists() or not any(out.iterdir()), name
