"""Native (C) FMUs: the same physics as the Python models, proper FMI 2.0 FMUs, many instances.

The Python models (joint_model, vehicle_model) are the oracle: the C ports are driven by the
same input trajectories and must agree to 1e-9 relative (both compute the same operations in
the same order; the Jacobian inverse of the BDF2 Newton iteration is Gauss–Jordan in C and
LAPACK in numpy, which differ at round-off only).
"""
import math
import random
import subprocess
import sys

import numpy as np
import pytest

from cosim.bus.build import build_joint
from cosim.bus.jointdrive import JointDriver
from cosim.master.slaves.fmi2 import Fmi2Slave
from cosim.master.model.info import load_model_info
from joint_model import HydraulicJoint, LinearJoint, Settings, load_design, shipped_designs
from joint_model.design import DESIGN_DIR, design_from_dict
from vehicle_model import load_case
from vehicle_model.physics import Inputs, evaluate, rk4_step, trailer_lateral_acceleration

RTOL = 1e-9
DT = 1e-3


def _sine(f_hz, amp_rad, n):
    t = np.arange(n) * DT
    w = 2 * math.pi * f_hz
    return amp_rad * np.sin(w * t), amp_rad * w * np.cos(w * t)


def _triangle(theta_max, rate, cycles=1.5):
    """From 0 up to +θmax, then ±θmax at |s| = rate (opens the relief valves at 50°)."""
    thetas, rates, th, s = [], [], 0.0, rate
    for _ in range(int(round((1 + 4 * cycles) * theta_max / rate / DT))):
        thetas.append(th)
        rates.append(s)
        th += s * DT
        if abs(th) >= theta_max:
            s = -s
    return np.array(thetas), np.array(rates)


def _ramp(theta_end, rate):
    n = int(round(theta_end / rate / DT))
    return np.arange(n) * rate * DT, np.full(n, rate)


TRAJECTORIES = {
    "sine 0.05 Hz": lambda: _sine(0.05, math.radians(0.5), 2000),
    "sine 1 Hz": lambda: _sine(1.0, math.radians(2.0), 2000),
    "sine 10 Hz": lambda: _sine(10.0, math.radians(0.2), 1000),
    "cycle +-50 deg": lambda: _triangle(math.radians(50.0), 0.5),
    "ramp into the end stop": lambda: _ramp(math.radians(56.0), 0.4),
}


def _compare_joint(fmu, python_joint, thetas, rates, speed=40 / 3.6, params=None):
    drv = JointDriver(load_model_info(fmu), {}, params or {})
    out = drv.start(float(thetas[0]), speed)
    python_joint.reset(float(thetas[0]), speed)
    got, ref = [], []
    try:
        for k, (th, s) in enumerate(zip(thetas, rates)):
            try:
                o = python_joint.step(float(th), float(s), speed, DT)
            except ArithmeticError as exc:     # the Python model's Newton gave up
                from cosim.master.errors import ModelError
                with pytest.raises(ModelError, match="Newton failed"):
                    drv.step(float(th), float(s), speed, DT)   # ... and the C one at the same step
                assert str(exc).split(" at ")[0] in drv.slave.log_tail()
                break
            out = drv.step(float(th), float(s), speed, DT)
            got.append((out["torque_nm"], out.get("p_x_pa", 0.0), out.get("p_y_pa", 0.0)))
            ref.append((o.torque_nm, o.p_x_pa, o.p_y_pa))
    finally:
        drv.close()
    if not ref:
        return 0.0
    got, ref = np.array(got), np.array(ref)
    for j, name in enumerate(("torque", "p_x", "p_y")):
        scale = np.abs(ref[:, j]).max()
        if scale > 0:
            err = np.abs(got[:, j] - ref[:, j]).max() / scale
            assert err <= RTOL, f"{name}: max relative difference {err:.2e}"
    return np.abs(ref[:, 0]).max()


