"""The Python API's run of a supplier's joint is the CLI's (issue 42): ``isolate="auto"`` runs
the whole run in a supervised child on the stepping core, not call by call through a worker.

A supplier's FMU here is tests/data/kv_joint (compiled by the test, not by our build). Truths:
the same run in this process (``isolate="never"``) gives the same columns bit for bit and the
same verdict; ``buscosim run`` of it writes the same trace bytes; a segfault in the FMU is a
``failed`` outcome naming the call, the calling interpreter lives on and TMPDIR is left empty.
"""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from tests.cosim.util import KV_MAP, cli

PARAMS = ("joint.c=5e3", "joint.k=2e4")


def _opts(fmu_dir, kv_fmu, **changes):
    from cosim.bus.system import RunOptions
    return RunOptions(**{"joint_fmu": str(kv_fmu), "joint_map": KV_MAP,
                         "vehicle_fmu": str(fmu_dir / "vehicle.fmu"), "stop_s": 12.0,
                         "params": PARAMS, **changes})


def test_a_suppliers_joint_runs_supervised_with_the_in_process_result(fmu_dir, kv_fmu,
                                                                       tmp_path):
    import cosim
    from cosim.analysis.supervised_run import needs_supervision
    from cosim.bus.system import default_system
    from cosim.master import System
    opts = _opts(fmu_dir, kv_fmu)
    assert needs_supervision(opts, System(default_system(opts)[0]))      # a supplier's
    here = cosim.run_bus(opts, isolate="never")
    away = cosim.run_bus(opts, csv_path=tmp_path / "api.csv")
    assert away.status == here.status == "ok" and away.result.engine == "core"
    a, b = away.data(), here.data()
    assert list(a) == list(b) and all(np.array_equal(a[k], b[k]) for k in a)
    assert (away.word, away.verdict.growth_rate_per_s) == (here.word,
                                                           here.verdict.growth_rate_per_s)
    assert away.sidecar_path is not None and away.sidecar_path.is_file()
    frame = away.frame                             # a notebook's view of the same numbers
    assert list(frame.columns) == list(a) and np.array_equal(frame["time_s"], a["time_s"])
    assert frame.attrs["units"]["vehicle.theta_rad"] == "rad"
    assert repr(away) == (f"RunOutcome(status='ok', word={away.word!r}, sentence="
                          f"{away.sentence!r}, sidecar={str(away.sidecar_path)!r})")
    summary = away._repr_html_()
    assert away.word in summary and f"{away.verdict.growth_rate_per_s:+.4f}" in summary
    import base64
    import re
    png = re.search(r"data:image/png;base64,([A-Za-z0-9+/=]+)", summary)   # the run's plot
    assert png and base64.b64decode(png.group(1)).startswith(b"\x89PNG")
    r = cli("run", "--joint", kv_fmu, "--joint-map", KV_MAP, "--vehicle", fmu_dir / "vehicle.fmu",
            *[a for p in PARAMS for a in ("--param", p)], "--stop-time", 12,
            "--out", tmp_path / "cli.csv", "--quiet")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "cli.csv").read_bytes() == (tmp_path / "api.csv").read_bytes()


@pytest.mark.parametrize("isolate", ["auto", "always"])
def test_a_segfaulting_suppliers_fmu_fails_the_run_not_the_caller(fmu_dir, kv_fmu, tmp_path,
                                                                 isolate):
    """In a fresh interpreter (its TMPDIR our own): the crash at 2 s is a failed outcome that
    names fmi2DoStep, the partial trace is finished, the interpreter prints after it (the
    whole run in a supervised process, or the FMU in its worker)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    script = textwrap.dedent(f"""
        import cosim
        from cosim.bus.system import RunOptions
        opts = RunOptions(joint_fmu={str(kv_fmu)!r}, joint_map={KV_MAP!r},
                          vehicle_fmu={str(fmu_dir / "vehicle.fmu")!r}, stop_s=12.0,
                          params={PARAMS + ("joint.crash_at_s=2",)!r}, isolate={isolate!r})
        out = cosim.run_bus(opts, csv_path={str(tmp_path / "crash.csv")!r})
        print("STATUS", out.status, out.word)
        print("REASON", out.result.reason)
        print("ROWS", len(out.data()["time_s"]))
        print("ALIVE")
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       env={**os.environ, "TMPDIR": str(tmp)})
    assert r.returncode == 0 and "ALIVE" in r.stdout, r.stdout + r.stderr
    assert "STATUS failed failed" in r.stdout
    reason = next(line for line in r.stdout.splitlines() if line.startswith("REASON"))
    assert "crashed with signal 11 (SIGSEGV) in fmi2DoStep(t = 2 s" in reason, reason
    rows = int(next(line for line in r.stdout.splitlines() if line.startswith("ROWS")).split()[1])
    assert 1500 <= rows <= 2001                       # up to the crash at 2 s
    assert (tmp_path / "crash.json").is_file()
    assert list(tmp.iterdir()) == []                  # nothing extracted is left


