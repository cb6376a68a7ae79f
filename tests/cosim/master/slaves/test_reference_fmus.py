"""The Modelica Reference FMUs (tests/data/reference_fmus: FMI 2.0 and 3.0, CS and ME) through
``buscosim run --system`` against ``fmpy.simulate_fmu`` on the same file and settings.

Co-simulation: the same FMU code with the same inputs gives the same numbers; our CSV has
12 significant digits, so rtol 1e-9. Model Exchange: both integrate with CVODE (fmpy's
binding) at the same relative tolerance, so rtol 1e-6 with an absolute floor of 1e-9 of
the signal's range (values that pass through zero, a ball at rest at 1e-308).
"""
import json
import signal
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cosim.cli.app import main

from ...util import DATA

REF = DATA / "reference_fmus"
#: model: (stop time, communication step = output interval): whole multiples of the
#: models' fixed internal steps (README of the Reference FMUs)
SETTINGS = {"BouncingBall": (3.0, 0.01), "Dahlquist": (10.0, 0.1), "Stair": (10.0, 0.2),
            "VanDerPol": (20.0, 0.1), "Resource": (1.0, 0.1), "Feedthrough": (2.0, 0.1),
            "StateSpace": (10.0, 0.1)}
#: start values that make every type of Feedthrough carry something
FEED_STARTS = {"fmi2": {"Float64_continuous_input": 3.25, "Float64_discrete_input": -1.5,
                        "Int32_input": -7, "Boolean_input": True, "Enumeration_input": 2},
               "fmi3": {"Float32_continuous_input": 1.5, "Float64_continuous_input": 3.25,
                        "Int8_input": -7, "UInt8_input": 200, "Int16_input": -30000,
                        "UInt16_input": 60000, "Int32_input": -2 ** 31, "UInt32_input": 2 ** 32 - 1,
                        "Int64_input": -2 ** 40, "UInt64_input": 2 ** 40, "Boolean_input": True,
                        "Enumeration_input": 2}}


def _cases():
    import fmpy
    out = []
    for version in ("fmi2", "fmi3"):
        for fmu in sorted((REF / version).glob("*.fmu")):
            md = fmpy.read_model_description(str(fmu))
            for kind, el in (("co-simulation", md.coSimulation), ("model-exchange",
                                                                   md.modelExchange)):
                if el is not None:
                    out.append((version, fmu.stem, kind))
    return out


CASES = _cases()


def test_every_reference_fmu_has_settings():
    """A new Reference FMU (not Clocks: clocks are refused) must get settings here."""
    assert {m for _, m, _ in CASES} == set(SETTINGS)
    assert len(CASES) == 26                       # 6 FMI 2.0 + 7 FMI 3.0 models, CS and ME


def run_cli(*argv) -> int:
    """``buscosim`` in this process (its signal handlers restored afterwards)."""
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return main([str(a) for a in argv])
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)


def _system_file(path: Path, fmu: Path, kind: str, stop: float, h: float, starts: dict,
                 record=()) -> Path:
    lines = [f"record = {json.dumps(list(record))}"] if record else []
    lines += ["[experiment]", f"stop_s = {stop}", f"step_s = {h}", 'isolate = "never"',
             "[components.m]", f'fmu = "{fmu}"', f'interface = "{kind}"']
    if starts:
        lines.append("[components.m.start]")
        lines += [f"{json.dumps(k)} = {json.dumps(v)}" for k, v in starts.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def _reference(fmu: Path, kind: str, stop: float, h: float, starts: dict):
    import fmpy
    extra = {"step_size": h} if kind == "co-simulation" else {"record_events": False,
                                                               "solver": "CVode"}
    return fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation" if kind == "co-simulation"
                             else "ModelExchange", stop_time=stop, output_interval=h,
                             start_values=starts, **extra)


