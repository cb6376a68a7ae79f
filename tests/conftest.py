"""Shared fixtures: the FMUs are built once per test session into a temporary folder.

PythonFMU 0.7.0 binaries can be instantiated only once per process and corrupt the
memory of the process that loads them, so every test that instantiates an FMU does
it in a fresh process (the CLI in a subprocess, or cosim.isolation.run_cases).
"""
import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    from cosim.build import build_all
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    """End the test process hard if it instantiated PythonFMU FMUs (their binary can crash
    the interpreter's final garbage collection); the summary has been printed already."""
    import os
    import sys
    from cosim.fmu import pythonfmu_loaded
    if pythonfmu_loaded() and "status" in _EXIT:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT["status"])
