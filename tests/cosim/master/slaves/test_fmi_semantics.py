"""The master with any FMI 2.0 CS FMU: types, status and termination, initialization, tolerance,
units, SSP types, inspect. Each test names the FMI 2.0.2 section it checks; the FMUs are the
small C FMUs of tests/data (one per feature), compared with fmpy where fmpy can run them."""
import json
import math
import zipfile

import numpy as np
import pandas as pd
import pytest

from cosim.master.errors import ConfigError, SystemStructureError
from cosim.master.execution.execution import Execution
from cosim.master.slaves.fmi2 import Fmi2Slave
from cosim.master.system.ssp import export_ssp
from cosim.master.system.spec import Connection, Event, Experiment, System, SystemSpec

from ...util import build_c_fmu, cli


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("features")
    return {n: build_c_fmu(out, n) for n in ("types_fmu", "status_fmu", "tolerance_fmu",
                                             "feedthrough_fmu", "sink_fmu")}


def _system(components, connections=(), stop=0.01, record=(), events=(), **exp):
    spec = SystemSpec({k: (str(v[0]), dict(v[1])) for k, v in components.items()},
                      tuple(connections), Experiment(0.0, stop, 1e-3, **exp), tuple(record),
                      tuple(events))
    return System(spec)


# ---------------------------------------------------------------- types (FMI 2.0.2 §2.2.7)
def test_integer_enumeration_boolean_outputs_with_the_default_record_list_equal_fmpy(fmus):
    """§2.2.7 + §2.1.2: each type read with its own function; columns equal fmpy's."""
    import fmpy
    res = Execution(_system({"t": (fmus["types_fmu"], {})})).run()
    assert res.status == "ok", res.reason
    data = res.recorder.as_dict()
    assert "t.label_out" not in data                 # Strings only when named
    ref = fmpy.simulate_fmu(str(fmus["types_fmu"]), stop_time=0.01, step_size=1e-3,
                            output_interval=1e-3, output=["x", "count", "phase", "odd"])
    for name in ("count", "phase", "odd"):
        np.testing.assert_array_equal(data[f"t.{name}"][1:], np.asarray(ref[name], float)[1:],
                                      err_msg=name)
    # x = t: fmpy accumulates time (round-off 2e-18 at 10 ms), we count steps: rtol 1e-12
    np.testing.assert_allclose(data["t.x"][1:], ref["x"][1:], rtol=1e-12, atol=0)
    # overlapping value references (vr 0: x, count, odd): distinct columns, distinct values
    assert data["t.count"][3] == 3 and data["t.x"][3] == pytest.approx(0.003, abs=1e-15)
    assert set(np.unique(data["t.odd"])) == {0.0, 1.0}


def test_strings_are_recorded_when_named_as_quoted_csv_fields(fmus, tmp_path):
    from cosim.master.results.trace import csv_text
    system = _system({"t": (fmus["types_fmu"], {"label": 'x,"y"'})},
                     record=("t.label_out", "t.count"))
    res = Execution(system).run()
    assert res.status == "ok", res.reason
    text = csv_text(res)
    assert text.splitlines()[0] == "time_s,t.label_out,t.count"
    assert text.splitlines()[2] == '0.001,"x,""y""",1'
    assert pd.read_csv(pd.io.common.StringIO(text))["t.label_out"][2] == 'x,"y"'


def test_integer_and_boolean_connections_and_conversions(fmus):
    """§2.2.7: same-type connections copy values; Real -> Integer only with convert = true."""
    comps = {"a": (fmus["types_fmu"], {}), "b": (fmus["types_fmu"], {})}
    ok = _system(comps, [Connection("a.count", "b.n_in"), Connection("a.odd", "b.b_in"),
                         Connection("a.x", "b.u")])
    data = Execution(ok).run().recorder.as_dict()
    k = np.arange(len(data["time_s"]))
    # Gauss–Seidel: b sees a's fresh count = k, so b.count = k + k
    np.testing.assert_array_equal(data["b.count"][1:], 2 * k[1:])
    with pytest.raises(SystemStructureError, match="needs an explicit conversion"):
        _system(comps, [Connection("a.x", "b.n_in")])
    conv = _system(comps, [Connection("a.x", "b.n_in", scale=1000.0, convert=True)])
    data = Execution(conv).run().recorder.as_dict()
    np.testing.assert_array_equal(data["b.count"][1:], k[1:] + k[1:])   # round(1000 t) = k
    with pytest.raises(SystemStructureError, match="a Boolean cannot be connected to a Real"):
        _system(comps, [Connection("a.odd", "b.u")])


