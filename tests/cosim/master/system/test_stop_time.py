"""The stop time as a careful master handles it (issue 32, items 1 and "the last step"):
not told to the FMUs unless asked (per experiment, per component, --tell-stop-time), and
the step that ends the run ends on the stop time bit for bit, in both stepping loops."""
import json

import pandas as pd
import pytest

from ...util import build_c_fmu, cli


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return build_c_fmu(tmp_path_factory.mktemp("stop"), "stop_time_fmu")


def _system(tmp_path, fmu, experiment="", component="", name="s.toml"):
    path = tmp_path / name
    # 0.0002 + 0.0001 > 0.0003 in binary floating point: the classic last step
    path.write_text(f'[experiment]\nstop_s = 0.0003\nstep_s = 0.0001\nisolate = "never"\n'
                    f'{experiment}\n[components.a]\nfmu = "{fmu}"\n{component}\n')
    return path


def _run(path, tmp_path, *extra, out="o.csv"):
    r = cli("run", "--system", path, "--out", tmp_path / out, "--quiet", *extra)
    return r, (pd.read_csv(tmp_path / out) if (tmp_path / out).exists() else None)


@pytest.mark.parametrize("engine", ["core", "python"])
def test_not_told_the_fmu_steps_as_asked_and_the_last_step_ends_on_the_stop_time(
        fmu, tmp_path, engine):
    r, d = _run(_system(tmp_path, fmu), tmp_path, "--engine", engine)
    assert r.returncode == 0, r.stderr
    # x = t + h as the FMU computes it: the last step ends at 0.0003 exactly, and the
    # trace's last time is the stop time as written, not t0 + 3 h = 0.00030000000000000003
    assert d["a.x"].iloc[-1] == 0.0003 and d["time_s"].iloc[-1] == 0.0003
    assert (tmp_path / "o.csv").read_text().splitlines()[-1].startswith("0.0003,")
    assert list(d["a.steps"]) == [0, 1, 2, 3]
    side = json.loads((tmp_path / "o.json").read_text())
    assert side["configuration"]["experiment"]["stop_time_defined"] is False


@pytest.mark.parametrize("how", ["experiment", "component", "option"])
def test_told_a_strict_fmu_runs_to_the_end_and_the_option_or_file_says_so(fmu, tmp_path, how):
    """Told the stop time, this FMU refuses any t + h > stopTime (as libcosim's crane
    controller does): with the last step ended on the stop time it completes; its output
    then shows the symptom some tools' FMUs have (x frozen at the stop time at once)."""
    path = _system(tmp_path, fmu, "stop_time_defined = true" if how == "experiment" else "",
                   "stop_time_defined = true" if how == "component" else "")
    r, d = _run(path, tmp_path, *(["--tell-stop-time", "yes"] if how == "option" else []))
    assert r.returncode == 0, r.stderr
    assert "Exceeded model finish time" not in r.stderr
    assert list(d["a.steps"]) == [0, 1, 2, 3]
    assert list(d["a.x"]) == [0.0, 0.0003, 0.0003, 0.0003]       # integrated to the stop
    # the symptom is named with the way out (issue 32, item 1); steps moves on: not named
    assert "warning: a (stop_time_fmu.fmu): x jumped in the first step and then kept its " \
        "value" in r.stderr and "--tell-stop-time no" in r.stderr and "steps jumped" not in r.stderr
    # a warning, not a note (issue 43: every output after step 1 is wrong, status ok)
    assert "note: a (stop_time_fmu.fmu): x jumped" not in r.stderr


def test_the_option_no_overrides_the_experiment_and_bad_values_are_named(fmu, tmp_path):
    path = _system(tmp_path, fmu, "stop_time_defined = true")
    r, d = _run(path, tmp_path, "--tell-stop-time", "no")
    assert r.returncode == 0, r.stderr
    assert list(d["a.x"]) == pytest.approx([0.0, 0.0001, 0.0002, 0.0003], rel=1e-15)
    bad = _system(tmp_path, fmu, 'stop_time_defined = "yes"', "stop_time_defined = 1",
                  name="bad.toml")
    r, _ = _run(bad, tmp_path, out="bad.csv")
    assert r.returncode == 2
    assert "experiment.stop_time_defined = 'yes': true or false" in r.stderr
    assert "components.a.stop_time_defined: true or false" in r.stderr


def test_the_default_bus_run_tells_no_fmu_the_stop_time(fmu_dir, tmp_path):
    """Neither Experiment() nor the default bus run tells the stop time (issue 46: a default
    of True went unnoticed, the stop-time tests read system files with their own default)."""
    from cosim.bus.system import RunOptions, default_system
    from cosim.master.system.spec import Experiment
    assert Experiment().stop_time_defined is False
    spec, _ = default_system(RunOptions(joint_fmu=str(fmu_dir / "joint_A.fmu"),
                                        vehicle_fmu=str(fmu_dir / "vehicle.fmu")))
    assert not any(spec.tells_stop_time(name) for name in spec.components)
    r = cli("run", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", fmu_dir / "joint_A.fmu",
            "--stop-time", "1", "--out", tmp_path / "b.csv", "--quiet")
    assert r.returncode == 0, r.stderr
    side = json.loads((tmp_path / "b.json").read_text())
    assert side["configuration"]["experiment"]["stop_time_defined"] is False
    assert all("stop_time_defined" not in c for c in side["configuration"]["components"].values())
