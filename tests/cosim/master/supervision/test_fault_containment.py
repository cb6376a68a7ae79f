"""Fault containment and safe outputs (issue 11): isolated FMUs that hang or crash, signals,
output paths, size estimates, the CSV + sidecar pair."""
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from ...util import (HANG_ONLY_S, bus_system_toml, KV_MAP, cli, deadline_s, rewrite_fmu,
                    tagged_env, tagged_processes, timeout_for)

KV = ("--joint-map", KV_MAP, "--param", "joint.c=5e3", "--param", "joint.k=2e4")


def _run(fmu_dir, joint, out, *extra):
    return cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", joint,
               "--stop-time", "10", "--out", out, *extra, env=tagged_env(str(Path(out).parent)))


def _workers_left(tmp_path) -> int:
    """Slave workers left by the runs of this test (tagged with its folder's name)."""
    return len(tagged_processes(str(tmp_path), "cosim.master.slaves.isolated_worker"))


@pytest.mark.parametrize("hook, words", [
    ("hang_at_s", "did not return within {} s (the FMU hangs"),
    ("crash_at_s", "the FMU crashed with signal 11 (SIGSEGV) in fmi2DoStep(t = 2 s")])
def test_a_hanging_or_crashing_third_party_fmu_fails_the_run_not_the_master(
        fmu_dir, kv_fmu, tmp_path, hook, words):
    t0 = time.monotonic()                       # the baseline: the same run, healthy
    ok = _run(fmu_dir, kv_fmu, tmp_path / "ok.csv", *KV)
    t1 = time.monotonic()
    assert ok.returncode == 0, ok.stderr
    timeout = timeout_for(t1 - t0, floor_s=3)   # the healthy run bounds any one of its calls
    words = words.format(timeout)
    r = _run(fmu_dir, kv_fmu, tmp_path / "f.csv", *KV, "--param", f"joint.{hook}=2",
             "--step-timeout", str(timeout))
    assert time.monotonic() - t1 < deadline_s(t1 - t0, waited_s=timeout)
    assert r.returncode == 3 and words in r.stderr, r.stderr
    side = json.loads((tmp_path / "f.json").read_text())
    assert side["status"] == "failed" and side["failed_at_s"] == pytest.approx(2.0)
    assert pd.read_csv(tmp_path / "f.csv")["time_s"].iloc[-1] == pytest.approx(2.0)
    assert _workers_left(tmp_path) == 0


@pytest.mark.slow          # 7-9 s: a worker's own deadline / a whole tune round
def test_a_hang_in_an_isolated_worker_ends_at_that_calls_own_deadline(fmu_dir, kv_fmu,
                                                                     tmp_path):
    """--isolate always: each FMU in a worker, each call with a deadline of its own (the
    worker is killed when it passes). The run ends within the step timeout plus the time of a
    healthy run: a deadline 10× too long (issue 46: reached only by a slow test) ends late."""
    t0 = time.monotonic()
    short = ("--isolate", "always", "--stop-time", "3")
    ok = _run(fmu_dir, kv_fmu, tmp_path / "ok.csv", *KV, *short)
    t1 = time.monotonic()
    assert ok.returncode == 0, ok.stderr
    timeout = timeout_for(t1 - t0, floor_s=2)
    r = _run(fmu_dir, kv_fmu, tmp_path / "h.csv", *KV, "--param", "joint.hang_at_s=2",
             "--step-timeout", str(timeout), *short)
    assert time.monotonic() - t1 < deadline_s(t1 - t0, waited_s=timeout)
    assert r.returncode == 3, r.stderr
    assert f"did not return within {timeout} s (the FMU hangs; --step-timeout); its worker " \
        "process was killed" in r.stderr
    assert _workers_left(tmp_path) == 0


def test_isolated_and_in_process_runs_are_identical(fmu_dir, tmp_path):
    for mode in ("never", "always"):
        r = _run(fmu_dir, fmu_dir / "joint_B.fmu", tmp_path / f"{mode}.csv", "--stop-time", "3",
                 "--isolate", mode)
        assert r.returncode == 0, r.stderr
    assert (tmp_path / "never.csv").read_bytes() == (tmp_path / "always.csv").read_bytes()