def test_dry_run_rejects_what_the_run_would_reject(fmus, tmp_path):
    sysfile = tmp_path / "s.toml"
    sysfile.write_text(f'''
[experiment]
stop_s = 0.01
[components.t]
fmu = "{fmus['types_fmu']}"
[[events]]
type = "set"
target = "t.n_in"
time_s = 0.005
value = 2.5
''')
    r = cli("run", "--system", sysfile, "--dry-run")
    assert r.returncode == 2 and "not a whole number" in r.stderr, r.stderr
    sysfile.write_text(sysfile.read_text().replace("2.5", "2"))
    r = cli("run", "--system", sysfile, "--dry-run")
    assert r.returncode == 0, r.stderr
    r = cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "e.csv")
    df = pd.read_csv(tmp_path / "e.csv")
    assert r.returncode == 0, r.stderr
    assert df["t.count"].iloc[-1] == 10 + 2              # the event set the Integer input


# ---------------------------------------------------------------- status (§4.2.2, §4.2.3)
class CountingSlave(Fmi2Slave):
    """A Slave that counts doStep calls at or after t = 2 s."""

    calls: list = []

    def stepper(self):
        inner = super().stepper()

        def step(t, h):
            if t >= 2.0 - 1e-12:
                CountingSlave.calls.append((self.name, t))
            return inner(t, h)
        return step

    def native_functions(self):
        return None          # its step is Python's: the core cannot call it directly


@pytest.mark.parametrize("mode, word", [(1, "discard"), (2, "error"), (3, "fatal")])
def test_one_time_failure_ends_the_run_failed_without_retry(fmus, mode, word):
    CountingSlave.calls = []
    system = _system({"s": (fmus["status_fmu"], {"mode": mode}),
                      "f": (fmus["feedthrough_fmu"], {})},
                     [Connection("s.y", "f.u", unit="deg->deg")], stop=3.0)
    slaves = {}

    def factory(info, name):
        slaves[name] = CountingSlave(info, name)
        return slaves[name]
    res = Execution(system, slave_factory=factory).run()
    assert res.status == "failed" and word in res.reason, res.reason
    assert "reported by the FMU" in res.reason and "one-time failure requested" in res.reason
    assert res.failed_at_s == pytest.approx(2.0)
    assert [c for c in CountingSlave.calls if c[0] == "s"] == [("s", pytest.approx(2.0))]
    assert res.recorder.time_s[-1] == pytest.approx(2.0)       # everything up to 2 s is kept
    assert slaves["s"].health == word and slaves["f"].health == "ok"


def test_fatal_means_nothing_more_is_called(fmus, monkeypatch):
    system = _system({"s": (fmus["status_fmu"], {"mode": 3})}, stop=3.0)
    called = []
    slave = {}

    def factory(info, name):
        slave["s"] = Fmi2Slave(info, name)
        return slave["s"]
    res = Execution(system, slave_factory=factory).run()
    fmu = slave["s"]._fmu
    monkeypatch.setattr(fmu, "terminate", lambda: called.append("terminate"))
    monkeypatch.setattr(fmu, "fmi2FreeInstance", lambda c: called.append("free"))
    slave["s"].close()          # already closed by the run; a second close must do nothing
    assert res.status == "failed" and slave["s"].health == "fatal" and called == []