def _column(ref, name: str) -> np.ndarray:
    """fmpy's column of ``name``; ``y[2]`` / ``A[1,3]`` are elements of the array ``y`` / ``A``."""
    base, _, index = name.partition("[")
    values = ref[base]
    if not index:
        return np.asarray(values, float)
    flat = np.ravel_multi_index([int(i) - 1 for i in index[:-1].split(",")], values.shape[1:])
    return np.asarray(values.reshape(len(values), -1)[:, flat], float)


@pytest.mark.parametrize("version, model, kind", CASES)
def test_reference_fmu_matches_fmpy(tmp_path, version, model, kind):
    stop, h = SETTINGS[model]
    fmu = REF / version / f"{model}.fmu"
    starts = FEED_STARTS[version] if model == "Feedthrough" else {}
    sysfile = _system_file(tmp_path / "s.toml", fmu, kind, stop, h, starts)
    assert run_cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "r.csv") == 0
    ours = pd.read_csv(tmp_path / "r.csv")
    side = json.loads((tmp_path / "r.json").read_text())
    ref = _reference(fmu, kind, stop, h, starts)
    assert side["fmus"]["m"]["fmi_version"] == version[3] + ".0"
    assert side["fmus"]["m"]["interface"] == kind
    if model == "Stair":            # requests termination at 9 s: the 9 s sample is ours
        assert side["status"] == "terminated" and side["failed_at_s"] == 9.0
        assert ours["time_s"].iloc[-1] == pytest.approx(9.0, abs=1e-12)
    else:
        assert side["status"] == "ok" and ours["time_s"].iloc[-1] == pytest.approx(stop)
    n = min(len(ours), len(ref))
    # fmpy's ME loop stops before sampling a termination at a time event (Stair: 8.8 s)
    assert n >= len(ours) - 1 and n >= round(9.0 / h if model == "Stair" else stop / h)
    np.testing.assert_allclose(ours["time_s"][:n], ref["time"][:n], rtol=0, atol=1e-9)
    rtol = 1e-9 if kind == "co-simulation" else 1e-6
    columns = [c for c in ours.columns if c != "time_s"]
    assert columns, "no outputs recorded"
    for col in columns:
        expected = _column(ref, col[2:])[:n]
        floor = (1e-12 if kind == "co-simulation" else 1e-9) * max(1.0, np.ptp(expected))
        np.testing.assert_allclose(ours[col][:n], expected, rtol=rtol, atol=floor, err_msg=col)
    if kind == "model-exchange":
        solver = side["fmus"]["m"]["solver"]
        assert solver["steps"] > 0 and "CVODE" in solver["solver"]
        if model == "BouncingBall":
            assert solver["events_state"] >= 5          # every bounce is a state event


def test_feedthrough_carries_every_fmi3_type_including_strings_and_binaries(tmp_path):
    """FMI 3.0 §2.4.7: each type through its own get/set; String and Binary recorded when
    named (Binary as hex), integer extremes of every width exact."""
    starts = dict(FEED_STARTS["fmi3"], String_input="héllo, \"bus\"", Binary_input="0badcafe")
    fmu = REF / "fmi3" / "Feedthrough.fmu"
    record = [f"m.{n}_output" for n in ("String", "Binary", "UInt64", "Int32", "UInt32",
                                        "Boolean")]
    sysfile = _system_file(tmp_path / "s.toml", fmu, "co-simulation", 0.2, 0.1, starts, record)
    assert run_cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "r.csv") == 0
    data = pd.read_csv(tmp_path / "r.csv", dtype=str)
    last = data.iloc[-1]
    assert last["m.String_output"] == starts["String_input"]
    assert last["m.Binary_output"] == "0badcafe"
    assert int(last["m.UInt64_output"]) == 2 ** 40
    assert int(last["m.Int32_output"]) == -2 ** 31 and int(last["m.UInt32_output"]) == 2 ** 32 - 1
    assert last["m.Boolean_output"] == "1"


