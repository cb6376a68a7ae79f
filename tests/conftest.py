"""Shared fixtures: the FMUs are built once per test session into a temporary folder.

PythonFMU 0.7.0 binaries can be instantiated only once per process (a second
instance segfaults), so FMU drivers are cached per session and restarted from a
saved state; co-simulations with several runs go through subprocesses.
"""
import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    from cosim.build import build_all
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


@pytest.fixture(scope="session")
def joint_driver(fmu_dir):
    """Factory: ``joint_driver("A")`` → a session-wide JointDriver for joint_A.fmu."""
    from cosim.jointdrive import JointDriver
    cache = {}

    def get(name, friction_off=True):
        key = (name, friction_off)
        if key not in cache:
            params = {"friction_scale": 0.0} if friction_off and name != "linear" else {}
            cache[key] = JointDriver(fmu_dir / f"joint_{name}.fmu", parameters=params)
        return cache[key]
    yield get
    for drv in cache.values():
        drv.close()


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