def test_a_termination_request_ends_the_run_cleanly(fmus, tmp_path):
    """§4.2.3: discard + fmi2Terminated = the FMU ends the simulation: status terminated, exit 0."""
    sysfile = tmp_path / "t.toml"
    sysfile.write_text(f'''
[experiment]
stop_s = 5.0
[components.s]
fmu = "{fmus['status_fmu']}"
start = {{ mode = 4 }}
''')
    r = cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "t.csv")
    assert r.returncode == 0, r.stderr
    side = json.loads((tmp_path / "t.json").read_text())
    assert side["status"] == "terminated" and side["failed_at_s"] == pytest.approx(2.0)
    assert "end of the scenario reached" in side["reason"]
    assert pd.read_csv(tmp_path / "t.csv")["time_s"].iloc[-1] == pytest.approx(2.0)


def test_a_one_time_error_through_the_cli_is_exit_3_with_partial_csv(fmus, tmp_path):
    sysfile = tmp_path / "e.toml"
    sysfile.write_text(f'''
[experiment]
stop_s = 5.0
[components.s]
fmu = "{fmus['status_fmu']}"
start = {{ mode = 2 }}
''')
    r = cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "e.csv")
    assert r.returncode == 3 and "fmi2DoStep(t = 2 s" in r.stderr, r.stderr
    assert json.loads((tmp_path / "e.json").read_text())["status"] == "failed"
    assert len(pd.read_csv(tmp_path / "e.csv")) == 2001


# ---------------------------------------------------------------- initialization (§3.2.3)
def test_connected_inputs_are_propagated_during_initialization(fmus):
    """a.y = 2 a.u + bias feeds b.u: at t = 0 b.u = a.y (libcosim and fmpy do the same)."""
    system = _system({"a": (fmus["feedthrough_fmu"], {"bias": 3.0}),
                      "b": (fmus["feedthrough_fmu"], {})},
                     [Connection("a.y", "b.u")], record=("a.y", "b.u", "b.y"))
    data = Execution(system).run().recorder.as_dict()
    assert (data["a.y"][0], data["b.u"][0], data["b.y"][0]) == (3.0, 3.0, 6.0)


def test_t0_sample_equals_libcosim(fmus, tmp_path):
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    system = _system({"a": (fmus["feedthrough_fmu"], {"bias": 3.0}),
                      "b": (fmus["feedthrough_fmu"], {})}, [Connection("a.y", "b.u")],
                     record=("b.y",))
    ours = Execution(system).run().recorder.as_dict()["b.y"][0]
    export_ssp(system, tmp_path / "f.ssp")
    with zipfile.ZipFile(tmp_path / "f.ssp") as zf:
        zf.extractall(tmp_path / "u")
    ex = CosimExecution.from_ssp_file(ssp_path=str(tmp_path / "u"), step_size=1_000_000)
    from libcosimpy.CosimEnums import CosimVariableType
    obs = CosimObserver.create_time_series()
    ex.add_observer(obs)
    b = ex.slave_index_from_instance_name("b")
    obs.start_time_series(b, value_reference=1, variable_type=CosimVariableType.REAL)
    assert ex.simulate_until(target_time=2_000_000)
    times, _, values = obs.time_series_real_samples(b, 1, 0, 3)
    assert times[0] == 0 and values[0] == ours == 6.0     # the t = 0 sample


# ---------------------------------------------------------------- tolerance (§2.1.6)
@pytest.mark.parametrize("given, expected", [(None, 1e-5), (1e-7, 1e-7)])
def test_tolerance_from_the_experiment_or_the_fmus_default(fmus, given, expected):
    system = _system({"t": (fmus["tolerance_fmu"], {})}, tolerance=given)
    res = Execution(system).run()
    assert res.status == "ok" and res.recorder.as_dict()["t.tol"][-1] == expected


def test_tolerance_on_the_command_line(fmus, tmp_path):
    sysfile = tmp_path / "t.toml"
    sysfile.write_text(f'[experiment]\nstop_s = 0.01\n[components.t]\nfmu = "{fmus["tolerance_fmu"]}"\n')
    r = cli("run", "--system", sysfile, "--tolerance", "1e-6", "--quiet", "--out", tmp_path / "t.csv")
    assert r.returncode == 0, r.stderr
    assert pd.read_csv(tmp_path / "t.csv")["t.tol"].iloc[-1] == 1e-6
    r = cli("run", "--system", sysfile, "--tolerance", "-1", "--dry-run")
    assert r.returncode == 2 and "tolerance" in r.stderr


