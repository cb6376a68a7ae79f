"""Nothing lost, nothing left (issue 21): in-process hangs and segfaults, hangs at the ends of
an FMU's life, killed masters, signals at any moment, write errors. Each test asserts the exit
code, the message, a valid trace (its sha256 as its sidecar says) and that nothing it started
is left: files in its folders, extracted FMUs in its TMPDIR, processes carrying its tag."""
import hashlib
import json
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from ...util import KV_MAP, deadline_s, tagged_env, tagged_processes, timeout_for

KV = ("--joint-map", KV_MAP, "--param", "joint.c=5e3", "--param", "joint.k=2e4")


def _env(tmp_path, **extra) -> dict:
    (tmp_path / "tmp").mkdir(exist_ok=True)
    return {**tagged_env(str(tmp_path)), "TMPDIR": str(tmp_path / "tmp"), **extra}


def _args(fmu_dir, joint, out, *extra):
    return [sys.executable, "-m", "cosim.cli", "run", "--quiet", "--vehicle",
            str(fmu_dir / "vehicle.fmu"), "--joint", str(joint), "--out", str(out),
            *map(str, extra)]


def _run(fmu_dir, joint, out, *extra, env):
    t0 = time.monotonic()
    r = subprocess.run(_args(fmu_dir, joint, out, *extra), capture_output=True, text=True,
                       timeout=300, env=env)
    return r, time.monotonic() - t0


def _valid_pair(csv: Path) -> tuple[dict, pd.DataFrame]:
    side = json.loads(csv.with_suffix(".json").read_text())
    assert side["csv_sha256"] == hashlib.sha256(csv.read_bytes()).hexdigest()
    return side, pd.read_csv(csv)


def _valid_partial(folder: Path, stem: str) -> tuple[dict, pd.DataFrame]:
    """The pair a dead run left: its sidecar names the bytes on disk and their sha256."""
    [side_path] = folder.glob(f"{stem}.partial-*.json")
    side = json.loads(side_path.read_text())
    data = side_path.with_suffix(".csv").read_bytes()
    assert side["status"] == "unfinished" and len(data) >= side["csv_bytes"]
    assert hashlib.sha256(data[:side["csv_bytes"]]).hexdigest() == side["csv_sha256"]
    return side, pd.read_csv(side_path.with_suffix(".csv"))


def _nothing_left(tmp_path, expected=()):
    out = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert out == sorted(expected), out
    assert list((tmp_path / "tmp").glob("buscosim_*")) == []      # extracted FMUs, spools
    left = tagged_processes(str(tmp_path), "cosim")
    assert left == [], [Path(f"/proc/{p}/cmdline").read_bytes() for p in left]