@pytest.mark.parametrize("design", shipped_designs())
@pytest.mark.parametrize("trajectory", list(TRAJECTORIES))
def test_c_joint_reproduces_the_python_joint(fmu_dir, design, trajectory):
    thetas, rates = TRAJECTORIES[trajectory]()
    peak = _compare_joint(fmu_dir / f"joint_{design}.fmu", HydraulicJoint(design), thetas, rates)
    assert peak > 0


@pytest.mark.parametrize("design", ["A", "B", "C"])
def test_c_joint_at_another_temperature(fmu_dir, design):
    thetas, rates = _sine(0.5, math.radians(3.0), 2000)
    _compare_joint(fmu_dir / f"joint_{design}.fmu",
                   HydraulicJoint(design, Settings(temperature_c=-10.0, friction_scale=0.5)),
                   thetas, rates, params={"temperature_c": -10.0, "friction_scale": 0.5})


def _random_design(rng: random.Random, base: str):
    """A shipped design with every number scaled by 0.8..1.25, kept inside the schema."""
    import tomllib
    data = tomllib.loads((DESIGN_DIR / f"{base}.toml").read_text())

    def scale(x, key):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or key.endswith("_deg"):
            return x
        return x * rng.uniform(0.8, 1.25)
    for _ in range(50):
        new = {k: (scale(v, k) if k != "temperature_c" else rng.uniform(-20, 90))
               for k, v in data.items()}
        for key in ("accumulator", "laminar", "relief", "check"):
            new[key] = [{k: scale(v, k) for k, v in t.items()} for t in data.get(key, [])]
        for key in ("shuttle", "proportional_valve"):
            if key in data:
                new[key] = {k: scale(v, k) for k, v in data[key].items()}
        new["name"] = f"rnd_{base}"
        try:
            return design_from_dict(new, f"<random {base}>")
        except ValueError:
            continue
    raise AssertionError("no valid random design")


@pytest.mark.parametrize("seed, base", [(1, "A"), (2, "B"), (3, "C"), (4, "D"), (5, "Bhi")])
def test_random_designs_inside_the_schema_agree(tmp_path, seed, base):
    design = _random_design(random.Random(seed), base)
    import dataclasses
    from cosim.bus import native_build, native_models
    fmu = native_build.build(native_models.hydraulic_joint(design), tmp_path / "rnd.fmu")
    for thetas, rates in (_sine(1.0, math.radians(1.0), 1500), _triangle(math.radians(50), 0.6, 1)):
        _compare_joint(fmu, HydraulicJoint(dataclasses.replace(design)), thetas, rates)


@pytest.mark.parametrize("k_series", [0.0, 3e5])
def test_c_linear_joint_reproduces_the_python_joint(fmu_dir, k_series):
    thetas, rates = _sine(0.7, math.radians(2.0), 2000)
    params = {"c_nms_per_rad": 5e3, "k_nm_per_rad": 2e4, "k_series_nm_per_rad": k_series}
    _compare_joint(fmu_dir / "joint_linear.fmu",
                   LinearJoint(5e3, 2e4, k_series or None), thetas, rates, params=params)


