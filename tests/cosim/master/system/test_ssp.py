"""SSP 1.0 export/import: round trip through our master, fmpy's reader, libcosim and the CLI."""
import dataclasses
import importlib.util
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cosim.master.execution.execution import Execution
from cosim.master.system.ssp import export_ssp, import_ssp
from cosim.master.system.spec import Connection, Experiment, System, SystemSpec

from ...util import cli

ROOT = Path(__file__).resolve().parents[4]


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    """Two tiny C FMUs (mass, spring-damper) in a loop, built by the benchmark's builder."""
    if not (shutil.which("gcc") or shutil.which("cc")):
        pytest.skip("no C compiler")
    spec_ = importlib.util.spec_from_file_location("master_overhead",
                                                   ROOT / "benchmarks" / "master_overhead.py")
    bench = importlib.util.module_from_spec(spec_)
    spec_.loader.exec_module(bench)
    fmus = bench.build(tmp_path_factory.mktemp("tiny"))
    # a scaled connection with an offset exercises ssc:LinearTransformation (factor, offset)
    return SystemSpec({"mass": (str(fmus["mass"]), {}), "spring": (str(fmus["spring"]), {})},
                      (Connection("mass.x", "spring.x"), Connection("mass.v", "spring.v"),
                       Connection("spring.F", "mass.F", scale=0.5, offset=0.25)),
                      Experiment(0.0, 2.0, 1e-3, "jacobi"), record=("mass.x", "mass.v"))


def test_export_import_round_trip_runs_identically(loop, tmp_path):
    system = System(loop)
    ssp = export_ssp(system, tmp_path / "loop.ssp")
    back = import_ssp(ssp, step_s=1e-3, extract_to=tmp_path / "x")
    assert set(back.components) == {"mass", "spring"}
    assert {(c.source, c.target, c.scale, c.offset) for c in back.connections} == \
        {(c.source, c.target, c.scale, c.offset) for c in loop.connections}
    assert back.experiment.stop_s == pytest.approx(2.0)
    # SSP 1.0 has no element for the master's algorithm: our annotation carries it
    assert back.experiment.algorithm == "jacobi"
    a = Execution(system).run().recorder.column("mass.x")
    b = Execution(System(back)).run().recorder.column("mass.x")
    assert np.abs(a).max() > 0 and np.array_equal(a, b)    # same FMUs, same steps: bit for bit


def test_exported_ssp_runs_in_libcosim_with_the_same_result(loop, tmp_path):
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    system = System(loop)
    ssp = export_ssp(system, tmp_path / "loop.ssp")
    with zipfile.ZipFile(ssp) as zf:
        zf.extractall(tmp_path / "u")
    ex = CosimExecution.from_ssp_file(ssp_path=str(tmp_path / "u"), step_size=1_000_000)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.simulate_until(target_time=2_000_000_000)       # libcosim: integer ns
    mass = ex.slave_index_from_instance_name("mass")
    x_lc = obs.last_real_values(mass, [1])[0]
    x_ours = Execution(system).run().recorder.column("mass.x")[-1]
    # both are fixed-step Jacobi at 1 ms: equal to round-off (rtol 1e-12)
    assert x_lc == pytest.approx(x_ours, rel=1e-12)


def test_cli_export_then_run_the_ssp_with_its_gust(fmu_dir, tmp_path):
    """The exported system carries the scenario events (an annotation of the default
    experiment), says so, and runs with them exactly as the default bus did (issue 24 item 7)."""
    common = ("--stop-time", "6", "--gust-at", "1", "--quiet")
    a = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_B.fmu",
            "--param", "vehicle.theta0_rad=0.01", *common, "--out", tmp_path / "a.csv",
            "--export-ssp", tmp_path / "bus.ssp")
    assert a.returncode == 0, a.stderr
    assert "1 scenario event(s) (gust) written as the SSP annotation" in a.stderr
    spec = import_ssp(tmp_path / "bus.ssp")
    assert [(e.kind, e.params["start_s"], e.params["force_n"]) for e in spec.events] == \
        [("gust", 1.0, 1000.0)]
    b = cli("run", "--system", tmp_path / "bus.ssp", "--quiet", "--out", tmp_path / "b.csv")
    assert b.returncode == 0, b.stderr
    da, db = pd.read_csv(tmp_path / "a.csv"), pd.read_csv(tmp_path / "b.csv")
    theta_a, theta_b = da["vehicle.theta_rad"].to_numpy(), db["vehicle.theta_rad"].to_numpy()
    assert len(theta_a) == len(theta_b) == 6001 and abs(theta_a[0]) == pytest.approx(0.01)
    # the same FMUs, start values, connections, steps and gust: identical (without the gust
    # θ differs from 1.2 s on)
    assert np.array_equal(theta_a, theta_b)