def _wait_line(stream, words: str, timeout_s: float = 120) -> None:
    """Read the child's stderr until a line with ``words`` (its readiness)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = stream.readline()
        if not line:
            break
        if words in line:
            return
    pytest.fail(f"the child never said {words!r}")


@pytest.mark.parametrize("fault, isolate, words, last_t", [
    (("--param", "joint.hang_at_s=2"), "never",
     "joint (kv_joint.fmu): fmi2DoStep(t = 2 s, h = 0.001 s) did not return within {} s (in "
     "process: the FMU was not stopped", 2.0),
    (("--param", "joint.hang_in_terminate=1"), "never",
     "fmi2Terminate did not return within {} s (in process", 5.0),
    ((), "never", "fmi2Instantiate did not return within {} s (in process", None),
    pytest.param(("--param", "joint.hang_in_terminate=1"), "always",
                 "fmi2Terminate/fmi2FreeInstance at t = 4.999 s did not return within {} s",
                 5.0, marks=pytest.mark.slow),            # 8-10 s: a worker's deadline
    pytest.param((), "always", "fmi2Instantiate did not return within {} s", None,
                 marks=pytest.mark.slow)],
    ids=["dostep-in-process", "terminate-in-process", "instantiate-in-process",
         "terminate-isolated", "instantiate-isolated"])
def test_a_call_that_never_returns_ends_the_run_with_its_trace(
        fmu_dir, kv_fmu, tmp_path, fault, isolate, words, last_t):
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "h.csv"
    hang_in_instantiate = {} if fault else {"KV_JOINT_HANG_IN_INSTANTIATE": "1"}
    base, base_s = _run(fmu_dir, kv_fmu, tmp_path / "out" / "base.csv", *KV, "--stop-time", 5,
                        "--isolate", isolate, env=_env(tmp_path))
    assert base.returncode == 0, base.stderr
    timeout = timeout_for(base_s)         # the healthy run bounds any one of its calls
    words = words.format(timeout)
    r, took_s = _run(fmu_dir, kv_fmu, out, *KV, *fault, "--stop-time", 5, "--isolate", isolate,
                     "--step-timeout", timeout, env=_env(tmp_path, **hang_in_instantiate))
    assert r.returncode == 3 and words in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    # the deadline plus the run itself (measured: 2.5-3 s over the baseline idle)
    assert took_s < deadline_s(base_s, waited_s=timeout)
    side, rows = _valid_pair(out)
    assert side["status"] == "failed" and words in side["reason"]
    if last_t is None:
        assert rows.empty
    else:
        assert rows["time_s"].iloc[-1] == pytest.approx(last_t, abs=1e-9)
        assert side["failed_at_s"] == pytest.approx(last_t, abs=1e-9)
    _nothing_left(tmp_path, ["base.csv", "base.json", "h.csv", "h.json"])


def test_a_segfault_in_a_supervised_run_is_exit_3_with_the_call_and_the_whole_trace(
        fmu_dir, kv_fmu, tmp_path):
    """--isolate auto (the default): the run goes whole in a supervised process, the
    third-party FMU in it on the core; a segfault in the 2001st fmi2DoStep is exit 3 naming
    the call, and the pair holds every step up to it — byte for byte the trace of the same
    run stopped at 2 s — with nothing left in TMPDIR."""
    (tmp_path / "out").mkdir()
    ref, _ = _run(fmu_dir, kv_fmu, tmp_path / "out" / "ref.csv", *KV, "--stop-time", 2,
                  env=_env(tmp_path))
    assert ref.returncode == 0, ref.stderr
    assert _valid_pair(tmp_path / "out" / "ref.csv")[0]["engine"] == "core"
    out = tmp_path / "out" / "s.csv"
    r, _ = _run(fmu_dir, kv_fmu, out, *KV, "--param", "joint.crash_at_s=2", "--stop-time", 30,
                "--plot", tmp_path / "out" / "s.png", env=_env(tmp_path))
    assert r.returncode == 3, r.stderr
    assert (tmp_path / "out" / "s.png").stat().st_size > 0      # drawn from the kept trace
    assert "joint (kv_joint.fmu): the FMU crashed with signal 11 (SIGSEGV) in fmi2DoStep(" \
           "t = 2 s, h = 0.001 s)" in r.stderr
    side, rows = _valid_pair(out)
    assert side["status"] == "failed" and side["failed_at_s"] == pytest.approx(2.0, abs=1e-9)
    assert out.read_bytes() == (tmp_path / "out" / "ref.csv").read_bytes()
    assert side["rows"] == len(rows) == 2001
    _nothing_left(tmp_path, ["ref.csv", "ref.json", "s.csv", "s.json", "s.png"])


@pytest.mark.parametrize("isolate, engine", [("never", "core"), ("never", "python"),
                                             ("always", "auto")])
def test_a_segfault_under_every_isolate_choice_is_exit_3_with_a_finished_pair(
        fmu_dir, kv_fmu, tmp_path, isolate, engine):
    """--isolate never: the crash guard turns the crashed process into the finisher (the
    FMU call named, the pair finished, the extracted FMUs removed); --isolate always: the
    FMU's own process dies. Exit 3 with the call, a finished pair with status failed, the
    plot drawn from it, nothing left in TMPDIR. On the core every step up to the crash is
    kept (the chunk it died in from the arena); the Python loop keeps what it had written
    (its recorder writes every 64 rows or so here: at least 1900 of the 2000)."""
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "s.csv"
    r, _ = _run(fmu_dir, kv_fmu, out, *KV, "--param", "joint.crash_at_s=2", "--stop-time", 30,
                "--isolate", isolate, "--plot", tmp_path / "out" / "s.png",
                env=_env(tmp_path, BUSCOSIM_ENGINE=engine))
    assert r.returncode == 3, r.stderr
    assert "joint (kv_joint.fmu): the FMU crashed with signal 11 (SIGSEGV) in fmi2DoStep(" \
           "t = 2 s, h = 0.001 s)" in r.stderr
    side, rows = _valid_pair(out)
    assert side["status"] == "failed" and side.get("rows", len(rows)) == len(rows)
    assert (tmp_path / "out" / "s.png").stat().st_size > 0
    if isolate == "never" and engine == "core":
        assert len(rows) == 2001 and side["failed_at_s"] == pytest.approx(2.0, abs=1e-9)
    else:
        assert 1900 <= len(rows) <= 2001
        assert rows["time_s"].iloc[-1] == pytest.approx(side["failed_at_s"], abs=1e-9)
    _nothing_left(tmp_path, ["s.csv", "s.json", "s.png"])


def test_a_killed_master_leaves_a_valid_partial_trace_and_its_worker_ends(
        fmu_dir, kv_fmu, tmp_path):
    """SIGKILL while the isolated FMU hangs: the worker notices (its request pipe hangs up),
    removes its extracted FMU and ends; the partial pair says what was recorded."""
    (tmp_path / "out").mkdir()
    proc = subprocess.Popen(_args(fmu_dir, kv_fmu, tmp_path / "out" / "k.csv", *KV,
                                  "--param", "joint.hang_at_s=0", "--isolate", "always",
                                  "--stop-time", 60, "--verbose"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=_env(tmp_path))
    _wait_line(proc.stderr, "kv_joint: hanging in fmi2DoStep")
    workers = tagged_processes(str(tmp_path), "cosim.master.slaves.isolated_worker")
    assert len(workers) == 2                        # the vehicle's and the joint's
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 30
    while tagged_processes(str(tmp_path), "cosim") and time.monotonic() < deadline:
        time.sleep(0.1)
    side, rows = _valid_partial(tmp_path / "out", "k")
    assert side["rows"] == 0 and rows.empty and side["pid"] == proc.pid
    partial = sorted(p.name for p in (tmp_path / "out").iterdir())
    _nothing_left(tmp_path, partial)                # only the partial pair


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_an_in_process_fmu_hangs_is_exit_130_with_the_trace(
        fmu_dir, kv_fmu, tmp_path, sig):
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "i.csv"
    started = time.monotonic()
    proc = subprocess.Popen(_args(fmu_dir, kv_fmu, out, *KV, "--param", "joint.hang_at_s=1",
                                  "--isolate", "never", "--stop-time", 60),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=_env(tmp_path))
    _wait_line(proc.stderr, "kv_joint: hanging in fmi2DoStep")
    t0 = time.monotonic()
    proc.send_signal(sig)
    rest = proc.communicate(timeout=60)[1]
    assert proc.returncode == 130, rest
    # the grace is 0.5 s (measured 0.6 s in all); the rest within the start-up's time
    assert time.monotonic() - t0 < deadline_s(t0 - started, waited_s=0.5)
    side, rows = _valid_pair(out)
    assert side["status"] == "interrupted" and "fmi2DoStep(t = 1 s" in side["reason"]
    assert rows["time_s"].iloc[-1] == pytest.approx(1.0, abs=1e-9)
    _nothing_left(tmp_path, ["i.csv", "i.json"])


def test_a_write_error_while_streaming_is_exit_4_and_keeps_the_previous_pair(fmu_dir,
                                                                            tmp_path):
    """A file-size limit makes the kernel refuse the CSV's writes (EFBIG, like ENOSPC)."""
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "w.csv"
    out.write_text("old csv\n")
    out.with_suffix(".json").write_text("old sidecar\n")

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (2_000_000, 2_000_000))
    r = subprocess.run(_args(fmu_dir, fmu_dir / "joint_A.fmu", out, "--stop-time", 60),
                       capture_output=True, text=True, timeout=300, env=_env(tmp_path),
                       preexec_fn=limit)
    assert r.returncode == 4, r.stderr
    assert "output error: cannot write" in r.stderr and "Traceback" not in r.stderr
    assert out.read_text() == "old csv\n"
    assert out.with_suffix(".json").read_text() == "old sidecar\n"
    _nothing_left(tmp_path, ["w.csv", "w.json"])