@pytest.mark.parametrize("tyre", ["linear", "magic"])
def test_c_vehicle_reproduces_the_python_vehicle_over_a_gust_and_a_lane_change(fmu_dir, tyre):
    """Closed loop with a linear joint law computed from each model's own outputs; the magic
    tyres (low friction, a strong gust) are driven well into their nonlinear range."""
    mu, gust_n = (0.15, 80000.0) if tyre == "magic" else (0.8, 2000.0)
    p = load_case("full").replace(tyre=tyre, mu=mu)
    info = load_model_info(fmu_dir / "vehicle.fmu")
    vr = {n: v.value_reference for n, v in info.variables.items()}
    slave = Fmi2Slave(info, "vehicle")
    slave.setup(0.0)
    start_value = {"load_case": "full", "speed0_mps": 50 / 3.6, "tyre": tyre, "mu": mu}
    for name, value in start_value.items():
        from cosim.master.slaves.fmi2 import start_value_setter
        start_value_setter(slave, info.variables[name], value)
    slave.enter_initialization()
    slave.exit_initialization()
    outs = [n for n in ("theta_rad", "theta_dot_radps", "v_mps", "yaw_rate_radps", "y_m",
                        "ay_trailer_mps2", "fy3_n", "traction_n")]
    x = (0.0, 0.0, 0.0, 0.0, 50 / 3.6, 0.0, 0.0, 0.0)
    worst = {n: 0.0 for n in outs}
    scale = {n: 0.0 for n in outs}
    nonlinear = 0.0                 # largest |F_yi − C_i α_i| / (μ F_zi) along the run
    try:
        for k in range(8000):
            t = k * DT
            gust = gust_n if 1.0 <= t < 1.2 else 0.0
            steer = 0.02 * math.sin(2 * math.pi * 0.25 * (t - 3.0)) if 3.0 <= t < 7.0 else 0.0
            torque = 4e3 * x[7] + 1e4 * x[3]
            fmu_th, fmu_s = slave.get_real([vr["theta_rad"], vr["theta_dot_radps"]])
            fmu_torque = 4e3 * fmu_s + 1e4 * fmu_th
            slave.set_real([vr["joint_torque_nm"], vr["steer_rad"], vr["gust_force_n"]],
                           [fmu_torque, steer, gust])
            assert slave.do_step(t, DT) == "ok"
            inputs = Inputs(steer, torque, gust)
            x = rk4_step(x, inputs, p, DT, True)
            ev = evaluate(x, inputs, p, True)
            ref = {"theta_rad": x[3], "theta_dot_radps": x[7], "v_mps": x[5],
                   "yaw_rate_radps": x[6], "y_m": x[1],
                   "ay_trailer_mps2": trailer_lateral_acceleration(x, ev.derivative, p),
                   "fy3_n": ev.axles.Fy3, "traction_n": ev.traction_n}
            for a, f, c, fz in zip(ev.axles[:3], ev.axles[3:], (p.C1, p.C2, p.C3),
                                   p.axle_loads_n()):
                nonlinear = max(nonlinear, abs(f - c * a) / (p.mu * fz))
            got = dict(zip(outs, slave.get_real([vr[n] for n in outs])))
            for n in outs:
                worst[n] = max(worst[n], abs(got[n] - ref[n]))
                scale[n] = max(scale[n], abs(ref[n]))
    finally:
        slave.close()
    for n in outs:
        assert scale[n] > 0 and worst[n] <= RTOL * scale[n], (n, worst[n], scale[n])
    assert (nonlinear > 0.05) == (tyre == "magic"), nonlinear


def test_fmu_state_get_set_and_serialize_restore_exactly(fmu_dir):
    import ctypes
    drv = JointDriver(load_model_info(fmu_dir / "joint_B.fmu"))
    drv.start(0.0, 10.0)
    thetas, rates = _sine(1.0, math.radians(5.0), 600)
    try:
        for th, s in zip(thetas[:300], rates[:300]):
            drv.step(th, s, 10.0, DT)
        assert drv.save_trim()
        fmu = drv.slave._fmu
        blob = fmu.serializeFMUstate(drv.slave.get_state())
        first = [drv.step(th, s, 10.0, DT)["torque_nm"] for th, s in zip(thetas[300:], rates[300:])]
        drv.restore_trim()
        again = [drv.step(th, s, 10.0, DT)["torque_nm"] for th, s in zip(thetas[300:], rates[300:])]
        fmu.setFMUState(fmu.deSerializeFMUstate(blob))
        drv.restore_trim()        # time bookkeeping of the driver; the state is the same
        third = [drv.step(th, s, 10.0, DT)["torque_nm"] for th, s in zip(thetas[300:], rates[300:])]
    finally:
        drv.close()
    assert first == again == third            # bit for bit
    assert ctypes is not None


def test_bad_input_is_an_error_with_the_reason_in_the_log(fmu_dir):
    from cosim.master.errors import ModelError
    drv = JointDriver(load_model_info(fmu_dir / "joint_A.fmu"))
    drv.start(0.0, 10.0)
    try:
        with pytest.raises(ModelError, match="input theta_rad = nan is not finite"):
            drv.step(float("nan"), 0.0, 10.0, DT)
    finally:
        drv.close()


