"""Units the FMI way (FMI 2.0.2 §2.2.2, FMI 3.0 §2.4.3): Modelica unit expressions, BaseUnit
definitions, factor and offset; our command-line spellings stay accepted."""
import math
import zipfile

import pytest

from cosim.master.system.assignments import Assignment, convert
from cosim.master.errors import ConfigError, FmuFileError
from cosim.master.model.info import Variable, load_model_info
from cosim.master.model.units import UnitDef, conversion, parse_quantity, parse_unit

from ...util import DATA, build_c_fmu, cli

#: (unit, SI factor, exponents of kg m s A K mol cd rad): the issue's list and ours
TABLE = [("N.m", 1.0, (1, 2, -2, 0, 0, 0, 0, 0)), ("N*m", 1.0, (1, 2, -2, 0, 0, 0, 0, 0)),
         ("m/s2", 1.0, (0, 1, -2, 0, 0, 0, 0, 0)), ("m/s^2", 1.0, (0, 1, -2, 0, 0, 0, 0, 0)),
         ("kg.m2", 1.0, (1, 2, 0, 0, 0, 0, 0, 0)), ("1/s", 1.0, (0, 0, -1, 0, 0, 0, 0, 0)),
         ("rad/s", 1.0, (0, 0, -1, 0, 0, 0, 0, 1)), ("N.m/rad", 1.0, (1, 2, -2, 0, 0, 0, 0, -1)),
         ("K", 1.0, (0, 0, 0, 0, 1, 0, 0, 0)), ("bar", 1e5, (1, -1, -2, 0, 0, 0, 0, 0)),
         ("%", 0.01, (0,) * 8), ("rpm", 2 * math.pi / 60, (0, 0, -1, 0, 0, 0, 0, 1)),
         ("l/min", 1e-3 / 60, (0, 3, -1, 0, 0, 0, 0, 0)), ("kg/(m.s2)", 1.0, (1, -1, -2, 0, 0, 0, 0, 0)),
         ("N m/deg", 180 / math.pi, (1, 2, -2, 0, 0, 0, 0, -1)), ("kN/rad", 1e3, (1, 1, -2, 0, 0, 0, 0, -1)),
         ("km/h", 1 / 3.6, (0, 1, -1, 0, 0, 0, 0, 0)), ("m3/(s.Pa)", 1.0, (-1, 4, 1, 0, 0, 0, 0, 0)),
         ("mm2", 1e-6, (0, 2, 0, 0, 0, 0, 0, 0)), ("MPa", 1e6, (1, -1, -2, 0, 0, 0, 0, 0))]


@pytest.mark.parametrize("unit, factor, exps", TABLE)
def test_modelica_unit_expressions(unit, factor, exps):
    u = parse_unit(unit)
    assert u.exps == exps and u.offset == 0.0
    assert u.factor == pytest.approx(factor, rel=1e-15)     # at most two roundings


def test_affine_units_and_conversions():
    """degC: value_K = value + 273.15; degC <-> K both ways; deg <-> rad; bar <-> Pa."""
    assert parse_unit("degC") == UnitDef(1.0, 273.15, (0, 0, 0, 0, 1, 0, 0, 0))
    assert conversion(parse_unit("degC"), parse_unit("K")) == (1.0, 273.15)
    assert conversion(parse_unit("K"), parse_unit("degC")) == (1.0, -273.15)
    assert parse_quantity("80 degC", "K") == pytest.approx(353.15, abs=1e-12)
    assert parse_quantity("353.15 K", "degC") == pytest.approx(80.0, abs=1e-12)
    assert parse_quantity("90 deg", "rad") == pytest.approx(math.pi / 2, rel=1e-15)
    assert parse_quantity("2 bar", "Pa") == 2e5
    assert conversion(parse_unit("N.m"), parse_unit("K")) is None
    with pytest.raises(ConfigError, match="does not convert"):
        parse_quantity("3 N.m", "N.m/rad")
    with pytest.raises(ConfigError, match="unknown unit 'furlong'"):
        parse_quantity("3 furlong", "m")


def test_a_parameter_is_converted_into_the_unit_the_fmu_defines():
    """The FMU's own BaseUnit decides: a parameter in K given in degC, one in a unit of the
    FMU's own making (``psi`` defined as 6894.757 Pa) given in bar."""
    kelvin = Variable("T", 0, "Real", "parameter", "fixed", unit="K",
                      unit_def=UnitDef(1.0, 0.0, (0, 0, 0, 0, 1, 0, 0, 0)))
    assert convert(Assignment("j", "T", "80 degC"), kelvin) == pytest.approx(353.15, abs=1e-12)
    psi = Variable("p", 1, "Real", "parameter", "fixed", unit="psi",
                   unit_def=UnitDef(6894.757, 0.0, (1, -1, -2, 0, 0, 0, 0, 0)))
    assert convert(Assignment("j", "p", "1 bar"), psi) == pytest.approx(1e5 / 6894.757, rel=1e-15)
    with pytest.raises(ConfigError, match="does not convert"):
        convert(Assignment("j", "p", "1 N.m"), psi)


def test_the_fmus_unit_definitions_are_read(tmp_path):
    info = load_model_info(build_c_fmu(tmp_path, "modelica_joint"))
    v = info.variables
    assert v["torque_nm"].unit == "N.m" and v["torque_nm"].unit_def.exps == (1, 2, -2, 0, 0, 0, 0, 0)
    assert v["oil_temperature"].unit_def.offset == 273.15
    assert v["theta_rad"].display_unit == "deg"


def _damaged_md(tmp_path):
    """The Reference FMU Dahlquist with one byte of its compressed modelDescription flipped."""
    src = DATA / "reference_fmus" / "fmi2" / "Dahlquist.fmu"
    data = bytearray(src.read_bytes())
    info = zipfile.ZipFile(src).getinfo("modelDescription.xml")
    data[info.header_offset + 30 + len(info.filename) + len(info.extra) + 10] ^= 0xFF
    (tmp_path / "bad.fmu").write_bytes(bytes(data))
    return tmp_path / "bad.fmu"


def test_a_damaged_archive_is_an_fmu_error_in_every_command(tmp_path):
    bad = _damaged_md(tmp_path)
    with pytest.raises(FmuFileError, match="entry 'modelDescription.xml' is damaged"):
        load_model_info(bad)
    for argv in (("inspect", bad), ("linearize", "--joint", bad, "--json", tmp_path / "l.json"),
                 ("compare", bad, "--out", tmp_path / "cmp")):
        r = cli(*argv, "--quiet")
        assert r.returncode == 2, (argv, r.stderr)
        text = r.stdout + r.stderr
        assert "bad.fmu" in text and "modelDescription.xml' is damaged" in text, text
        assert "Traceback" not in text
