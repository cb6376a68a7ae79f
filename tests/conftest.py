"""Shared fixtures: the FMUs are built once per test session into a temporary folder.

PythonFMU 0.7.0 binaries can be instantiated only once per process and corrupt the
memory of the process that loads them (see cosim.master.pythonfmu), so every test
that instantiates one of them does it in a fresh process (the CLI in a subprocess,
or cosim.master.isolation.run_cases).
"""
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


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    """End the test process through the PythonFMU rules (cosim.master.pythonfmu.exit_process);
    the summary has been printed already."""
    from cosim.master import pythonfmu
    if pythonfmu.loaded() and "status" in _EXIT:
        pythonfmu.exit_process(_EXIT["status"])