def test_invalid_parameter_is_refused_at_initialization(fmu_dir):
    from cosim.master.errors import ConfigError
    drv = JointDriver(load_model_info(fmu_dir / "joint_A.fmu"), {}, {"max_substep_s": 0.0})
    with pytest.raises(ConfigError, match="max_substep_s = 0 must be > 0"):
        drv.start(0.0, 10.0)
    drv.close()


SCRIPT = r"""
import sys
import tempfile
from pathlib import Path
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
folder = Path(sys.argv[1])
unzipped = tempfile.TemporaryDirectory()          # removed at exit, not left in /tmp
instances = []
for i, path in enumerate(sorted(folder.glob("*.fmu")) + [folder / "joint_B.fmu"]):
    md = read_model_description(path)                                 # joint_B twice
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path, f"{unzipped.name}/{i}"),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=path.stem)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    instances.append((path.stem, md, fmu))
for k in range(100):
    for name, md, fmu in instances:
        fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
two = [fmu for name, md, fmu in instances if name == "joint_B"]
vr = [v.valueReference for v in two[0].modelDescription.modelVariables if v.name == "p_x_pa"] \
    if hasattr(two[0], "modelDescription") else None
for name, md, fmu in instances:
    fmu.terminate()
    fmu.freeInstance()
print(len(instances), "instances ok")
"""


def test_every_fmu_and_two_joint_b_instances_in_one_fmpy_process(fmu_dir):
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(fmu_dir)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"{len(list(fmu_dir.glob('*.fmu'))) + 1} instances ok" in r.stdout


def test_native_fmus_validate_and_declare_units_and_sources(fmu_dir):
    import zipfile
    from fmpy.validation import validate_fmu
    for path in sorted(fmu_dir.glob("*.fmu")):
        assert validate_fmu(str(path)) == [], path.name
        info = load_model_info(path)
        assert not info.once_per_process and info.can_get_set_state, path.name
        # every Real declares its unit, but the dimensionless ones
        dimensionless = ("scale", "index", "fraction", "gain_max", "Cx", "mu", "tyre_C", "tyre_E")
        missing = [v.name for v in info.variables.values() if v.type == "Real" and not v.unit
                   and not v.name.endswith(dimensionless)]
        assert not missing, (path.name, missing)
        names = zipfile.ZipFile(path).namelist()
        assert "sources/fmi2_shell.c" in names and "sources/config.h" in names, path.name