# ---------------------------------------------------------------- units (§2.2.2)
def test_a_unit_of_the_same_quantity_is_converted_with_a_notice(fmus):
    """FMI 2.0.2 §2.2.2: deg (BaseUnit rad, factor pi/180) -> rad (the sink's suffix) is one
    quantity: converted on the connection, with a notice naming both units."""
    comps = {"a": (fmus["feedthrough_fmu"], {"bias": 90.0}), "s": (fmus["sink_fmu"], {})}
    auto = _system(comps, [Connection("a.y", "s.u_rad")], record=("s.u_rad",))
    assert any("a.y -> s.u_rad: deg converted to rad" in n for n in auto.notices), auto.notices
    system = _system(comps, [Connection("a.y", "s.u_rad", *_deg_rad(), unit="deg->rad")],
                     record=("s.u_rad",))
    for sysm in (auto, system):
        data = Execution(sysm).run().recorder.as_dict()
        # 90 deg * pi/180: one multiplication each way, rel 1e-15
        assert data["s.u_rad"][0] == pytest.approx(math.pi / 2, rel=1e-15)
    explicit = _system(comps, [Connection("a.y", "s.u_rad", scale=2.0)])    # explicit: accepted
    assert all("u_rad" not in n for n in explicit.notices)


def _deg_rad():
    from cosim.master.model.units import unit_conversion
    return unit_conversion("deg->rad")


def test_named_unit_conversion_in_a_system_file(fmus, tmp_path):
    sysfile = tmp_path / "u.toml"
    sysfile.write_text(f'''
connections = [{{ from = "a.y", to = "s.u_rad", unit = "deg->rad" }}]
record = ["s.u_rad"]
[experiment]
stop_s = 0.01
[components.a]
fmu = "{fmus['feedthrough_fmu']}"
start = {{ bias = 180 }}
[components.s]
fmu = "{fmus['sink_fmu']}"
''')
    r = cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "u.csv")
    assert r.returncode == 0, r.stderr
    assert pd.read_csv(tmp_path / "u.csv")["s.u_rad"].iloc[0] == pytest.approx(math.pi, rel=1e-11)


# ---------------------------------------------------------------- SSP types, inspect
def test_ssp_parameters_typed_from_the_model_description_and_only_connected_connectors(fmus,
                                                                                        tmp_path):
    system = _system({"a": (fmus["feedthrough_fmu"], {"bias": 2}), "s": (fmus["sink_fmu"], {})},
                     [Connection("a.y", "s.u_rad", *_deg_rad(), unit="deg->rad")])
    ssp = export_ssp(system, tmp_path / "x.ssp")
    ssd = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    assert '<ssv:Real value="2.0"' in ssd and "ssv:Integer" not in ssd
    assert 'name="u" kind="input"' not in ssd            # a's unconnected input: no connector


def test_inspect_shows_capabilities_units_and_json(fmus):
    r = cli("inspect", fmus["feedthrough_fmu"])
    assert r.returncode == 0 and "canHandleVariableCommunicationStepSize=True" in r.stdout
    assert "[deg = 0.01745329252 rad]" in r.stdout
    r = cli("inspect", fmus["types_fmu"], "--json")
    data = json.loads(r.stdout)
    kinds = {v["name"]: (v["type"], v["value_reference"]) for v in data["variables"]}
    assert kinds["count"] == ("Integer", 0) and kinds["odd"] == ("Boolean", 0)
    assert kinds["phase"] == ("Enumeration", 1) and kinds["label_out"] == ("String", 1)


def test_an_fmu_without_outputs_runs(fmus):
    system = _system({"s": (fmus["sink_fmu"], {})}, events=(Event("set", {
        "target": "s.u_rad", "time_s": 0.005, "value": 1.0}),))
    res = Execution(system).run()
    assert res.status == "ok" and list(res.recorder.as_dict()) == ["time_s"]