def _catches_sigterm(pid: int) -> bool:
    """The child has a handler for SIGTERM (Python itself installs none): ours is in place."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) & (1 << (signal.SIGTERM - 1)))
    return False


@pytest.mark.parametrize("delay_s", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_in_the_first_instants_is_exit_130_never_a_traceback(fmu_dir, tmp_path, sig,
                                                                      delay_s):
    (tmp_path / "out").mkdir()
    proc = subprocess.Popen(_args(fmu_dir, fmu_dir / "joint_A.fmu", tmp_path / "out" / "e.csv",
                                  "--stop-time", 5), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env(tmp_path))
    deadline = time.monotonic() + 60
    while not _catches_sigterm(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.002)
    time.sleep(delay_s)        # deliberate: the moment after readiness under test
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    if proc.returncode in (0, -sig):
        # the run was over before the signal came; -sig: it came while the interpreter was
        # ending (Python restores the default action of signals last, after every output
        # is closed; a shell shows 128 + sig, the same as our 130 for SIGINT). Either way
        # the run's pair is complete.
        side, rows = _valid_pair(tmp_path / "out" / "e.csv")
        assert side["status"] == "ok" and rows["time_s"].iloc[-1] == pytest.approx(5.0)
        return
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    left = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert left in ([], ["e.csv", "e.json"])   # nothing, or the interrupted run's pair


@pytest.mark.parametrize("fault, words", [
    ("joint.fail_at_s=3", "[error] kv_joint: failure requested by fail_at_s"),
    ("joint.hang_at_s=3", "[stdout] kv_joint: hanging in fmi2DoStep at t = 3 s")])
@pytest.mark.slow
def test_an_isolated_fmu_flooding_stdout_runs_and_its_last_lines_name_the_failure(
        fmu_dir, kv_fmu, tmp_path, fault, words):
    """100 lines per step (300 000 lines, 17 MB) from an isolated FMU: drained while the
    master waits (never a blocked worker), kept as the FMU log's last 200 lines."""
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "p.csv"
    flood = (*KV, "--param", "joint.print_per_step=100", "--isolate", "always")
    base, base_s = _run(fmu_dir, kv_fmu, tmp_path / "out" / "b.csv", *flood, "--stop-time", 1,
                        env=_env(tmp_path))      # the baseline: a healthy second of the flood
    assert base.returncode == 0, base.stderr[-2000:]
    r, _ = _run(fmu_dir, kv_fmu, out, *flood, "--param", fault, "--stop-time", 5,
                "--step-timeout", timeout_for(base_s, floor_s=5), env=_env(tmp_path))
    assert r.returncode == 3 and words in r.stderr, r.stderr[-2000:]
    # without --verbose only the failure message's tail of the log (3 entries, twice)
    assert (r.stderr + r.stdout).count("of a chatty FMU's log") <= 6
    side, rows = _valid_pair(out)
    assert side["status"] == "failed" and rows["time_s"].iloc[-1] == pytest.approx(3.0)
    _nothing_left(tmp_path, ["b.csv", "b.json", "p.csv", "p.json"])
