"""Two stiffly coupled Model Exchange FMUs in an algebraic loop (issue 43).

A dual-mass oscillator split in two ME FMUs of ours (tests/data/mass_me_fmu, coupling_me_fmu):
mass 1 outputs its acceleration, which depends on the coupling force at once; the coupling's
force depends on that acceleration (an added mass) — an algebraic loop that Gauss–Seidel
breaks by holding an input. Every held input changes at every communication point, so
CVODE restarts there each step; with its BDF history kept across those jumps instead, CVODE
stopped at t = 0.0045 s ("the error test failed repeatedly") in the issue's pair.

Two truths, both exact (matrix exponentials):
- the co-simulation itself: Gauss–Seidel (mass first, the coupling with its new outputs) with
  each FMU's ODE integrated exactly over the step with its inputs held — what a restart per
  step computes up to CVODE's tolerance (measured: 1.8e-3 of the peak at the FMUs' 1e-6,
  1.8e-6 at 1e-10; with the history kept across the jumps CVODE fails at t = 0.0002 s at
  1e-10, planted by hand);
- the coupled continuous system, (m1 + mc) a1 = −k1 x1 + kc (x2 − x1) + dc (v2 − v1),
  m2 a2 = −kc (x2 − x1) − dc (v2 − v1): the co-simulation converges to it at first order.
"""
import json

import numpy as np
import pandas as pd
import pytest
from scipy.linalg import expm

from ...util import build_c_fmu, cli

M1, K1, M2, KC, DC, MC, X20 = 1.0, 100.0, 1.0, 1e5, 100.0, 0.5, 0.01
PAIR = """connections = ["mass.x -> coup.x1", "mass.v -> coup.v1", "mass.a -> coup.a1",
               "coup.F -> mass.F"]
record = ["mass.x", "mass.v", "coup.x2", "coup.F"]
[experiment]
stop_s = 0.05
step_s = 1e-4
algorithm = "gauss-seidel"
isolate = "never"
[components.mass]
fmu = "{mass}"
[components.coup]
fmu = "{coup}"
[components.coup.start]
x20 = {x20}
"""


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pair")
    path = folder / "pair.toml"
    path.write_text(PAIR.format(mass=build_c_fmu(folder, "mass_me_fmu"),
                                coup=build_c_fmu(folder, "coupling_me_fmu"), x20=X20))
    return path


def _exact(t: np.ndarray) -> np.ndarray:
    m = M1 + MC
    a = np.array([[0, 1, 0, 0], [-(K1 + KC) / m, -DC / m, KC / m, DC / m],
                  [0, 0, 0, 1], [KC / M2, DC / M2, -KC / M2, -DC / M2]])
    return np.array([expm(a * tk) @ [0.0, 0.0, X20, 0.0] for tk in t])


def _gauss_seidel(h: float, n: int) -> np.ndarray:
    """x2 at every point of the exact Gauss–Seidel co-simulation (inputs held, each FMU's
    linear ODE integrated exactly: the held input as a third, constant state)."""
    s1, s2 = np.array([0.0, 0.0]), np.array([X20, 0.0])
    f = KC * X20                       # the coupling's force at t0 (a1's start value is 0)
    e1 = expm(h * np.array([[0, 1, 0], [-K1 / M1, 0, 1 / M1], [0, 0, 0]]))
    e2 = expm(h * np.array([[0, 1, 0], [-KC / M2, -DC / M2, 1 / M2], [0, 0, 0]]))
    out = [X20]
    for _ in range(n):
        s1 = (e1 @ [*s1, f])[:2]
        a1 = (-K1 * s1[0] + f) / M1
        s2 = (e2 @ [*s2, KC * s1[0] + DC * s1[1]])[:2]
        f = KC * (s2[0] - s1[0]) + DC * (s2[1] - s1[1]) - MC * a1
        out.append(s2[0])
    return np.array(out)


def _run(pair, tmp_path, step_s, engine, monkeypatch, *extra):
    monkeypatch.setenv("BUSCOSIM_ENGINE", engine)
    out = tmp_path / f"{engine}_{step_s:g}{'_'.join(extra)}.csv"
    r = cli("run", "--system", pair, "--step", step_s, "--quiet", "--out", out, *extra)
    assert r.returncode == 0, r.stderr
    return out.read_bytes(), pd.read_csv(out), json.loads(out.with_suffix(".json").read_text())


def test_the_stiff_pair_runs_at_every_step_and_converges_to_the_coupled_solution(
        pair, tmp_path, monkeypatch):
    errors = []
    for h in (1e-4, 5e-5, 2.5e-5):
        _, trace, side = _run(pair, tmp_path, h, "auto", monkeypatch)
        assert trace["time_s"].iloc[-1] == pytest.approx(0.05)         # ran to the end
        x2 = trace["coup.x2"].to_numpy()
        # the co-simulation to CVODE's tolerance (1e-6: measured 1.6e-3 … 1.8e-3 of the peak)
        assert np.abs(x2 - _gauss_seidel(h, len(x2) - 1)).max() < 5e-3 * X20
        exact = _exact(trace["time_s"].to_numpy())
        errors.append(np.abs(x2 - exact[:, 2]).max() / X20)
        solver = side["fmus"]["coup"]["solver"]
        # every held input changes at every point: a restart at (nearly) every step
        assert solver["restarts_at_input_jumps"] >= 0.95 * (len(trace) - 1), solver
    # the coupling delay's first-order error, halved with the step (measured ratios 2.04,
    # 2.05; the bounds leave room for the ratio's drift as h falls, none for a stall)
    ratios = [a / b for a, b in zip(errors, errors[1:])]
    assert all(1.8 < r < 2.3 for r in ratios), (errors, ratios)
    assert errors[-1] < 0.05, errors


def test_at_a_tight_tolerance_the_pair_is_the_exact_gauss_seidel_co_simulation(
        pair, tmp_path, monkeypatch):
    """At 1e-10 CVODE's error is gone: the trace is the held-input co-simulation to 1e-5 of
    the peak (measured 1.8e-6). Kept history across the jumps fails here at 0.0002 s."""
    _, trace, _ = _run(pair, tmp_path, 1e-4, "auto", monkeypatch, "--tolerance", "1e-10")
    x2 = trace["coup.x2"].to_numpy()
    assert len(x2) == 501
    assert np.abs(x2 - _gauss_seidel(1e-4, 500)).max() < 1e-5 * X20


def test_the_c_and_python_integrations_write_the_same_bytes(pair, tmp_path, monkeypatch):
    c_bytes, _, c_side = _run(pair, tmp_path, 1e-4, "auto", monkeypatch)
    py_bytes, _, py_side = _run(pair, tmp_path, 1e-4, "python", monkeypatch)
    assert c_bytes == py_bytes
    assert c_side["fmus"]["mass"]["solver"]["restarts_at_input_jumps"] == \
        py_side["fmus"]["mass"]["solver"]["restarts_at_input_jumps"]