# ---------------------------------------------------------------- CSV (RFC 4180)
@pytest.mark.parametrize("engine", ["core", "python"])
def test_csv_headers_quote_names_with_commas_and_quotes(tmp_path, engine):
    """FMI 2.0 matrix names (``A[1,1]``, ``der(x[2,3])``) and a name with ``"`` and ``,``:
    the header quotes them, so pandas and the csv module read every column back by name."""
    import csv
    fmu = build_c_fmu(tmp_path, "matrix_names_fmu")
    sysfile = tmp_path / "s.toml"
    sysfile.write_text('record = ["m.A[1,1]", "m.der(x[2,3])"]\n'
                       f'[experiment]\nstop_s = 0.01\nstep_s = 0.001\nengine = "{engine}"\n'
                       f'[components.m]\nfmu = "{fmu}"\n'
                       'start = { "A[1,1]" = 1.5, "say \\"hi\\", ok" = 0.25 }\n')
    r = cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "m.csv")
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(tmp_path / "m.csv")
    assert list(df.columns) == ["time_s", "m.A[1,1]", "m.der(x[2,3])"]
    assert df["m.der(x[2,3])"].iloc[-1] == 2 * 1.5 + 0.25        # exact in binary
    with open(tmp_path / "m.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert header == list(df.columns)


def test_command_options_replace_a_system_files_experiment_with_a_notice(fmus, tmp_path):
    """--stop-time, --step and --algorithm given with --system are applied, each said in a
    notice and the sidecar, never ignored (issue 32, item 4)."""
    sysfile = tmp_path / "s.toml"
    sysfile.write_text(f'[experiment]\nstop_s = 1.0\nstep_s = 0.01\n'
                       f'[components.f]\nfmu = "{fmus["feedthrough_fmu"]}"\n')
    r = cli("run", "--system", sysfile, "--out", tmp_path / "o.csv", "--stop-time", "0.5",
            "--step", "0.02", "--algorithm", "jacobi")
    assert r.returncode == 0, r.stderr
    for words in ("--stop-time 0.5 s replaces the system file's stop_s = 1 s",
                  "--step 0.02 s replaces the system file's step_s = 0.01 s",
                  "--algorithm jacobi replaces the system file's algorithm = gauss-seidel"):
        assert words in r.stderr, r.stderr
    side = json.loads((tmp_path / "o.json").read_text())
    exp = side["configuration"]["experiment"]
    assert (exp["stop_s"], exp["step_s"], exp["algorithm"]) == (0.5, 0.02, "jacobi")
    assert pd.read_csv(tmp_path / "o.csv")["time_s"].iloc[-1] == pytest.approx(0.5, abs=1e-12)
    assert len(pd.read_csv(tmp_path / "o.csv")) == 26              # 0, 0.02 … 0.5


def test_an_fmu_without_outputs_gets_a_notice_naming_record(fmus):
    """Tools that make every state local leave nothing to record by default (issue 32, 8)."""
    system = _system({"s": (fmus["sink_fmu"], {})}, [])
    assert any(n.startswith("s (sink_fmu.fmu) has no outputs") and "record" in n
               for n in system.notices), system.notices
    feed = _system({"a": (fmus["feedthrough_fmu"], {})}, [])
    assert not any("has no outputs" in n for n in feed.notices)


def test_dry_run_says_what_the_run_says_before_its_first_step(fmu_dir):
    """--dry-run makes the run's checks with the events included (issue 43): the gust's
    input is driven by an event, not 'not connected', and an event after the stop time is
    named as the run names it."""
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_A.fmu",
            "--dry-run", "--gust-at", "100", "--stop-time", "10")
    assert r.returncode == 0, r.stderr
    assert "vehicle.gust_force_n is driven by a scenario event" in r.stderr
    assert "gust_force_n is not connected" not in r.stderr
    assert "vehicle.gust_force_n: the event at 100 s lies after the stop time 10 s: it never " \
        "acts" in r.stderr