def test_under_never_a_crash_in_the_stepping_fails_the_run_and_the_interpreter_goes_on(
        fmu_dir, kv_fmu, tmp_path):
    """``isolate="never"``: the FMU runs in the caller's process. Its crash in the core's
    stepping is recovered (cosim.master.recover_crashes): the outcome is ``failed`` naming
    fmi2DoStep in the supervised run's words, the pair is finished, a BuscosimWarning says
    the FMU may have damaged the process's memory, TMPDIR is left empty and the interpreter
    runs the next case (before: it died, by SIGSEGV, later by the crash guard's exit 3)."""
    import json
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    script = textwrap.dedent(f"""
        import cosim, warnings
        kw = dict(joint_fmu={str(kv_fmu)!r}, joint_map={KV_MAP!r},
                  vehicle_fmu={str(fmu_dir / "vehicle.fmu")!r}, stop_s=12.0, isolate="never")
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            out = cosim.run_bus(params={PARAMS + ("joint.crash_at_s=2",)!r},
                                csv_path={str(tmp_path / "crash.csv")!r}, **kw)
        print("STATUS", out.status, out.word)
        print("REASON", out.result.reason)
        print("WARNED", any("may have damaged" in str(w.message) for w in seen))
        again = cosim.run_bus(params={PARAMS!r}, **kw)
        print("AGAIN", again.status, again.word)
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       env={**os.environ, "TMPDIR": str(tmp)})
    assert r.returncode == 0, r.stdout + r.stderr
    assert "STATUS failed failed" in r.stdout and "WARNED True" in r.stdout
    reason = next(line for line in r.stdout.splitlines() if line.startswith("REASON"))
    assert "crashed with signal 11 (SIGSEGV) in fmi2DoStep(t = 2 s" in reason, reason
    assert "AGAIN ok stable" in r.stdout, r.stdout
    side = json.loads((tmp_path / "crash.json").read_text())
    assert side["status"] == "failed" and "fmi2DoStep(t = 2 s" in side["reason"]
    assert (tmp_path / "crash.csv").is_file()
    assert list(tmp.iterdir()) == []


def test_under_never_an_abort_is_left_to_the_crash_guard(fmu_dir, kv_fmu, tmp_path):
    """SIGABRT is not recovered (glibc aborts with its allocator's lock held on a heap the
    FMU corrupted: the next allocation would wait for ever): the crash guard finishes the
    pair ``failed`` naming the call and the signal, exit 3, TMPDIR empty."""
    import json
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    script = textwrap.dedent(f"""
        import cosim, warnings
        warnings.simplefilter("ignore")
        cosim.run_bus(joint_fmu={str(kv_fmu)!r}, joint_map={KV_MAP!r},
                      vehicle_fmu={str(fmu_dir / "vehicle.fmu")!r}, stop_s=6.0,
                      params={PARAMS + ("joint.abort_at_s=2",)!r}, isolate="never",
                      csv_path={str(tmp_path / "abort.csv")!r})
        print("NOT REACHED")
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       env={**os.environ, "TMPDIR": str(tmp)})
    assert r.returncode == 3 and "NOT REACHED" not in r.stdout, r.stdout + r.stderr
    side = json.loads((tmp_path / "abort.json").read_text())
    assert side["status"] == "failed"
    assert "signal 6 (SIGABRT) in fmi2DoStep(t = 2 s" in side["reason"], side["reason"]
    assert list(tmp.iterdir()) == []


