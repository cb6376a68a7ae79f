"""The Model Exchange integration in C (slaves/me_integrator.c) against the Python one.

Both make the same FMI and CVODE calls in the same order, so the traces are the same to the
last bit (compared as the CSV bytes, rtol = atol = 0): every ME Reference FMU (state events:
BouncingBall; time events: Stair; termination: Stair at 9 s; FMI 2.0 and 3.0), our
me_joint's state events in the bus, and an ME joint stepped by the stepping core (engine
"core") against the Python loop with the Python integration.
"""
import json

import pytest

from ...util import DATA, build_c_fmu, cli
from .test_reference_fmus import CASES, FEED_STARTS, SETTINGS, _system_file, run_cli

ME = [(v, m) for v, m, kind in CASES if kind == "model-exchange"]


def _run(tmp_path, monkeypatch, engine: str, sysfile, tag: str):
    monkeypatch.setenv("BUSCOSIM_ENGINE", engine)
    out = tmp_path / f"{tag}.csv"
    assert run_cli("run", "--system", sysfile, "--quiet", "--out", out) == 0
    return out.read_bytes(), json.loads(out.with_suffix(".json").read_text())


@pytest.mark.parametrize("version, model", ME)
def test_reference_me_fmus_integrate_in_c_as_in_python(tmp_path, monkeypatch, version, model):
    stop, h = SETTINGS[model]
    fmu = DATA / "reference_fmus" / version / f"{model}.fmu"
    starts = FEED_STARTS[version] if model == "Feedthrough" else {}
    sysfile = _system_file(tmp_path / "s.toml", fmu, "model-exchange", stop, h, starts)
    c_csv, c_side = _run(tmp_path, monkeypatch, "auto", sysfile, "c")
    py_csv, py_side = _run(tmp_path, monkeypatch, "python", sysfile, "py")
    assert c_csv == py_csv
    c_solver, py_solver = c_side["fmus"]["m"]["solver"], py_side["fmus"]["m"]["solver"]
    assert "driven in C" in c_solver["solver"] and "from Python" in py_solver["solver"]
    for key in ("steps", "rhs_evaluations", "events_state", "events_time", "restarts"):
        assert c_solver[key] == py_solver[key], key
    assert c_side["status"] == py_side["status"]


@pytest.fixture(scope="module")
def me_joint(tmp_path_factory):
    return build_c_fmu(tmp_path_factory.mktemp("me"), "me_joint")


def test_the_bus_with_an_me_joint_runs_on_the_core_as_on_the_python_loop(
        fmu_dir, me_joint, tmp_path, monkeypatch):
    """The joint locks at 0.5 mrad (state events) under a gust: the stepping core with the C
    integration writes the bytes of the Python loop with the Python integration."""
    runs = {}
    for engine in ("core", "python"):
        monkeypatch.setenv("BUSCOSIM_ENGINE", engine)
        out = tmp_path / f"{engine}.csv"
        r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", me_joint,
                "--param", "joint.c=5000", "--param", "joint.k=20000",
                "--param", "joint.tau=1e-3", "--param", "joint.q_lock=0.0005",
                "--param", "joint.k_lock=1e5",
                "--gust-at", "0.5", "--stop-time", "3", "--isolate", "never", "--out", out)
        assert r.returncode == 0, r.stderr
        side = json.loads(out.with_suffix(".json").read_text())
        runs[engine] = (out.read_bytes(), side)
    assert runs["core"][1]["engine"] == "core" and runs["python"][1]["engine"] == "python"
    assert runs["core"][0] == runs["python"][0]
    events = runs["core"][1]["fmus"]["joint"]["solver"]["events_state"]
    assert events >= 1 and events == runs["python"][1]["fmus"]["joint"]["solver"]["events_state"]


def test_step_events_are_handled_in_c_as_in_python_and_as_fmpy_does(tmp_path, monkeypatch):
    """tests/data/step_event_fmu asks for a step event at every 10th completed integrator step
    and halves its state there (issue 46: the C integration once ignored the request, no test
    FMU ever made one). C and Python: the same bytes and counts; fmpy: the same count and x(t)
    (rtol 1e-6: two CVODE runs with the tolerance 1e-6 on the same events, measured 2e-8)."""
    import fmpy
    import numpy as np
    import pandas as pd
    fmu = build_c_fmu(tmp_path, "step_event_fmu")
    sysfile = _system_file(tmp_path / "s.toml", fmu, "model-exchange", 1.0, 1e-3, {},
                           record=("m.x", "m.n_events", "m.completed"))
    c_csv, c_side = _run(tmp_path, monkeypatch, "auto", sysfile, "c")
    py_csv, py_side = _run(tmp_path, monkeypatch, "python", sysfile, "py")
    assert c_csv == py_csv
    c_solver, py_solver = c_side["fmus"]["m"]["solver"], py_side["fmus"]["m"]["solver"]
    assert "driven in C" in c_solver["solver"]
    assert c_solver["events_step"] == py_solver["events_step"] == 100
    ours = pd.read_csv(tmp_path / "c.csv")
    assert ours["m.completed"].iloc[-1] == 1000 and ours["m.n_events"].iloc[-1] == 100
    ref = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=1.0,
                            output_interval=1e-3, solver="CVode", record_events=False,
                            output=["x", "n_events"])
    assert int(ref["n_events"][-1]) == 100
    x_ref = np.interp(ours["time_s"], ref["time"], ref["x"])
    assert np.allclose(ours["m.x"], x_ref, rtol=1e-6, atol=1e-9)