def test_exported_default_bus_with_native_fmus_runs_in_libcosim_like_buscosim(fmu_dir, tmp_path):
    """Issue 9: the exported SSP of the default bus (native FMUs) in libcosim (optional)."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    common = ("--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_B.fmu",
              "--param", "vehicle.theta0_rad=0.02", "--stop-time", "2", "--gust-n", "0",
              "--algorithm", "jacobi", "--quiet")
    r = cli("run", *common, "--out", tmp_path / "a.csv", "--export-ssp", tmp_path / "bus.ssp")
    assert r.returncode == 0, r.stderr
    with zipfile.ZipFile(tmp_path / "bus.ssp") as zf:
        zf.extractall(tmp_path / "u")
    ex = CosimExecution.from_ssp_file(ssp_path=str(tmp_path / "u"), step_size=1_000_000)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.simulate_until(target_time=2_000_000_000)
    vehicle = ex.slave_index_from_instance_name("vehicle")
    vr = next(v.reference for v in ex.slave_variables(vehicle) if v.name == b"theta_rad")
    theta_lc = obs.last_real_values(vehicle, [vr])[0]
    theta_ours = pd.read_csv(tmp_path / "a.csv")["vehicle.theta_rad"].to_numpy()[-1]
    assert abs(theta_ours) > 1e-4
    # the same fixed-step Jacobi coupling at 1 ms: equal to the CSV's %.12g (rel 1e-10)
    assert theta_lc == pytest.approx(theta_ours, rel=1e-10)


def _ecospy():
    """ecospy, or a skip that says why (not installed; its library lacks libtbb12)."""
    try:
        import ecospy
    except ImportError:
        pytest.skip("ecospy is not installed (pip install -e '.[test]')")
    except OSError as exc:          # its libecosc.so needs Debian's libtbb12 (.ci/run)
        pytest.skip(f"ecospy cannot load its library: {exc}")
    return ecospy


def test_exported_default_bus_runs_in_ecos_with_every_start_value_applied(fmu_dir, tmp_path):
    """Issue 43: ecos applies the start values of one parameter set, named at init(); every
    component's set is named 'start_values', so one init applies the vehicle's θ0 and the
    joint's temperature alike (per-component names let it apply one of them)."""
    ecospy = _ecospy()
    common = ("--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_B.fmu",
              "--param", "vehicle.theta0_rad=0.02", "--param", "joint.temperature_c=60 degC",
              "--stop-time", "2", "--gust-n", "0", "--algorithm", "jacobi", "--quiet")
    r = cli("run", *common, "--out", tmp_path / "a.parquet", "--export-ssp",
            tmp_path / "bus.ssp")                  # Parquet: every float64 bit of our trace
    assert r.returncode == 0, r.stderr
    with zipfile.ZipFile(tmp_path / "bus.ssp") as zf:
        zf.extractall(tmp_path / "u")
    sim = ecospy.EcosSimulation(step_size=1e-3, ssp_path=str(tmp_path / "u"))
    assert sim.init(parameter_set="start_values")
    assert sim.get_real("joint::temperature_c") == 60.0
    theta = [sim.get_real("vehicle::theta_rad")]
    for _ in range(2000):
        sim.step(1)
        theta.append(sim.get_real("vehicle::theta_rad"))
    sim.terminate()
    ours = pd.read_parquet(tmp_path / "a.parquet")["vehicle.theta_rad"].to_numpy()
    assert len(ours) == len(theta) and abs(ours[0]) == pytest.approx(0.02)
    # the same fixed-step Jacobi coupling at 1 ms, the same FMU binaries: equal to round-off
    # (the 1e-12 of the peak)
    assert np.abs(np.asarray(theta) - ours).max() <= 1e-12 * np.abs(ours).max()


@pytest.mark.parametrize("source", ["/etc/x.fmu", "resources/../../x.fmu", "file:///tmp/x.fmu"])
def test_an_ssp_component_must_come_from_inside_the_archive(loop, tmp_path, source):
    """A source that is absolute, a URI or climbs out of the archive would run an FMU from
    anywhere on the host: refused naming the component (exit 2)."""
    ssp = export_ssp(System(loop), tmp_path / "loop.ssp")
    with zipfile.ZipFile(ssp) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    entries["SystemStructure.ssd"] = entries["SystemStructure.ssd"].replace(
        b'source="resources/mass.fmu"', f'source="{source}"'.encode())
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as zf:
        for n, d in entries.items():
            zf.writestr(n, d)
    from cosim.master.errors import ConfigError
    with pytest.raises(ConfigError, match="component 'mass': source .* must be a relative path"):
        import_ssp(bad)
    r = cli("run", "--system", bad, "--dry-run")
    assert r.returncode == 2 and "must be a relative path" in r.stderr, r.stderr