def test_a_wrong_guid_is_refused_at_instantiation(fmu_dir):
    """FMI 2.0.2 §2.1.5: the GUID of the model description must match the binary's."""
    import dataclasses
    from cosim.master.errors import FmuFileError
    info = load_model_info(fmu_dir / "joint_A.fmu")
    bad = dataclasses.replace(info, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(FmuFileError, match="GUID does not match"):
        Fmi2Slave(bad, "joint").close()


def test_building_a_design_twice_gives_the_same_fmu_identity(fmu_dir, tmp_path):
    again = build_joint("B", tmp_path)
    assert load_model_info(again).guid == load_model_info(fmu_dir / "joint_B.fmu").guid


@pytest.mark.slow
def test_identified_c_and_k_equal_those_of_the_pythonfmu_fmus(fmu_dir, tmp_path):
    """Issue 9: c, k of every design through the native FMU equal the PythonFMU FMU's (0.1 %)."""
    from cosim.bus.build import build_all
    from cosim.master.execution.case_pool import run_cases

    from ..fmujobs import identify_design
    py_dir = tmp_path / "py"
    build_all(py_dir, backend="pythonfmu")
    names = shipped_designs()
    cases = [(str(d / f"joint_{n}.fmu"), {}, (0.18, 2.0), 40 / 3.6)
             for d in (fmu_dir, py_dir) for n in names]
    rows = run_cases(identify_design, cases, jobs=2)
    assert not any(isinstance(r, Exception) for r in rows), rows
    for name, native, python in zip(names, rows[:len(names)], rows[len(names):]):
        for (f, k_n, c_n, _), (_, k_p, c_p, _) in zip(native, python):
            scale = max(abs(k_p), 2 * math.pi * f * abs(c_p))    # |K(jω)|
            assert abs(k_n - k_p) <= 1e-3 * scale and \
                abs(c_n - c_p) * 2 * math.pi * f <= 1e-3 * scale, (name, f, k_n, k_p, c_n, c_p)


@pytest.mark.parametrize("design", shipped_designs())
def test_design_paths_name_every_design_parameter_of_the_fmu(fmu_dir, design):
    """`buscosim tune` writes tuned FMU parameters back into a design file by these paths."""
    from cosim.bus.native_models import design_paths
    from cosim.master.model.info import load_model_info
    d = load_design(design)
    info = load_model_info(fmu_dir / f"joint_{design}.fmu")
    params = {n for n, v in info.variables.items() if v.causality == "parameter"}
    paths = design_paths(d)
    assert set(paths) == params - {"friction_scale", "max_substep_s", "input_order"}
    for name, path in paths.items():       # each path leads to the FMU's start value
        node = {"temperature_c": d.temperature_c, "k_mech_nm_per_rad": d.k_mech_nm_per_rad,
                "charge_pressure_bar": d.charge_pressure_bar, "geometry": vars(d.geometry),
                "fluid": d.fluid, "friction": d.friction, "end_stop": d.end_stop,
                "accumulator": d.accumulators, "laminar": d.laminar, "relief": d.relief,
                "check": d.check, "shuttle": d.shuttle, "proportional_valve": d.proportional_valve}
        for key in path:
            node = node[key] if not isinstance(node, dict) or key in node else None
            if node is None:            # an optional key the file leaves to its default
                break
        if node is not None:
            assert float(node) == pytest.approx(float(info.variables[name].start), rel=1e-12), name


@pytest.mark.parametrize("fmi_version", ["2", "3"])
def test_two_builds_are_byte_for_byte_the_same(tmp_path, monkeypatch, fmi_version):
    """Same sources, same FMU bytes (fixed archive dates and modes, no temporary path in the
    library): a rebuilt FMU keeps its sha256, so resumable studies keep their results. Each
    build compiles (a compile cache of its own); a third takes the cached library: the
    same bytes again, without a compile."""
    from cosim.bus.build import build_linear_joint
    built = []
    for tag in ("a", "b", "b"):
        monkeypatch.setenv("BUSCOSIM_CACHE", str(tmp_path / f"cache_{tag}"))
        built.append(build_linear_joint(tmp_path / f"out_{len(built)}",
                                        fmi_version=fmi_version).read_bytes())
    assert built[0] == built[1] == built[2]
    assert len(list((tmp_path / "cache_b" / "native").glob("joint_linear_*.so"))) == 1


def test_a_rebuild_of_unchanged_inputs_keeps_the_fmu_and_a_changed_design_rebuilds(tmp_path):
    """Reproducible builds (issue 33, item 7): the same sources and compiler give the same
    bytes, and an up-to-date FMU is kept as it is (demo no longer rewrites fmus/, resumable
    studies see the same sha256); the build stamp records compiler and flags."""
    import hashlib
    import zipfile
    first = build_joint("A", tmp_path)
    digest, mtime = hashlib.sha256(first.read_bytes()).hexdigest(), first.stat().st_mtime_ns
    again = build_joint("A", tmp_path)
    assert again.stat().st_mtime_ns == mtime                     # kept, not rewritten
    fresh = build_joint("A", tmp_path / "other")                 # built anew elsewhere
    assert hashlib.sha256(fresh.read_bytes()).hexdigest() == digest
    stamp = zipfile.ZipFile(first).read("documentation/build.txt").decode()
    assert "compiler:" in stamp and "-ffp-contract=off" in stamp
    changed = tmp_path / "A.toml"
    changed.write_text((DESIGN_DIR / "A.toml").read_text().replace("crack_bar = 120.0",
                                                                   "crack_bar = 121.0"))
    rebuilt = build_joint(changed, tmp_path)
    assert rebuilt == first and hashlib.sha256(rebuilt.read_bytes()).hexdigest() != digest