def _wait_until_recording(proc, folder, stem, rows: int = 8192, timeout_s: float = 120) -> None:
    """The child's readiness: its partial sidecar says ``rows`` rows are written."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        for side in folder.glob(f"{stem}.partial-*.json"):
            try:
                if json.loads(side.read_text())["rows"] >= rows:
                    return
            except (OSError, ValueError, KeyError):
                pass                         # replaced while we read it
        time.sleep(0.05)
    pytest.fail(f"the run did not record {rows} rows within {timeout_s} s")


@pytest.mark.parametrize("sig, how", [(signal.SIGINT, "default"), (signal.SIGTERM, "default"),
                                      (signal.SIGINT, "system")])
def test_a_signal_ends_a_long_run_with_exit_130_and_the_trace_so_far(fmu_dir, tmp_path, sig,
                                                                     how):
    out = tmp_path / "s.csv"
    if how == "system":
        (tmp_path / "sys").mkdir()
        system = tmp_path / "sys" / "bus.toml"
        system.write_text(bus_system_toml(fmu_dir / "vehicle.fmu", fmu_dir / "joint_A.fmu",
                                          600.0, 0.5, 1000.0))
        what = ["--system", str(system)]
    else:
        what = ["--vehicle", str(fmu_dir / "vehicle.fmu"), "--joint", str(fmu_dir / "joint_A.fmu"),
                "--stop-time", "600"]
    started = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "--quiet", *what,
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _wait_until_recording(proc, tmp_path, "s")
    t0 = time.monotonic()
    proc.send_signal(sig)
    proc.wait(timeout=60)
    # the CSV is written while the run records: only the last chunk is left (0.1 s measured
    # idle), well within the time the process took to start and record 8192 rows (an
    # interrupt that waited for the run's end is caught by the status and failed_at_s below)
    assert time.monotonic() - t0 < deadline_s(t0 - started)
    assert proc.returncode == 130
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "interrupted" and 0 < side["failed_at_s"] < 600
    rows = pd.read_csv(out)
    assert rows["time_s"].iloc[-1] == pytest.approx(side["failed_at_s"], abs=1e-9)
    left = sorted(p.name for p in tmp_path.iterdir() if p.name != "sys")
    assert left == ["s.csv", "s.json"]                                         # no temp files


def test_output_paths_are_refused_before_simulating(fmu_dir, tmp_path):
    vehicle = fmu_dir / "vehicle.fmu"
    before = vehicle.read_bytes()
    r = _run(fmu_dir, fmu_dir / "joint_A.fmu", vehicle)
    assert r.returncode == 2 and "would overwrite the input file" in r.stderr
    assert vehicle.read_bytes() == before
    r = _run(fmu_dir, fmu_dir / "joint_A.fmu", "/dev/null")
    assert r.returncode == 2 and "not a regular file" in r.stderr


def test_a_run_too_large_for_the_disk_is_refused_at_once(fmu_dir, tmp_path):
    t0 = time.monotonic()              # the baseline: the same command, checked, not run
    dry = _run(fmu_dir, fmu_dir / "joint_A.fmu", tmp_path / "x.csv", "--stop-time", "1e9",
               "--dry-run")
    t1 = time.monotonic()
    assert dry.returncode == 0, dry.stderr
    r = _run(fmu_dir, fmu_dir / "joint_A.fmu", tmp_path / "x.csv", "--stop-time", "1e9")
    assert time.monotonic() - t1 < deadline_s(t1 - t0) and r.returncode == 2
    assert "the run would write about" in r.stderr and "--decimation" in r.stderr
    for bad in ("inf", "1e-300"):
        option = "--stop-time" if bad == "inf" else "--step"
        r = _run(fmu_dir, fmu_dir / "joint_A.fmu", tmp_path / "x.csv", option, bad)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr


def test_the_csv_and_its_sidecar_are_a_pair_with_the_umask(fmu_dir, tmp_path):
    r = _run(fmu_dir, fmu_dir / "joint_A.fmu", tmp_path / "p.csv", "--stop-time", "2")
    assert r.returncode == 0, r.stderr
    side = json.loads((tmp_path / "p.json").read_text())
    assert side["csv_sha256"] == hashlib.sha256((tmp_path / "p.csv").read_bytes()).hexdigest()
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "p.csv").stat().st_mode & 0o777 == 0o666 & ~mask


def test_two_concurrent_runs_to_one_name_leave_one_consistent_pair(fmu_dir, tmp_path):
    out = tmp_path / "c.csv"
    procs = [subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--vehicle",
                               str(fmu_dir / "vehicle.fmu"), "--joint",
                               str(fmu_dir / f"joint_{d}.fmu"), "--stop-time", "3", "--out",
                               str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
             for d in ("A", "D")]
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["csv_sha256"] == hashlib.sha256(out.read_bytes()).hexdigest()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv", "c.json"]


def test_a_full_disk_keeps_the_previous_pair_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    """ENOSPC while writing is an OutputError (exit 4); the previous CSV + sidecar stay."""
    import errno
    from types import SimpleNamespace

    import numpy as np

    from cosim.master.results import trace as output
    from cosim.master.errors import OutputError
    csv_path = tmp_path / "t.csv"
    csv_path.write_text("old csv\n")
    csv_path.with_suffix(".json").write_text("old sidecar\n")

    def full(fh, result, table=None):
        fh.write("time_s\n")
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(output, "write_csv", full)
    result = SimpleNamespace(status="ok", failed_at_s=None, reason="", steps_done=1, notices=[],
                             recorder=SimpleNamespace(as_dict=lambda: {"time_s": np.zeros(1)}))
    system = SimpleNamespace(infos={})
    with pytest.raises(OutputError, match="No space left"):
        output.write_results(result, system, csv_path, {})
    assert csv_path.read_text() == "old csv\n"
    assert csv_path.with_suffix(".json").read_text() == "old sidecar\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.json"]


@pytest.mark.slow
def test_ctrl_c_with_pythonfmu_fmus_is_an_interrupt_not_a_fatal_fmu(tmp_path):
    """A signal during a run is honoured between steps, never inside an FMU call (a PythonFMU
    FMU would turn a KeyboardInterrupt in its doStep into fmi2Fatal)."""
    from cosim.bus.build import build_all
    build_all(tmp_path / "py", backend="pythonfmu")
    out = tmp_path / "p.csv"
    started = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--vehicle",
                             str(tmp_path / "py" / "vehicle.fmu"), "--joint",
                             str(tmp_path / "py" / "joint_A.fmu"), "--stop-time", "600",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _wait_until_recording(proc, tmp_path, "p", rows=4096)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)
    assert time.monotonic() - t0 < deadline_s(t0 - started)          # (see above)
    assert proc.returncode == 130
    assert json.loads(out.with_suffix(".json").read_text())["status"] == "interrupted"


def test_broken_fmus_are_fmu_errors_exit_2(fmu_dir, kv_fmu, tmp_path):
    """A bad CRC, a binary that does not load (in and out of process), a GUID mismatch and a
    start value of the wrong type: exit 2 naming the file, no traceback."""
    import re
    import zipfile
    so = "binaries/linux64/joint_B.so"
    data = bytearray((fmu_dir / "joint_B.fmu").read_bytes())
    info = zipfile.ZipFile(fmu_dir / "joint_B.fmu").getinfo(so)
    data[info.header_offset + 30 + len(info.filename) + len(info.extra) + 100] ^= 0xFF
    (tmp_path / "crc.fmu").write_bytes(bytes(data))
    nonelf = rewrite_fmu(kv_fmu, tmp_path / "nonelf.fmu",
                      lambda n, d: b"not a library" if n.endswith(".so") else d)
    guid = rewrite_fmu(fmu_dir / "joint_B.fmu", tmp_path / "guid.fmu", lambda n, d: re.sub(
        rb'guid="\{[^}]*\}"', b'guid="{00000000-0000-0000-0000-000000000000}"', d)
        if n == "modelDescription.xml" else d)
    cases = [((tmp_path / "crc.fmu",), "entry 'binaries/linux64/joint_B.so' is damaged"),
             ((nonelf, *KV, "--isolate", "never"), "cannot load binaries/linux64/kv_joint.so"),
             ((nonelf, *KV, "--isolate", "always"), "cannot load binaries/linux64/kv_joint.so"),
             ((guid,), "GUID does not match"),
             ((fmu_dir / "joint_A.fmu", "--param", "vehicle.held_speed=abc"), "held_speed")]
    for (joint, *extra), words in cases:
        r = _run(fmu_dir, joint, tmp_path / "x.csv", "--stop-time", "1", *extra)
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert _workers_left(tmp_path) == 0


def test_an_fmu_that_needs_its_tool_is_noted_and_a_refusal_names_the_tool(fmu_dir, tmp_path):
    """needsExecutionTool (FMI 2.0.2 §4.3.1): a notice before the run; when such an FMU
    refuses to instantiate (here: its GUID), the error asks whether the tool is installed."""
    import re
    from cosim.bus.system import RunOptions, default_system
    from cosim.master.system.spec import System

    def needs_tool(name, data, guid=False):
        if name != "modelDescription.xml":
            return data
        data = data.replace(b"<CoSimulation ", b'<CoSimulation needsExecutionTool="true" ')
        return re.sub(rb'guid="\{[^}]*\}"', b'guid="{00000000-0000-0000-0000-000000000000}"',
                      data) if guid else data
    ok = rewrite_fmu(fmu_dir / "joint_B.fmu", tmp_path / "tool.fmu", needs_tool)
    spec, _ = default_system(RunOptions(joint_fmu=str(ok), vehicle_fmu=str(fmu_dir / "vehicle.fmu")))
    notes = System(spec).notices
    assert any("joint (tool.fmu) declares needsExecutionTool" in n for n in notes), notes
    bad = rewrite_fmu(fmu_dir / "joint_B.fmu", tmp_path / "tool_guid.fmu",
                   lambda n, d: needs_tool(n, d, guid=True))
    r = cli("run", "--joint", bad, "--vehicle", fmu_dir / "vehicle.fmu", "--stop-time", "1",
            "--out", tmp_path / "x.csv")
    assert r.returncode == 2 and "needsExecutionTool: is buscosim" in r.stderr, r.stderr


def test_an_isolated_fmu_that_prints_to_stdout_does_not_disturb_the_run(tmp_path):
    """Worker replies travel on a pipe of their own: an FMU printing (even bytes shaped like
    the protocol) at every step runs isolated like in process and like fmpy; its text goes to
    its FMU log (on stderr with --verbose), never to the master's stdout."""
    import fmpy
    from ...util import build_c_fmu
    fmu = build_c_fmu(tmp_path, "chatty_fmu")
    results = {}
    for mode, verbose in (("always", "--verbose"), ("always", "--quiet"), ("never", "--quiet")):
        sysfile = tmp_path / f"{mode}.toml"
        sysfile.write_text(f'[experiment]\nstop_s = 0.05\nstep_s = 0.01\nisolate = "{mode}"\n'
                           f'[components.c]\nfmu = "{fmu}"\nstart = {{ u = 1.5 }}\n')
        r = cli("run", "--system", sysfile, "--quiet", verbose, "--out",
                tmp_path / f"{mode}{verbose}.csv", "--step-timeout", str(HANG_ONLY_S),
                env=tagged_env(str(tmp_path)))
        assert r.returncode == 0, r.stderr
        results[mode, verbose] = (pd.read_csv(tmp_path / f"{mode}{verbose}.csv"), r)
    isolated, r = results["always", "--verbose"]
    assert "[c] stdout: chatty_fmu: hello from c" in r.stderr and " step 5" in r.stderr
    assert " step 1" not in r.stdout and "hello" not in r.stdout
    quiet = results["always", "--quiet"][1]
    assert "hello" not in quiet.stderr + quiet.stdout
    pd.testing.assert_frame_equal(isolated, results["never", "--quiet"][0])
    ref = fmpy.simulate_fmu(str(fmu), stop_time=0.05, step_size=0.01, output_interval=0.01,
                            start_values={"u": 1.5}, output=["y", "n"])
    assert list(isolated["c.n"]) == list(ref["n"]) and list(isolated["c.y"]) == list(ref["y"])
    assert _workers_left(tmp_path) == 0
