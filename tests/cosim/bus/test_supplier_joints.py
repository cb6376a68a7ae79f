"""Joint FMUs as suppliers' tools write them: Modelica unit spellings with BaseUnit
definitions (N.m, degC) and Model Exchange only, in the bus with ``buscosim run --joint``."""
import json

import numpy as np
import pandas as pd
import pytest

from cosim.master.errors import SystemStructureError
from cosim.master.execution.execution import Execution
from cosim.master.system.spec import Connection, Experiment, System, SystemSpec
from cosim.master.model.units import unit_conversion

from ..util import build_c_fmu, cli

COMMON = ("--stop-time", "3", "--gust-at", "0.5", "--quiet")


@pytest.fixture(scope="module")
def supplier(tmp_path_factory):
    out = tmp_path_factory.mktemp("supplier")
    return {n: build_c_fmu(out, n) for n in ("modelica_joint", "me_joint")}


def _linear(fmu_dir, tmp_path, c, k):
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_linear.fmu",
            "--param", f"joint.c_nms_per_rad={c}", "--param", f"joint.k_nm_per_rad={k}",
            "--param", "joint.input_order=1", "--out", tmp_path / "lin.csv", *COMMON)
    assert r.returncode == 0, r.stderr
    return pd.read_csv(tmp_path / "lin.csv")


def test_a_modelica_unit_joint_runs_without_a_map_and_matches_the_linear_joint(
        fmu_dir, supplier, tmp_path):
    """N.m with <BaseUnit kg=1 m=2 s=-2> is our torque unit: no unit error, no map; the
    parameters take units (N*m/deg into N.m/rad through the FMU's BaseUnit)."""
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", supplier["modelica_joint"],
            "--param", "joint.c=5e3 N.m.s/rad", "--param", "joint.k=349.0658503988659 N*m/deg",
            "--param", "joint.oil_temperature=80 degC", "--out", tmp_path / "m.csv", *COMMON)
    assert r.returncode == 0, r.stderr
    assert "unit" not in r.stderr.lower()
    ours = pd.read_csv(tmp_path / "m.csv")
    lin = _linear(fmu_dir, tmp_path, 5e3, 2e4)         # 349.0658503988659 N m/deg = 2e4 N m/rad
    for col in ("joint.torque_nm", "vehicle.theta_rad"):
        scale = np.abs(lin[col]).max()
        assert scale > 0
        # the same Kelvin-Voigt law and step semantics in two C FMUs; k converted from
        # N m/deg (one multiplication, 1e-16): 1e-9 of the signal's range
        np.testing.assert_allclose(ours[col], lin[col], rtol=0, atol=1e-9 * scale, err_msg=col)
    side = json.loads((tmp_path / "m.json").read_text())
    starts = side["configuration"]["components"]["joint"]["start"]
    assert starts["oil_temperature"] == pytest.approx(80.0, abs=1e-12)
    assert starts["k"] == pytest.approx(2e4, rel=1e-14)


def _two(supplier, connection, record):
    fmu = str(supplier["modelica_joint"])
    spec = SystemSpec({"a": (fmu, {"oil_temperature": 80.0}), "b": (fmu, {})}, (connection,),
                      Experiment(0.0, 0.002, 1e-3, isolate="never"), record)
    return System(spec)


def test_degc_to_kelvin_on_a_connection_applies_the_offset(supplier):
    """FMI 2.0.2 §2.2.2: value_SI = factor × value + offset; degC (offset 273.15) -> K."""
    scale, offset = unit_conversion("degC->K")
    assert (scale, offset) == (1.0, 273.15)
    for conn in (Connection("a.oil_temperature_out", "b.ambient", scale, offset, unit="degC->K"),
                 Connection("a.oil_temperature_out", "b.ambient")):
        system = _two(supplier, conn, ("b.ambient_out",))
        if not conn.explicit:             # the same quantity: converted, with a notice
            assert any("degC converted to K (x 1 + 273.15)" in n for n in system.notices)
        res = Execution(system).run()
        # 80 + 273.15 in binary: one addition, exact to 1 ulp
        assert res.recorder.as_dict()["b.ambient_out"][-1] == pytest.approx(353.15, abs=1e-12)


def test_different_quantities_are_an_error_naming_both_units_and_the_fix(supplier):
    with pytest.raises(SystemStructureError) as exc:
        _two(supplier, Connection("a.torque_nm", "b.ambient"), ())
    text = str(exc.value)
    assert "unit N.m (kg.m2.s-2) -> K (K): different quantities" in text
    assert "give an explicit scale" in text and 'unit = "FROM->TO"' in text


def test_a_model_exchange_joint_with_a_state_event_equals_fmpy(supplier):
    """me_joint alone (theta held at 0.05 rad): q crosses q_lock = 0.02 rad at a state
    event; ours and fmpy's CVODE at rtol 1e-6 agree to 1e-6 (rel), the mode switches."""
    import fmpy
    starts = {"theta_rad": 0.05, "k": 1e5, "q_lock": 0.02, "k_lock": 1e6, "tau": 0.01}
    ref = fmpy.simulate_fmu(str(supplier["me_joint"]), stop_time=0.1, output_interval=1e-3,
                            start_values=starts, relative_tolerance=1e-6, record_events=False,
                            output=["q_rad", "torque_nm", "mode", "n_events"])
    spec = SystemSpec({"j": (str(supplier["me_joint"]), starts)}, (),
                      Experiment(0.0, 0.1, 1e-3, tolerance=1e-6, isolate="never"))
    res = Execution(System(spec)).run()
    assert res.status == "ok", res.reason
    data = res.recorder.as_dict()
    for name in ("q_rad", "torque_nm"):
        np.testing.assert_allclose(data[f"j.{name}"], ref[name], rtol=1e-6,
                                   atol=1e-9 * np.ptp(ref[name]), err_msg=name)
    np.testing.assert_array_equal(data["j.mode"], ref["mode"])
    assert data["j.mode"][-1] == 1 and data["j.n_events"][-1] == 1
    assert res.solver_stats["j"]["events_state"] == 1