def test_an_fmi3_fmu_feeds_an_fmi2_fmu_in_a_system_file_and_in_ssp(tmp_path):
    """FMI 3.0 Dahlquist (ME) x -> FMI 2.0 Feedthrough (CS) Float64_continuous_input; the same
    system exported to SSP (implementation="ModelExchange" kept) and imported runs alike."""
    sysfile = tmp_path / "mixed.toml"
    sysfile.write_text(f'''
connections = ["d.x -> f.Float64_continuous_input"]
record = ["d.x", "f.Float64_continuous_output"]
[experiment]
stop_s = 2.0
step_s = 0.1
isolate = "never"
[components.d]
fmu = "{REF / 'fmi3' / 'Dahlquist.fmu'}"
interface = "model-exchange"
[components.f]
fmu = "{REF / 'fmi2' / 'Feedthrough.fmu'}"
''')
    assert run_cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "a.csv",
                   "--export-ssp", tmp_path / "mixed.ssp") == 0
    a = pd.read_csv(tmp_path / "a.csv")
    # Gauss–Seidel: the Feedthrough steps after Dahlquist and passes x on in the same step
    np.testing.assert_array_equal(a["f.Float64_continuous_output"], a["d.x"])
    assert a["d.x"].iloc[-1] == pytest.approx(np.exp(-2.0), rel=1e-3)   # x' = -x, CVODE 1e-5
    import zipfile
    ssd = zipfile.ZipFile(tmp_path / "mixed.ssp").read("SystemStructure.ssd").decode()
    assert 'implementation="ModelExchange"' in ssd
    assert run_cli("run", "--system", tmp_path / "mixed.ssp", "--step", 0.1, "--stop-time", 2.0,
                   "--quiet", "--out", tmp_path / "b.csv") == 0
    b = pd.read_csv(tmp_path / "b.csv")
    side = json.loads((tmp_path / "b.json").read_text())
    assert side["fmus"]["d"]["interface"] == "model-exchange"
    np.testing.assert_array_equal(b["d.x"], a["d.x"])


def test_clocks_and_fmi1_are_refused_with_the_reason(tmp_path):
    """A clocked FMI 3.0 FMU names the clocks and why; FMI 1.0 names the versions we run."""
    import zipfile
    from cosim.master.errors import UnsupportedFmuError
    from cosim.master.model.info import load_model_info
    src = REF / "fmi3" / "Stair.fmu"
    with zipfile.ZipFile(src) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    xml = entries["modelDescription.xml"].decode()
    clocked = xml.replace("<ModelVariables>", '<ModelVariables>\n    <Clock name="tick" '
                          'valueReference="99" causality="input" intervalVariability="constant" '
                          'intervalDecimal="1"/>', 1)
    for name, text in (("clock.fmu", clocked),
                       ("fmi1.fmu", xml.replace('fmiVersion="3.0"', 'fmiVersion="1.0"', 1))):
        with zipfile.ZipFile(tmp_path / name, "w") as zf:
            for n, d in entries.items():
                zf.writestr(n, text.encode() if n == "modelDescription.xml" else d)
    with pytest.raises(UnsupportedFmuError, match="clocks \\(tick\\)"):
        load_model_info(tmp_path / "clock.fmu")
    with pytest.raises(UnsupportedFmuError, match="FMI version 1.0"):
        load_model_info(tmp_path / "fmi1.fmu")


def test_array_elements_are_set_one_by_one(tmp_path):
    """FMI 3.0 arrays: ``D[1,1]`` and ``u[2]`` set alone, the other elements keep their start
    values. StateSpace at t = 0: y = C x0 + D u with x0 = 0, so y = (3·1, 1·5, 1·3) exactly."""
    fmu = REF / "fmi3" / "StateSpace.fmu"
    sysfile = _system_file(tmp_path / "s.toml", fmu, "co-simulation", 0.1, 0.1,
                           {"D[1,1]": 3.0, "u[2]": 5.0}, ["m.y[1]", "m.y[2]", "m.y[3]"])
    assert run_cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "r.csv") == 0
    first = pd.read_csv(tmp_path / "r.csv").iloc[0]
    assert (first["m.y[1]"], first["m.y[2]"], first["m.y[3]"]) == (3.0, 5.0, 3.0)
