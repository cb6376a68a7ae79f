"""Shared fixtures: the FMUs are built once per test session into a temporary folder.

PythonFMU 0.7.0 binaries can be instantiated only once per process and corrupt the
memory of the process that loads them (see cosim.master.model.pythonfmu_rules), so every test
that instantiates one of them does it in a fresh process (the CLI in a subprocess,
or cosim.master.execution.case_pool.run_cases).
"""
import os
import signal
import subprocess
import sys

import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    from cosim.bus.build import build_all
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


@pytest.fixture(scope="session")
def kv_fmu(tmp_path_factory):
    """A third-party-like C joint FMU (tests/data/kv_joint.c, compiled here)."""
    from tests.cosim.util import build_c_fmu
    return build_c_fmu(tmp_path_factory.mktemp("kv"))


_EXIT = {}


def pytest_configure(config):
    """``-n`` without ``--dist``: work stealing, not xdist's default ``load``. The long
    end-to-end tests (clusters, hangs waited out) otherwise pile up on one worker at the
    end: the fast set took 162-176 s with ``load`` and 137-141 s with ``worksteal``,
    measured one after the other on the 2-core dev VM (2026-12-18)."""
    explicit = any(a == "--dist" or a.startswith("--dist=") for a in config.invocation_params.args)
    if getattr(config.option, "dist", "no") == "load" and not explicit:
        config.option.dist = "worksteal"


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    """End the test process through the PythonFMU rules (cosim.master.model.pythonfmu_rules.exit_process);
    the summary has been printed already."""
    from cosim.master.model import pythonfmu_rules as pythonfmu
    if pythonfmu.loaded() and "status" in _EXIT:
        pythonfmu.exit_process(_EXIT["status"])


def _dask(args, folder, env, log=None):
    """``dask scheduler|worker …`` in ``folder`` (its cwd and TMPDIR, a session of its own);
    stderr to ``log`` (a file) or a pipe."""
    folder.mkdir(parents=True, exist_ok=True)
    return subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_" + args[0], *args[1:]],
                            cwd=folder, env={**env, "TMPDIR": str(folder)},
                            stdout=subprocess.DEVNULL, stderr=log or subprocess.PIPE, text=True,
                            start_new_session=True)


def _cluster(tmp_path, worker_env=None):
    """(address, worker processes); the scheduler's readiness is its "Scheduler at" line, the
    workers' is the scheduler counting them. ``worker_env``: more environment of the workers."""
    from tests.cosim.util import tagged_env
    env = tagged_env(str(tmp_path))
    sched = _dask(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                  tmp_path / "scheduler", env)
    addr = None
    for line in sched.stderr:
        if "Scheduler at:" in line:
            addr = line.split("Scheduler at:")[1].strip()
            break
    assert addr, "the scheduler did not start"
    import threading                      # its log goes on: keep the pipe from filling
    threading.Thread(target=sched.stderr.read, daemon=True).start()
    logs = [open(tmp_path / f"{name}.log", "w") for name in ("w1", "w2")]
    workers = [_dask(["worker", addr, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                      "--local-directory", str(tmp_path / name)], tmp_path / name,
                     {**env, **(worker_env or {})}, log)
               for name, log in zip(("w1", "w2"), logs)]
    from distributed import Client
    try:
        with Client(addr, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
        yield addr, workers
    finally:
        for proc in [sched, *workers]:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()
        for log in logs:
            log.close()


@pytest.fixture
def cluster(tmp_path):
    """A Dask cluster of separate processes: a scheduler and two workers, each in a folder
    of its own (see :func:`_cluster`)."""
    yield from _cluster(tmp_path)


@pytest.fixture
def blind_cluster(tmp_path):
    """A cluster whose workers cannot see the folder ``tmp_path / "driver"``: every open or
    stat of a path under it fails there as if the file did not exist (tests/data/
    blind_worker/sitecustomize.py), as on a cluster that shares no file system with the
    driver. Yields (address, workers, the hidden folder)."""
    from tests.cosim.util import DATA
    hidden = tmp_path / "driver"
    hidden.mkdir()
    path = os.pathsep.join([str(DATA / "blind_worker"), os.environ.get("PYTHONPATH", "")])
    for addr, workers in _cluster(tmp_path, {"PYTHONPATH": path.rstrip(os.pathsep),
                                             "BUSCOSIM_TEST_HIDDEN": str(hidden)}):
        yield addr, workers, hidden