def test_a_model_exchange_joint_runs_in_the_bus_like_the_linear_joint(fmu_dir, supplier,
                                                                      tmp_path):
    """Chosen automatically (the FMU offers only ME), isolated like every supplier FMU; with
    a lag tau = 0.1 ms and no end stop it is the linear joint to within the lag's effect."""
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", supplier["me_joint"],
            "--param", "joint.c=5e3", "--param", "joint.k=2e4", "--param", "joint.tau=1e-4",
            "--tolerance", "1e-8", "--out", tmp_path / "me.csv", *COMMON)
    assert r.returncode == 0, r.stderr
    ours = pd.read_csv(tmp_path / "me.csv")
    lin = _linear(fmu_dir, tmp_path, 5e3, 2e4)
    scale = np.abs(lin["vehicle.theta_rad"]).max()
    assert scale > 1e-4
    # q lags theta by tau = 1e-4 s: k q differs from k theta by k s tau; measured 2e-4 of
    # the range of theta (dev VM), bound 1e-3
    np.testing.assert_allclose(ours["vehicle.theta_rad"], lin["vehicle.theta_rad"], rtol=0,
                               atol=1e-3 * scale)
    side = json.loads((tmp_path / "me.json").read_text())
    assert side["fmus"]["joint"]["interface"] == "model-exchange"
    assert side["fmus"]["joint"]["solver"]["steps"] > 0


def test_a_session_saves_and_restores_a_model_exchange_joint(fmu_dir, supplier):
    """postcritical's shooting on an ME joint: the FMU state, the wrapper's time and event
    bookkeeping are saved; after a restore CVODE restarts there, so two replays from one
    snapshot are equal bit for bit, and both equal the first pass to the solver's tolerance."""
    from cosim.bus.interface import VEHICLE_GUST_INPUT, VEHICLE_THETA
    from cosim.bus.system import RunOptions, default_system
    from cosim.master.execution.session import Session
    opts = RunOptions(joint_fmu=str(supplier["me_joint"]), vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                      speed_mps=50 / 3.6, gust_n=0.0, tolerance=1e-8, params=(
                          "joint.c=5e3", "joint.k=2e4", "joint.tau=1e-3"))
    spec, _ = default_system(opts)
    with Session(System(spec), driven=(VEHICLE_GUST_INPUT,)) as s:
        theta = s.reader(VEHICLE_THETA)
        s.advance(100)
        snap = s.save()
        passes = []
        for _ in range(3):
            s.set(VEHICLE_GUST_INPUT, 5000.0)
            s.advance(100)
            s.set(VEHICLE_GUST_INPUT, 0.0)
            trace = []
            for _ in range(400):
                s.advance(1)
                trace.append(theta())
            passes.append(np.array(trace))
            s.restore(snap)
    assert np.abs(passes[0]).max() > 1e-4                # the kick moved the bus
    np.testing.assert_array_equal(passes[1], passes[2])
    np.testing.assert_allclose(passes[1], passes[0], rtol=0, atol=1e-5 * np.abs(passes[0]).max())


def test_degc_to_kelvin_through_a_system_file_and_the_offset_our_fmus_declare(
        fmu_dir, supplier, tmp_path):
    """`unit = "degC->K"` in a system file: 80 -> 353.15 in the CSV; and our joint FMUs
    declare temperature_c in degC with BaseUnit K, offset 273.15 (what a Modelica tool reads)."""
    import xml.etree.ElementTree as ET
    import zipfile
    sysfile = tmp_path / "t.toml"
    fmu = supplier["modelica_joint"]
    sysfile.write_text(f'''
connections = [{{ from = "a.oil_temperature_out", to = "b.ambient", unit = "degC->K" }}]
record = ["b.ambient_out"]
[experiment]
stop_s = 0.002
step_s = 0.001
isolate = "never"
[components.a]
fmu = "{fmu}"
start = {{ oil_temperature = 80.0 }}
[components.b]
fmu = "{fmu}"
''')
    r = cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "t.csv")
    assert r.returncode == 0, r.stderr
    # 80 + 273.15 once in binary, then %.12g in the CSV: 1e-9
    assert pd.read_csv(tmp_path / "t.csv")["b.ambient_out"].iloc[-1] == pytest.approx(353.15,
                                                                                    abs=1e-9)
    root = ET.fromstring(zipfile.ZipFile(fmu_dir / "joint_A.fmu").read("modelDescription.xml"))
    unit = next(u for u in root.iter("Unit") if u.get("name") == "degC")
    base = unit.find("BaseUnit")
    assert base.get("K") == "1" and float(base.get("offset")) == 273.15
    var = next(v for v in root.iter("ScalarVariable") if v.get("name") == "temperature_c")
    assert var.find("Real").get("unit") == "degC"