def test_a_system_file_that_is_not_utf8_is_a_configuration_error(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('[experiment]\nstop_s = 1.0 # Länge\n'.encode("latin-1"))
    r = cli("run", "--system", bad, "--dry-run")
    assert r.returncode == 2 and "not UTF-8 text" in r.stderr and "latin1.toml" in r.stderr
    assert "Traceback" not in r.stderr


def _rezip(ssp, out, rename=None, drop=()):
    """A copy of ``ssp`` with members renamed (``{old: new}``) and some dropped."""
    rename = rename or {}
    with zipfile.ZipFile(ssp) as zf, zipfile.ZipFile(out, "w") as zo:
        for n in zf.namelist():
            if n not in drop:
                zo.writestr(rename.get(n, n), zf.read(n))
    return out


def test_the_export_carries_step_tolerance_and_settings_and_runs_the_same(loop, tmp_path):
    """Issue 32 item 3: 1e-4 s stayed 1 ms after export; a component without connections
    was an empty <Connectors/>, which the SSP schema (fmpy's reader validates) refuses."""
    spec = dataclasses.replace(
        loop, experiment=dataclasses.replace(loop.experiment, step_s=1e-4, stop_s=0.5,
                                             tolerance=1e-7, stop_time_defined=True),
        components=dict(loop.components, lonely=loop.components["mass"]),
        accept_problems=frozenset({"lonely"}), stop_time_defined={"spring": False})
    system = System(spec)
    back = import_ssp(export_ssp(system, tmp_path / "s.ssp"), extract_to=tmp_path / "x")
    for field in ("step_s", "stop_s", "tolerance", "algorithm", "stop_time_defined"):
        assert getattr(back.experiment, field) == getattr(spec.experiment, field), field
    assert back.stop_time_defined == {"spring": False} and back.accept_problems == {"lonely"}
    assert back.notes == ()                    # the step is ours: nothing to say
    a = Execution(system).run().recorder.column("mass.x")
    b = Execution(System(back)).run().recorder.column("mass.x")
    assert len(a) == 5001 and np.array_equal(a, b)


def test_fmus_at_the_archive_root_and_the_osp_step_annotation_are_read(loop, tmp_path):
    """As libcosim's demo SSPs are written: FMUs beside SystemStructure.ssd, the step in
    OSP's FixedStepAlgorithm annotation (ours removed), said in a note."""
    import re
    ssp = export_ssp(System(loop), tmp_path / "loop.ssp")
    with zipfile.ZipFile(ssp) as zf:
        ssd = zf.read("SystemStructure.ssd").decode()
    ssd = ssd.replace('source="resources/', 'source="')
    ssd = re.sub(r'<ssc:Annotation type="org.buscosim.experiment">.*?</ssc:Annotation>', "",
                 ssd, flags=re.S).replace('baseStepSize="0.001"', 'baseStepSize="0.0001"')
    osp = tmp_path / "osp.ssp"
    with zipfile.ZipFile(ssp) as zf, zipfile.ZipFile(osp, "w") as zo:
        zo.writestr("SystemStructure.ssd", ssd)
        for n in ("mass", "spring"):
            zo.writestr(f"{n}.fmu", zf.read(f"resources/{n}.fmu"))
    back = import_ssp(osp, extract_to=tmp_path / "y")
    assert back.experiment.step_s == 1e-4 and back.experiment.algorithm == "jacobi"
    assert back.notes[0].startswith("step 0.0001 s and Jacobi coupling from the SSP's OSP "
                                    "annotation (FixedStepAlgorithm")
    assert System(back).notices[0] == back.notes[0]


def test_a_bare_ssd_beside_its_fmus_runs(loop, tmp_path):
    ssp = export_ssp(System(loop), tmp_path / "loop.ssp")
    with zipfile.ZipFile(ssp) as zf:
        zf.extractall(tmp_path / "u")
    r = cli("run", "--system", tmp_path / "u" / "SystemStructure.ssd", "--out",
            tmp_path / "b.csv", "--quiet")
    assert r.returncode == 0, r.stderr
    assert len(pd.read_csv(tmp_path / "b.csv")) == 2001


def test_an_ssp_fmu_error_names_the_archive_member(loop, tmp_path):
    ssp = export_ssp(System(loop), tmp_path / "loop.ssp")
    broken = tmp_path / "broken.ssp"
    with zipfile.ZipFile(ssp) as zf, zipfile.ZipFile(broken, "w") as zo:
        for n in zf.namelist():
            zo.writestr(n, zf.read(n) if n != "resources/mass.fmu" else b"not a zip")
    r = cli("run", "--system", broken, "--dry-run")
    assert r.returncode == 2 and "broken.ssp:resources/mass.fmu" in r.stderr, r.stderr
    assert "buscosim_ssp_" not in r.stderr
    missing = _rezip(ssp, tmp_path / "missing.ssp", drop=("resources/spring.fmu",))
    r = cli("run", "--system", missing, "--dry-run")
    assert r.returncode == 2 and "missing.ssp:resources/spring.fmu: no such FMU in the " \
        "archive (it holds resources/mass.fmu)" in r.stderr, r.stderr


def _validate_ssd(ssp: Path) -> None:
    """SystemStructure.ssd of ``ssp`` against the SSP 1.0 schemas fmpy ships (lxml)."""
    import fmpy
    from lxml import etree
    schema = etree.XMLSchema(etree.parse(str(Path(fmpy.__file__).parent / "ssp" / "schema"
                                             / "SystemStructureDescription.xsd")))
    with zipfile.ZipFile(ssp) as zf:
        doc = etree.fromstring(zf.read("SystemStructure.ssd"))
    assert schema.validate(doc), f"{ssp.name}: {schema.error_log}"


def test_every_export_validates_against_the_ssp_schema(loop, fmu_dir, tmp_path):
    """Issue 43: a system without connections got an empty <ssd:Connections/>, which our own
    import then refused. The loop, one component alone, the bus (events, units, parameters),
    its FMI 3.0 build and an ME component: every SSD validates and reads back."""
    from cosim.bus.build import build_joint, build_vehicle
    from cosim.bus.system import RunOptions, default_system
    alone = SystemSpec({"mass": loop.components["mass"]}, (), Experiment(0.0, 1.0, 1e-3))
    bus, _ = default_system(RunOptions(joint_fmu=str(fmu_dir / "joint_A.fmu"),
                                       vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                                       params=("joint.temperature_c=60 degC",)))
    fmi3 = tmp_path / "fmi3"
    bus3, _ = default_system(RunOptions(joint_fmu=str(build_joint("A", fmi3, fmi_version="3")),
                                        vehicle_fmu=str(build_vehicle(fmi3, fmi_version="3"))))
    me, _ = default_system(RunOptions(
        joint_fmu=str(build_joint("A", tmp_path / "me", interface="model-exchange")),
        vehicle_fmu=str(fmu_dir / "vehicle.fmu")))
    for name, spec in (("loop", loop), ("alone", alone), ("bus", bus), ("bus3", bus3),
                       ("me", me)):
        ssp = export_ssp(System(spec), tmp_path / f"{name}.ssp")
        _validate_ssd(ssp)
        back = import_ssp(ssp, extract_to=tmp_path / f"x_{name}")
        assert set(back.components) == set(spec.components), name


def test_per_connection_extrapolation_survives_the_round_trip(fmu_dir, tmp_path):
    """--extrapolate extrapolates the torque only (θ, θ̇ feed the joint's own path): after
    export and import the same connections, so the same trace bytes (issue 43: every
    connection extrapolated, θ 0.14 % of its peak away)."""
    common = ("--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_A.fmu",
              "--stop-time", "8", "--extrapolate", "--quiet")
    r = cli("run", *common, "--out", tmp_path / "a.csv", "--export-ssp", tmp_path / "bus.ssp")
    assert r.returncode == 0, r.stderr
    back = import_ssp(tmp_path / "bus.ssp", extract_to=tmp_path / "x")
    kept = {(c.source, c.target): c.extrapolate for c in back.connections}
    assert kept[("vehicle.theta_rad", "joint.theta_rad")] is False
    assert kept[("joint.torque_nm", "vehicle.joint_torque_nm")] is None
    r = cli("run", "--system", tmp_path / "bus.ssp", "--quiet", "--out", tmp_path / "b.csv")
    assert r.returncode == 0, r.stderr
    a, b = pd.read_csv(tmp_path / "a.csv"), pd.read_csv(tmp_path / "b.csv")
    assert np.array_equal(a["vehicle.theta_rad"], b["vehicle.theta_rad"])
