"""Model Exchange at input jumps (issue 43): CVODE restarts where a held input changes value.

A controller loop: a saturating CS controller (tests/data/limiter_fmu) feeds an ME integrator
(tests/data/me_integrator_fmu, der(x) = ki u); a step of the set point at 0.5 s. The master
holds u over each step, so the exact result is x(t_k+1) = x(t_k) + ki h u_k — BDF integrates a
constant right-hand side exactly once it restarts at the jump (with the history kept across
it, x was off by 7e-5 relative here and by 3e-3 in the issue's nine-block loop). The C and
Python integrations write the same bytes.
"""
import json

import numpy as np
import pandas as pd
import pytest

from ...util import build_c_fmu, cli

KI, H = 2.0, 1e-3
LOOP = """connections = ["integ.y -> lim.u", "lim.y -> integ.u"]
record = ["integ.u", "integ.y", "lim.r", "lim.y"]
[experiment]
stop_s = 4.0
step_s = {h}
isolate = "never"
[components.integ]
fmu = "{integ}"
interface = "model-exchange"
[components.integ.start]
ki = {ki}
[components.lim]
fmu = "{lim}"
[components.lim.start]
gain = 8.0
lo = -1.5
hi = 1.5
[[events]]
type = "step"
target = "lim.r"
start_s = 0.5
value = 1.0
"""


@pytest.fixture(scope="module")
def loop_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("loop")
    integ, lim = build_c_fmu(folder, "me_integrator_fmu"), build_c_fmu(folder, "limiter_fmu")
    path = folder / "loop.toml"
    path.write_text(LOOP.format(h=H, ki=KI, integ=integ, lim=lim))
    return path


def _run(loop_file, tmp_path, monkeypatch, engine):
    monkeypatch.setenv("BUSCOSIM_ENGINE", engine)
    out = tmp_path / f"{engine}.csv"
    r = cli("run", "--system", loop_file, "--quiet", "--out", out)
    assert r.returncode == 0, r.stderr
    return out.read_bytes(), pd.read_csv(out), json.loads(out.with_suffix(".json").read_text())


def _both_engines(system, tmp_path, monkeypatch, tag: str) -> dict:
    """The compiled and the Python engine's run of ``system``: engine -> (CSV bytes, trace,
    sidecar)."""
    runs = {}
    for engine in ("auto", "python"):
        monkeypatch.setenv("BUSCOSIM_ENGINE", engine)
        out = tmp_path / f"{tag}_{engine}.csv"
        r = cli("run", "--system", system, "--quiet", "--out", out)
        assert r.returncode == 0, r.stderr
        runs[engine] = (out.read_bytes(), pd.read_csv(out),
                        json.loads(out.with_suffix(".json").read_text()))
    return runs


def test_an_me_integrator_in_a_saturating_loop_integrates_its_held_input_exactly(
        loop_file, tmp_path, monkeypatch):
    c_bytes, trace, side = _run(loop_file, tmp_path, monkeypatch, "auto")
    py_bytes, _, py_side = _run(loop_file, tmp_path, monkeypatch, "python")
    assert c_bytes == py_bytes
    x, u = trace["integ.y"].to_numpy(), trace["integ.u"].to_numpy()
    # row k + 1 holds the input of the step from t_k (written at t_k, held to t_k+1)
    exact = x[0] + np.concatenate([[0.0], np.cumsum(KI * H * u[1:])])
    # rtol 1e-9: the sum of 4000 exact steps carries round-off of 1e-13 (measured 5e-13)
    assert np.allclose(x, exact, rtol=1e-9, atol=1e-12)
    assert u.max() == pytest.approx(1.5) and x[-1] == pytest.approx(1.0, abs=1e-9)  # saturated, settled
    solver, py_solver = side["fmus"]["integ"]["solver"], py_side["fmus"]["integ"]["solver"]
    jumps = int(np.count_nonzero(np.diff(u[1:])))     # the held input changed value
    assert solver["restarts_at_input_jumps"] == py_solver["restarts_at_input_jumps"]
    assert jumps <= solver["restarts_at_input_jumps"] <= jumps + 2     # + the first writes
    assert "driven in C" in solver["solver"]


def test_a_ramped_set_point_is_integrated_exactly_at_every_step(loop_file, tmp_path,
                                                                monkeypatch):
    """The issue's loop fed by tables as ramps: the set point ramps down from 1 to −1 over
    2 … 3 s after its step, so the controller's output (the integrator's held input) changes
    at every step there — a restart at each; the result is still the exact sum."""
    ramped = tmp_path / "ramped.toml"
    ramped.write_text(loop_file.read_text() + '[[events]]\ntype = "ramp"\ntarget = "lim.r"\n'
                      'start_s = 2.0\nduration_s = 1.0\nbase = 1.0\nvalue = -1.0\n')
    runs = _both_engines(ramped, tmp_path, monkeypatch, "r")
    assert runs["auto"][0] == runs["python"][0]
    trace, side = runs["auto"][1], runs["auto"][2]
    x, u, r_ = (trace[c].to_numpy() for c in ("integ.y", "integ.u", "lim.r"))
    assert r_.min() == pytest.approx(-1.0) and np.count_nonzero(np.diff(r_)) > 900
    exact = x[0] + np.concatenate([[0.0], np.cumsum(KI * H * u[1:])])
    assert np.allclose(x, exact, rtol=1e-9, atol=1e-12)       # as above: round-off only
    assert x[-1] == pytest.approx(-1.0, abs=1e-6)              # it follows the set point
    jumps = int(np.count_nonzero(np.diff(u[1:])))
    assert side["fmus"]["integ"]["solver"]["restarts_at_input_jumps"] >= jumps


def test_an_unchanged_input_keeps_the_solvers_history(loop_file, tmp_path, monkeypatch):
    """Before the set point moves (0.5 s) the controller's output stays 0: no restart there."""
    _, trace, side = _run(loop_file, tmp_path, monkeypatch, "auto")
    solver = side["fmus"]["integ"]["solver"]
    changes_after = int(np.count_nonzero(np.diff(trace["integ.u"].to_numpy()[1:])))
    assert solver["restarts_at_input_jumps"] <= changes_after + 2
    assert solver["steps"] < 2 * len(trace)           # a restart is one cheap step, not more


def test_an_extrapolated_connection_is_smooth_and_keeps_the_history(loop_file, tmp_path,
                                                                  monkeypatch):
    """An extrapolated connection carries samples of a smooth signal: its changes are no
    jumps, CVODE keeps its history (no restart at all), in C as in Python."""
    smooth = tmp_path / "smooth.toml"
    smooth.write_text(loop_file.read_text().replace(
        'connections = ["integ.y -> lim.u", "lim.y -> integ.u"]',
        'connections = ["integ.y -> lim.u", '
        '{ from = "lim.y", to = "integ.u", extrapolate = true }]'))
    runs = _both_engines(smooth, tmp_path, monkeypatch, "s")
    assert runs["auto"][0] == runs["python"][0]
    solver = runs["auto"][2]["fmus"]["integ"]["solver"]
    assert solver["restarts_at_input_jumps"] == 0 and solver["restarts"] == 0
