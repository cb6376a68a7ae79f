"""The compiled stepping core (issue 20) against the Python loop on the same systems: the same
CSV bytes, the same status, reason and failure time, for Gauss–Seidel and Jacobi, extrapolation,
decimation, unit-converting links, every event kind and every FMI status path (discard,
termination at the step end, error, fatal, a non-finite output); and the Python loop where
the core cannot run a system, said in a notice."""
import json
from pathlib import Path

import pytest

from cosim.bus.run import run_bus
from cosim.bus.system import RunOptions
from cosim.master.execution.core import library
from cosim.master.execution.execution import Execution
from cosim.master.results.trace import csv_text
from cosim.master.system.spec import Connection, Event, Experiment, System, SystemSpec

from ...util import KV_MAP, build_c_fmu

if isinstance(library(), str):
    pytest.skip(f"no stepping core here: {library()}", allow_module_level=True)

REFERENCE = Path(__file__).resolve().parents[3] / "data" / "reference_fmus" / "fmi2"


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("core_fmus")
    return {n: build_c_fmu(out, n) for n in ("status_fmu", "feedthrough_fmu", "kv_joint")}


def _both(make):
    """(python result, core result) of the system ``make(engine)`` builds."""
    results = {}
    for engine in ("python", "core"):
        results[engine] = Execution(make(engine)).run()
    py, core = results["python"], results["core"]
    assert (py.engine, core.engine) == ("python", "core"), core.notices
    return py, core


def _same(py, core) -> None:
    assert (core.status, core.reason, core.failed_at_s, core.steps_done) == \
        (py.status, py.reason, py.failed_at_s, py.steps_done)
    assert csv_text(core) == csv_text(py)      # every recorded number, to the last digit


def _system(components, connections=(), stop=3.0, events=(), engine="auto", **exp):
    """In this process (``isolate = never``): the FMUs we did not build would be isolated."""
    exp.setdefault("isolate", "never")
    spec = SystemSpec({k: (str(v[0]), dict(v[1])) for k, v in components.items()},
                      tuple(connections), Experiment(0.0, stop, 1e-3, engine=engine, **exp),
                      (), tuple(events))
    return System(spec)


@pytest.mark.parametrize("case", [
    dict(joint="joint_A.fmu", stop_s=8.0),
    dict(joint="joint_B.fmu", load="full", algorithm="jacobi", extrapolate=True, decimation=7,
         stop_s=6.0),
    dict(joint="joint_C.fmu", speed_mps=80 / 3.6, stop_s=6.0, gust_n=5e4),
    dict(joint="joint_linear.fmu", speed_mps=90 / 3.6, stop_s=60.0, gust_n=2e4),
], ids=["A", "B-jacobi-extrapolate-decimation", "C-scheduled", "linear-to-jackknife"])
def test_the_bus_gives_the_same_csv_and_sidecar_bytes(fmu_dir, tmp_path, case):
    case = dict(case)
    joint = fmu_dir / case.pop("joint")
    out = {}
    for engine in ("python", "core"):
        opts = RunOptions(joint_fmu=str(joint), vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                          engine=engine, **case)
        res = run_bus(opts, tmp_path / f"{engine}.csv").result
        out[engine] = res
        assert res.engine == engine, res.notices
    _same(out["python"], out["core"])
    assert (tmp_path / "python.csv").read_bytes() == (tmp_path / "core.csv").read_bytes()
    side = {e: json.loads((tmp_path / f"{e}.json").read_text()) for e in ("python", "core")}
    for s in side.values():
        for key in ("created_utc", "command", "engine", "csv"):
            s.pop(key, None)
        assert s["configuration"]["experiment"].pop("engine") in ("python", "core")
    assert side["python"] == side["core"]


def test_the_linear_joint_run_ends_at_the_jackknife_limit_in_both(fmu_dir):
    """The case above that fails is a failure of the model, not of the core."""
    opts = RunOptions(joint_fmu=str(fmu_dir / "joint_linear.fmu"),
                      vehicle_fmu=str(fmu_dir / "vehicle.fmu"), speed_mps=90 / 3.6,
                      stop_s=60.0, gust_n=2e4, engine="core")
    res = run_bus(opts).result
    assert res.status in ("failed", "terminated") and "jackknif" in res.reason, res.reason


@pytest.mark.parametrize("mode", [1, 2, 3, 4], ids=["discard", "error", "fatal", "terminate"])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_fmi_status_paths_are_the_python_loops(fmus, mode, algorithm):
    """A status other than OK at 2 s, the failing FMU first or second in the order."""
    def make(engine):
        return _system({"s": (fmus["status_fmu"], {"mode": mode}),
                        "f": (fmus["feedthrough_fmu"], {"bias": 1.0})},
                       [Connection("s.y", "f.u", unit="deg->deg")], engine=engine,
                       algorithm=algorithm)
    py, core = _both(make)
    _same(py, core)
    assert py.status == ("terminated" if mode == 4 else "failed")


