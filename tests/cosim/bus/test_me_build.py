"""Our hydraulic joint as an FMI 2.0 Model Exchange FMU (build_joint(..., interface=
"model-exchange")): the C equations are the Python model's, fmpy runs it as our master
does, and in the bus it gives the co-simulation joint's motion.
"""
import ctypes
import json

import numpy as np
import pytest

from cosim.bus.build import build_joint
from joint_model.circuit import Circuit, Settings
from joint_model.design import load_design

from ..util import cli

DESIGNS = ("A", "B", "C")           # C has a proportional valve (one more state)
_DOUBLES = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def me_fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("me")
    return {d: build_joint(d, out, interface="model-exchange") for d in DESIGNS}


def _fmu_model(path, tmp):
    import fmpy
    from fmpy.fmi2 import FMU2Model
    md = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(tmp))
    fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="j")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    refs = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, refs, md.numberOfContinuousStates


@pytest.mark.parametrize("design", DESIGNS)
def test_the_derivatives_and_outputs_are_the_python_models(me_fmus, tmp_path, design):
    """At the trim state moved off equilibrium and at inputs (θ, θ̇, speed), the FMU's
    derivatives and torque equal joint_model's Circuit.rhs: the same operations in the same
    order, so rtol 1e-9 (round-off of the C port, as for the co-simulation build)."""
    circuit = Circuit(load_design(design), Settings())
    fmu, refs, n = _fmu_model(me_fmus[design], tmp_path)
    x0 = circuit.trim_state(10.0)
    assert n == len(x0) + 1                        # + the dissipated energy
    for theta, s, speed, push in ((0.01, 0.05, 10.0, 3e5), (-0.2, -0.4, 15.0, -2e5)):
        x = list(x0)
        x[0] += push                               # line X away from the charge pressure
        fmu.setReal([refs["theta_rad"], refs["theta_dot_radps"], refs["speed_mps"]],
                    [theta, s, speed])
        states = np.array(x + [0.0])
        fmu.setContinuousStates(states.ctypes.data_as(_DOUBLES), n)
        dx = np.zeros(n)
        fmu.getDerivatives(dx.ctypes.data_as(_DOUBLES), n)
        ref_dx, out = circuit.rhs(x, theta, s, speed, want_outputs=True)
        np.testing.assert_allclose(dx[:-1], ref_dx, rtol=1e-9, atol=0)
        np.testing.assert_allclose(dx[-1], out.power_dissipated_w, rtol=1e-9)
        torque = fmu.getReal([refs["torque_nm"]])[0]
        np.testing.assert_allclose(torque, out.torque_nm, rtol=1e-9)
    fmu.terminate()
    fmu.freeInstance()


def test_fmpy_and_our_master_integrate_it_alike(me_fmus, tmp_path):
    """The joint alone, θ and θ̇ held (start values): our master's CVODE run against fmpy's
    simulate_fmu of the same file at the same tolerance; rtol 1e-6 of the torque's range,
    as for the Reference FMUs (both CVODE, same settings, different stop/interpolation)."""
    import fmpy
    starts = {"theta_rad": 0.01, "theta_dot_radps": 0.05, "speed_mps": 10.0}
    ref = fmpy.simulate_fmu(str(me_fmus["A"]), stop_time=0.5, output_interval=1e-3,
                            start_values=starts, solver="CVode", relative_tolerance=1e-6,
                            output=["torque_nm", "p_x_pa"])
    sysfile = tmp_path / "s.toml"
    sysfile.write_text("\n".join([
        "[experiment]", "stop_s = 0.5", "step_s = 0.001", "tolerance = 1e-6",
        'isolate = "never"', "[components.j]", f'fmu = "{me_fmus["A"]}"',
        "[components.j.start]", *[f"{k} = {v}" for k, v in starts.items()]]) + "\n")
    r = cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "r.csv")
    assert r.returncode == 0, r.stderr
    import pandas as pd
    ours = pd.read_csv(tmp_path / "r.csv")
    for name in ("torque_nm", "p_x_pa"):
        expected = ref[name][:len(ours)]
        np.testing.assert_allclose(ours[f"j.{name}"], expected, rtol=1e-6,
                                   atol=1e-6 * np.ptp(expected), err_msg=name)


def test_in_the_bus_it_moves_like_the_co_simulation_joint(fmu_dir, me_fmus, tmp_path):
    """The default bus 20 s with joint A as ME (CVODE, rtol 1e-5, held inputs) and as CS (the
    FMU's BDF2 with the inputs' path inside the step): the same equations, different
    integration of the inputs within a step; measured 1e-3 of the peak θ (2-core VM), bound
    1e-2; the verdict's decay rate within 2 %."""
    runs = {}
    for tag, joint in (("cs", fmu_dir / "joint_A.fmu"), ("me", me_fmus["A"])):
        out = tmp_path / f"{tag}.csv"
        r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", joint,
                "--stop-time", "20", "--out", out, "--quiet")
        assert r.returncode == 0, r.stderr
        import pandas as pd
        runs[tag] = (pd.read_csv(out), json.loads(out.with_suffix(".json").read_text()))
    cs, me = runs["cs"][0]["vehicle.theta_rad"], runs["me"][0]["vehicle.theta_rad"]
    peak = np.abs(cs).max()
    assert peak > 1e-4
    np.testing.assert_allclose(me, cs, rtol=0, atol=1e-2 * peak)
    assert runs["me"][1]["fmus"]["joint"]["interface"] == "model-exchange"
    assert runs["me"][1]["engine"] == "core"
    sig = [runs[t][1]["verdict"]["growth_rate_per_s"] for t in ("cs", "me")]
    assert sig[1] == pytest.approx(sig[0], rel=0.02)
