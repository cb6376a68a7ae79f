"""Studies check every input and output before a worker starts, and end cleanly on Ctrl-C
at any moment (issue 24, items 5 and 6)."""
import signal
import subprocess
import sys
import time

import pytest

from cosim.cli import main

from ..util import cli, tagged_env, tagged_processes


@pytest.mark.parametrize("case", ["out-is-a-file", "no-vehicle"])
def test_compare_refuses_bad_outputs_and_inputs_before_any_worker(fmu_dir, tmp_path, case):
    out, vehicle = tmp_path / "cmp", fmu_dir / "vehicle.fmu"
    if case == "out-is-a-file":
        out.write_text("not a folder\n")
    else:
        vehicle = tmp_path / "missing.fmu"
    r = cli("compare", "--no-step-check", fmu_dir / "joint_B.fmu", "--vehicle", vehicle, "--loads", "full",
            "--speeds-kmh", "60", "--stop-time", "20", "--out", out)
    assert r.returncode == 2, r.stderr
    assert "local workers" not in r.stderr               # nothing started
    words = "is a file, not a folder" if case == "out-is-a-file" else \
        "missing.fmu: no such FMU file (--vehicle"
    assert words in r.stderr


def test_two_outputs_of_one_command_never_share_a_file(tmp_path, capsys):
    same = tmp_path / "x"
    assert main(["map", "--load", "full", "--c", "1e4", "--k", "2e4", "--plot", str(same),
                 "--csv", str(same)]) == 2
    assert "--csv and --plot are the same file" in capsys.readouterr().err
    assert not same.exists()


def test_ctrl_c_while_the_cluster_starts_is_one_line_and_leaves_no_process(fmu_dir, tmp_path):
    """SIGINT just after the command said it starts its workers (its readiness line): exit
    130, no Dask traceback, how to resume, and none of its processes left."""
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "compare", "--no-step-check",
                             str(fmu_dir / "joint_B.fmu"), "--vehicle",
                             str(fmu_dir / "vehicle.fmu"), "--loads", "full", "--speeds-kmh",
                             "60", "--stop-time", "20", "--jobs", "2", "--out",
                             str(tmp_path / "cmp")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=tagged_env(str(tmp_path)))
    first = proc.stderr.readline()
    assert "local workers" in first
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "run the same command again to resume" in err
    assert len(err.strip().splitlines()) == 1, err
    deadline = time.monotonic() + 30
    while tagged_processes(str(tmp_path), "python") and time.monotonic() < deadline:
        time.sleep(0.1)
    assert tagged_processes(str(tmp_path), "python") == []