@pytest.mark.parametrize("hook", ["fail_at_s", "nan_at_s"])
def test_an_fmu_error_and_a_non_finite_output_fail_the_same_way(fmus, hook):
    def make(engine):
        return _system({"j": (fmus["kv_joint"], {hook: 1.5, "c": 2.0, "k": 30.0}),
                        "f": (fmus["feedthrough_fmu"], {})},
                       [Connection("f.y", "j.phi"), Connection("j.Mz", "f.u", scale=0.01)],
                       events=[Event("sine", {"target": "f.u", "start_s": 0.1, "amplitude": 2.0,
                                              "frequency_hz": 1.0, "cycles": 5})],
                       engine=engine)
    py, core = _both(make)
    _same(py, core)
    assert py.status == "failed" and ("nan" in py.reason or "fail_at_s" in py.reason)


def test_every_event_kind_and_scaled_links(fmus):
    events = [Event("pulse", {"target": "a.u", "start_s": 0.5, "duration_s": 0.25, "value": 3.0}),
              Event("step", {"target": "b.u", "start_s": 1.0, "value": -2.0, "base": 0.5}),
              Event("ramp", {"target": "c.u", "start_s": 0.2, "duration_s": 1.3, "value": 7.0}),
              Event("sine", {"target": "d.u", "start_s": 0.3, "amplitude": 1.5,
                             "frequency_hz": 2.0, "cycles": 3}),
              Event("set", {"target": "a.u", "time_s": 1.7, "value": 0.25})]   # after the pulse: wins

    def make(engine):
        comps = {n: (fmus["feedthrough_fmu"], {"bias": 0.1 * i}) for i, n in enumerate("abcde")}
        conns = [Connection("a.y", "e.u", scale=0.5, offset=1.0, extrapolate=True),
                 Connection("c.y", "b.u"), Connection("d.y", "c.u", unit="deg->rad")]
        return _system(comps, conns, stop=2.5, events=events, engine=engine)
    py, core = _both(make)
    _same(py, core)


def test_reference_fmus_run_on_the_core_as_in_python():
    def make(engine):
        return _system({"v": (REFERENCE / "VanDerPol.fmu", {"mu": 2.0}),
                        "d": (REFERENCE / "Dahlquist.fmu", {})}, stop=5.0, engine=engine)
    py, core = _both(make)
    _same(py, core)


def test_fmi3_reference_fmus_run_on_the_core_as_in_python():
    """FMI 3.0 on the core (issue 31): fmi3DoStep and fmi3Get/SetFloat64 with their own
    signatures; every recorded number equal to the Python loop's."""
    fmi3 = REFERENCE.parent / "fmi3"

    def make(engine):
        return _system({"v": (fmi3 / "VanDerPol.fmu", {"mu": 2.0}),
                        "d": (fmi3 / "Dahlquist.fmu", {})}, stop=5.0, engine=engine)
    py, core = _both(make)
    _same(py, core)


def test_the_bus_of_our_fmi3_build_runs_on_the_core_as_in_python(tmp_path_factory):
    from cosim.bus.build import build_joint, build_vehicle
    out = tmp_path_factory.mktemp("fmi3_core")
    joint, vehicle = build_joint("A", out, fmi_version="3"), build_vehicle(out, fmi_version="3")
    results = {}
    for engine in ("python", "core"):
        opts = RunOptions(joint_fmu=str(joint), vehicle_fmu=str(vehicle), engine=engine,
                          stop_s=8.0, isolate="never")
        results[engine] = run_bus(opts, out / f"{engine}.csv").result
    assert results["core"].engine == "core", results["core"].notices
    _same(results["python"], results["core"])
    assert (out / "python.csv").read_bytes() == (out / "core.csv").read_bytes()


def test_what_the_core_cannot_run_runs_in_python_with_a_notice(fmus):
    """The Feedthrough reference FMU has Integer, Boolean and String variables."""
    res = Execution(_system({"f": (REFERENCE / "Feedthrough.fmu", {})}, stop=0.1,
                            engine="core")).run()
    assert res.status == "ok" and res.engine == "python"
    assert any(n.startswith("engine core: f connects or records variables that are not Real")
               for n in res.notices), res.notices
    auto = Execution(_system({"f": (REFERENCE / "Feedthrough.fmu", {})}, stop=0.1)).run()
    assert auto.engine == "python" and not [n for n in auto.notices if "engine" in n]
    # an isolated FMU: its calls cross a pipe, the core cannot call them
    iso = Execution(_system({"j": (fmus["kv_joint"], {})}, stop=0.1, engine="core",
                            isolate="always")).run()
    assert iso.engine == "python" and any("is not an instance in this process the core can call"
                                          in n for n in iso.notices), iso.notices


