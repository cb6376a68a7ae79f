"""A value given twice, or one the model cannot hold, is refused before anything runs (issue
33, item 11): exit 2, the message names both places or the range, nothing written."""
import json

import pytest

from ..util import cli


def _run(fmu_dir, out, *extra):
    return cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint",
               fmu_dir / "joint_A.fmu", "--out", out, "--stop-time", "1", *extra)


def test_speed_as_option_and_as_param_is_a_conflict(fmu_dir, tmp_path):
    r = _run(fmu_dir, tmp_path / "t.csv", "--param", "vehicle.speed0_mps=40 km/h",
             "--speed-kmh", "60")
    assert r.returncode == 2 and "both set vehicle.speed0_mps" in r.stderr, r.stderr
    assert not (tmp_path / "t.csv").exists()


def test_speed_as_param_alone_is_the_run_speed_everywhere(fmu_dir, tmp_path):
    r = _run(fmu_dir, tmp_path / "t.csv", "--param", "vehicle.speed0_mps=36 km/h",
             "--param", "vehicle.load_case=full")
    assert r.returncode == 0, r.stderr
    side = json.loads((tmp_path / "t.json").read_text())
    start = side["configuration"]["components"]["vehicle"]["start"]
    assert start["speed0_mps"] == 10.0 and start["load_case"] == "full"   # 36/3.6 exact


def test_a_load_case_in_the_wrong_case_names_the_right_one(fmu_dir, tmp_path):
    r = _run(fmu_dir, tmp_path / "t.csv", "--load", "Full")
    assert r.returncode == 2 and "did you mean 'full'?" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_an_oil_temperature_in_kelvin_is_refused_with_the_fix(fmu_dir, tmp_path):
    r = _run(fmu_dir, tmp_path / "t.csv", "--param", "joint.temperature_c=353")
    assert r.returncode == 2, r.stderr
    assert "outside the FMU's range [-40, 150] degC" in r.stderr and "'353 K'" in r.stderr
    assert not (tmp_path / "t.csv").exists()


def test_mu_without_the_magic_tyre_is_refused(fmu_dir, tmp_path):
    r = cli("postcritical", "--joint", fmu_dir / "joint_A.fmu", "--vehicle",
            fmu_dir / "vehicle.fmu", "--mu", "8", "--out", tmp_path / "pc")
    assert r.returncode == 2 and "--tyre magic" in r.stderr, r.stderr
    assert not (tmp_path / "pc").exists()


def test_a_reader_that_closes_the_pipe_early_is_no_failure(fmu_dir):
    """`buscosim inspect vehicle.fmu | head -1`: exit 0, no traceback (issue 33, item 12)."""
    import fcntl
    import os
    import subprocess
    import sys
    read_end, write_end = os.pipe()
    # the smallest pipe (one page) the 15 kB report cannot fit: the command is still
    # writing when the reader goes away
    fcntl.fcntl(write_end, 1031, 4096)           # F_SETPIPE_SZ (Linux)
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "inspect", "--json",
                             str(fmu_dir / "vehicle.fmu")], stdout=write_end,
                            stderr=subprocess.PIPE)
    os.close(write_end)
    os.read(read_end, 1)              # the reader takes one byte, then goes away
    os.close(read_end)
    err = proc.stderr.read().decode()
    assert proc.wait() == 0, err
    assert "Traceback" not in err and "error" not in err


def test_a_scripts_options_of_the_wrong_kind_are_named_all_at_once():
    """`cosim.run_bus(speed_mps="50")` was a TypeError from deep in the run ("must be real
    number, not str"); every such option is now one ConfigError that names it and its unit,
    before anything is loaded (no FMU is needed to say it)."""
    import cosim
    from cosim.master import ConfigError
    with pytest.raises(ConfigError) as err:
        cosim.run_bus(speed_mps="50", stop_s=None, decimation=2.5, gust_n=True, load="Full")
    text = str(err.value)
    for said in ("speed_mps = '50': give a number (SI units: m/s)",
                 "stop_s = None: give a number", "decimation = 2.5: give a whole number",
                 "gust_n = True: give a number (SI units: N)", "did you mean 'full'?"):
        assert said in text, text
    with pytest.raises(ConfigError, match="step_s = 'fast': give the step in seconds"):
        cosim.run_bus(step_s="fast")
    with pytest.raises(ConfigError, match="step_tolerance = 0.005 without a step check"):
        cosim.run_bus(step_tolerance=0.005)         # it would be ignored: said instead
