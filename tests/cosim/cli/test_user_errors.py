"""User mistakes are CosimError subclasses: exit 2 with the message, never 'internal error'."""
import pytest

from cosim.cli import main


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "internal error" not in err and "Traceback" not in err, err
    return err


def test_bad_design_file_exits_2_listing_every_problem(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\ncolour = "red"\n')
    assert main(["build", "--out", str(tmp_path / "fmus"), "--design", str(bad)]) == 2
    err = _err(capsys)
    assert "bad.toml" in err and "'colour'" in err and "missing key 'charge_pressure_bar'" in err
    assert not (tmp_path / "fmus" / "joint_x.fmu").exists()


def test_unknown_design_name_exits_2(tmp_path, capsys):
    assert main(["build", "--out", str(tmp_path), "--design", "Z"]) == 2
    assert "shipped: A, B, Bhi, C, D" in _err(capsys)


@pytest.mark.parametrize("v_max", ["0", "-5", "0.5"])
def test_critical_speed_with_a_speed_range_that_is_empty_exits_2(v_max, capsys):
    assert main(["critical-speed", "--v-max", v_max]) == 2
    assert "--v-max" in _err(capsys)


def test_bad_quantities_and_assignments_exit_2(capsys):
    assert main(["critical-speed", "--c3", "152 kN"]) == 2     # a force is not a stiffness
    assert "does not convert" in _err(capsys)
    assert main(["compare", "x.fmu", "--param", "nodot=3"]) == 2
    assert "INSTANCE.NAME=VALUE" in _err(capsys)
    assert main(["compare", "x.fmu", "--loads", "heavy", "--param", "x.c=1"]) == 2
    assert "x.fmu" in _err(capsys)