def test_kv_map_joint_on_the_bus(kv_fmu, fmu_dir, tmp_path):
    """A supplier-like C joint through a joint map (scale and sign on every link)."""
    out = {}
    for engine in ("python", "core"):
        opts = RunOptions(joint_fmu=str(kv_fmu), vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                          joint_map=KV_MAP, engine=engine, stop_s=5.0, isolate="never",
                          params=("joint.c=8000", "joint.k=2e4"))
        out[engine] = run_bus(opts, tmp_path / f"{engine}.csv").result
    assert out["core"].engine == "core", out["core"].notices
    _same(out["python"], out["core"])
    assert (tmp_path / "python.csv").read_bytes() == (tmp_path / "core.csv").read_bytes()



def test_csv_rows_are_numpy_savetxts_text():
    """The core's %.12g against numpy.savetxt (Python's correctly rounded formatting) on
    300 000 values of every magnitude, the specials and values at rounding ties."""
    import io

    import numpy as np

    from cosim.master.execution.core import format_rows
    rng = np.random.default_rng(20)
    special = [0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 5e-324, -1e-310,
               1.7976931348623157e308, 0.5, 2.5, 1e-5, 1e-4, 9.99999999999e-5, 1e11, 1e12,
               999999999999.5, 99999999999.95, 123456789012.5, 0.1234567890125, 1e16, 1 / 3,
               -2 / 3, 1234567890123456789.0, 0.30000000000000004, 100.0, -7.0, 65536.0]
    values = np.concatenate([
        rng.standard_normal(200_000) * 10.0 ** rng.integers(-320, 308, 200_000),
        # short decimals (a trace's parameters and times): many trailing zeros to drop
        np.round(rng.standard_normal(100_000) * 1e8) / 10.0 ** rng.integers(0, 12, 100_000),
        special])
    rows = values[: len(values) // 7 * 7].reshape(-1, 7)
    ref = io.StringIO()
    np.savetxt(ref, rows, fmt="%.12g", delimiter=",")
    assert format_rows(rows) == ref.getvalue()
    tail = io.StringIO()
    np.savetxt(tail, np.array(special).reshape(-1, 1), fmt="%.12g")
    assert format_rows(np.array(special).reshape(-1, 1)) == tail.getvalue()


@pytest.mark.parametrize("hook", ["", "fail_at_s=0.4", "nan_at_s=0.4"])
def test_a_joint_driven_alone_gives_the_python_steps_numbers_and_errors(kv_fmu, hook):
    """JointDriver.step_many (the core's C loop) against one step() after the other."""
    import math

    from cosim.bus.interface import parse_joint_map
    from cosim.bus.jointdrive import JointDriver
    from cosim.master.errors import ModelError
    params = {"c": 40.0, "k": 900.0} | ({hook.split("=")[0]: float(hook.split("=")[1])}
                                         if hook else {})
    theta = [0.01 * math.sin(0.02 * k) for k in range(700)]
    rate = [0.2 * math.cos(0.02 * k) for k in range(700)]
    got = {}
    for how in ("python", "core"):
        drv = JointDriver(kv_fmu, parse_joint_map(KV_MAP), dict(params))
        drv.start()
        assert drv._drive is not None            # the FMU runs in this process: the core
        if how == "python":
            drv._drive = None                    # step_many falls back to step() each step
        try:
            out = drv.step_many(theta, rate, [3.0] * len(theta), 1e-3)
            got[how] = (out["torque_nm"].tolist(), drv.time)
        except ModelError as exc:
            got[how] = ("error", str(exc), drv.time)
        finally:
            drv.close()
    assert got["core"] == got["python"]
    assert (got["core"][0] == "error") == bool(hook)


def test_a_session_on_the_core_kicks_like_the_python_loop(fmu_dir):
    """postcritical's shooting (a Session saved, restored, advanced in chunks) against the
    Python loop, step by step: the same crossings, rates and peaks, to the last bit."""
    from cosim.analysis.periodic import Shooter
    got = {}
    for engine in ("python", "core"):
        opts = RunOptions(joint_fmu=str(fmu_dir / "joint_linear.fmu"),
                          vehicle_fmu=str(fmu_dir / "vehicle.fmu"), speed_mps=70 / 3.6,
                          params=("joint.c_nms_per_rad=3e4",), engine=engine)
        with Shooter(opts) as sh:
            got[engine] = [sh.kick(g) for g in (300.0, 3e4, 4e5)]
            cores = sh.session.__dict__.get("_cores", {})
            assert any(c is not None for c in cores.values()) == (engine == "core")
    assert got["core"] == got["python"]
    assert {k.end for k in got["core"]} >= {"crossings"}


def test_an_unknown_engine_is_a_configuration_error(fmus, tmp_path):
    from ...util import cli
    sysfile = tmp_path / "s.toml"
    sysfile.write_text(f'[experiment]\nstop_s = 0.1\nengine = "fast"\n'
                       f'[components.f]\nfmu = "{fmus["feedthrough_fmu"]}"\n')
    r = cli("run", "--system", sysfile, "--out", tmp_path / "s.csv", "--quiet")
    assert r.returncode == 2 and "experiment.engine = 'fast'; use auto, core or python" in r.stderr
    assert not (tmp_path / "s.csv").exists()
