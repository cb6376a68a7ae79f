"""The crash guard's own rules (cosim/master/supervision/crash_guard.py); what a crash under it
gives is in test_crash_consistency.py (a segfault under every --isolate choice)."""
import os
import tempfile
from pathlib import Path

from cosim.master import crash_guarded

FINISHER = ["python", "{state}", "{signal}"]


def _files():
    return sorted(Path(tempfile.gettempdir()).glob(f"buscosim_crash_{os.getpid()}.*"))


def test_the_guard_keeps_its_files_while_it_runs_and_removes_them_after(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    tempfile.tempdir = None                      # gettempdir() reads TMPDIR again
    try:
        with crash_guarded(["a", "b"], {"out": "x.csv"}, FINISHER) as why:
            assert why is None
            assert [p.suffix for p in _files()] == [".arena", ".state"]
        assert _files() == []
    finally:
        tempfile.tempdir = None


def test_a_state_that_cannot_be_kept_runs_unguarded_and_says_why(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    tempfile.tempdir = None
    try:
        with crash_guarded(["a"], {"hook": lambda: None}, FINISHER) as why:
            assert "cannot be kept for the finisher" in why
            assert _files() == []
    finally:
        tempfile.tempdir = None


def test_a_killed_guarded_run_s_files_are_removed_by_the_next(tmp_path, monkeypatch):
    """A guarded run killed with SIGKILL leaves its arena and state (no finisher ran): the
    next guarded run removes them (as the extracted FMUs of killed processes)."""
    import subprocess
    import sys
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    tempfile.tempdir = None
    try:
        dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True).stdout.strip()
        left = [tmp_path / f"buscosim_crash_{dead}.{s}" for s in ("arena", "state")]
        for p in left:
            p.write_bytes(b"x")
        with crash_guarded(["a"], {}, FINISHER):
            assert not any(p.exists() for p in left)
    finally:
        tempfile.tempdir = None