def test_a_convention_warning_reaches_the_caller_as_a_python_warning(fmu_dir, kv_fmu):
    import cosim
    from cosim.master import BuscosimWarning
    flipped = KV_MAP.replace("torque_nm=Mz*-1", "torque_nm=Mz")
    with pytest.warns(BuscosimWarning, match="torque"):
        out = cosim.run_bus(_opts(fmu_dir, kv_fmu, joint_map=flipped))
    assert out.joint_check is not None and out.joint_check.warning


@pytest.mark.slow          # PythonFMU runs in fresh processes
def test_a_pythonfmu_joint_runs_again_when_the_cell_is_run_again(fmu_dir, tmp_path):
    """One instance per process for a PythonFMU binary: each API run of it goes to a child,
    so the second run in the same interpreter works and equals the first."""
    from cosim.bus.build import build_linear_joint
    joint = build_linear_joint(tmp_path, backend="pythonfmu")
    script = textwrap.dedent(f"""
        import numpy as np, cosim
        runs = [cosim.run_bus(joint_fmu={str(joint)!r}, stop_s=8.0,
                              vehicle_fmu={str(fmu_dir / "vehicle.fmu")!r},
                              params=("joint.c_nms_per_rad=5000", "joint.k_nm_per_rad=20000"))
                for _ in range(2)]
        a, b = (r.data()["vehicle.theta_rad"] for r in runs)
        print("STATUS", [r.status for r in runs], np.array_equal(a, b), abs(a).max() > 0)
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "STATUS ['ok', 'ok'] True True" in r.stdout, r.stdout + r.stderr


@pytest.mark.parametrize("joint", ["ours", "supplier"])
def test_the_api_progress_bar_follows_the_run_in_this_process_and_in_the_child(
        fmu_dir, kv_fmu, tmp_path, joint):
    """``progress=True``: a tqdm.auto bar (text here: not a notebook) that reaches the stop
    time, whether the run steps here (our joint) or in the supervised child (a supplier's);
    off by default."""
    import subprocess
    import sys
    fmu, extra = (fmu_dir / "joint_A.fmu", "") if joint == "ours" else \
        (kv_fmu, f", joint_map={KV_MAP!r}")
    for progress in (True, False):
        script = (f"import cosim; o = cosim.run_bus(joint_fmu={str(fmu)!r}, vehicle_fmu="
                  f"{str(fmu_dir / 'vehicle.fmu')!r}, stop_s=3.0, progress={progress}{extra});"
                  " print(o.status)")
        r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                           timeout=600)
        assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stderr
        assert ("co-simulation: 100%" in r.stderr and "3.0/3.0" in r.stderr) == progress, \
            r.stderr


def test_a_notebook_run_leaves_no_resource_warning(fmu_dir, kv_fmu, tmp_path):
    """`python -W always`: runs whose outcomes are dropped unwritten (ours in this process,
    a supplier's supervised, a step check's run at h/2) leave no unclosed spool file and no
    extraction folder for the interpreter's exit to clean up (each said ResourceWarning)."""
    script = textwrap.dedent(f"""
        import cosim
        kw = dict(vehicle_fmu={str(fmu_dir / "vehicle.fmu")!r}, stop_s=2.0)
        cosim.run_bus(joint_fmu={str(fmu_dir / "joint_A.fmu")!r}, step_check=True, **kw)
        cosim.run_bus(joint_fmu={str(kv_fmu)!r}, joint_map={KV_MAP!r}, params={PARAMS!r},
                      **kw)
        print("ran")
    """)
    env = dict(os.environ, TMPDIR=str(tmp_path))
    r = subprocess.run([sys.executable, "-W", "always", "-c", script], capture_output=True,
                       text=True, env=env)
    assert r.returncode == 0 and "ran" in r.stdout, r.stderr
    assert "ResourceWarning" not in r.stderr, r.stderr
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith("buscosim_")]
