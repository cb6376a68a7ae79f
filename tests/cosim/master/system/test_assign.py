"""One assignment syntax INSTANCE.NAME=VALUE, values typed and converted for the variable."""
import math

import pytest

from cosim.master.system.assignments import (
    convert, name_problems, parse_assignment, typed_values, variable_unit)
from cosim.master.errors import ConfigError
from cosim.master.model.info import Variable

from ...mock import make_info


def _var(name, type_="Real", unit=""):
    return Variable(name, 1, type_, "parameter", "fixed", None, "", unit)


def test_instance_is_required_unless_a_default_is_given():
    a = parse_assignment("joint.c_nms_per_rad = 5e3")
    assert (a.instance, a.name, a.text) == ("joint", "c_nms_per_rad", "5e3")
    assert parse_assignment("c=1", default_instance="joint").ref == "joint.c"
    for text in ("c=1", "joint.c=", "=3", "joint.c"):
        with pytest.raises(ConfigError, match="INSTANCE.NAME=VALUE"):
            parse_assignment(text)
    with pytest.raises(ConfigError, match="no instance 'jiont'"):
        parse_assignment("jiont.c=1", instances=["vehicle", "joint"])


def test_values_convert_to_the_unit_of_the_variable():
    # exact unit factors: 15000 N m/deg = 15000 * 180/pi N m/rad (rel 1e-15, float rounding)
    k = convert(parse_assignment("j.k_nm_per_rad=15000 N*m/deg"), _var("k_nm_per_rad"))
    assert k == pytest.approx(15000 * 180 / math.pi, rel=1e-15)
    assert convert(parse_assignment("v.speed0_mps=36 km/h"), _var("speed0_mps")) == \
        pytest.approx(10.0, rel=1e-15)
    assert convert(parse_assignment("j.p=2 bar"), _var("p", unit="Pa")) == 2e5
    assert convert(parse_assignment("j.temperature_c=80 degC"), _var("temperature_c")) == 80.0
    assert convert(parse_assignment("j.temperature_c=353.15 K"), _var("temperature_c")) == \
        pytest.approx(80.0, abs=1e-12)
    assert convert(parse_assignment("v.load_case=full"), _var("load_case", "String")) == "full"
    assert convert(parse_assignment("v.held_speed=0"), _var("held_speed", "Integer")) == 0
    assert convert(parse_assignment("v.on=true"), _var("on", "Boolean")) is True
    assert variable_unit(_var("c_nms_per_rad")) == "N.m.s/rad"


@pytest.mark.parametrize("text, var, words", [
    ("j.temperature_c=abc", _var("temperature_c"), "j.temperature_c: cannot read 'abc'"),
    ("j.k_nm_per_rad=3 N", _var("k_nm_per_rad"), "does not convert"),
    ("v.held_speed=0.5", _var("held_speed", "Integer"), "not a whole number"),
    ("v.on=maybe", _var("on", "Boolean"), "not a Boolean"),
])
def test_bad_values_name_the_parameter(text, var, words):
    with pytest.raises(ConfigError, match=words.replace(".", r"\.")):
        convert(parse_assignment(text), var)


def test_typed_values_report_every_problem_at_once():
    info = make_info("j", inputs=("u",), outputs=("y",))
    with pytest.raises(ConfigError) as exc:
        typed_values({"j": info}, ["j.uu=1", "j.y=2", "k.u=3"])
    text = str(exc.value)
    assert "unknown parameter 'uu' (did you mean u?)" in text
    assert "y is a" in text and "cannot be set" in text and "no instance 'k'" in text
    assert typed_values({"j": info}, ["j.u=2.5"]) == {"j": {"u": 2.5}}
    assert name_problems(info, ["u"]) == []


def test_a_value_outside_the_declared_range_is_refused_with_the_likely_unit_slip():
    """FMI 2.0.2 §2.2.7: a value outside min/max is an error; a degC value that fits as
    kelvin (353) or a kelvin value meant as degC ("80 K") says what was meant."""
    from dataclasses import replace
    var = replace(_var("temperature_c", unit="degC"), minimum=-40.0, maximum=150.0)
    assert convert(parse_assignment("j.temperature_c=80"), var) == 80.0
    assert convert(parse_assignment("j.temperature_c=353.15 K"), var) == pytest.approx(80.0)
    with pytest.raises(ConfigError, match=r"353 degC is outside the FMU's range \[-40, 150\] "
                                          r"degC.*'353 K' \(= 79.85 degC\)"):
        convert(parse_assignment("j.temperature_c=353"), var)
    with pytest.raises(ConfigError, match=r"-193.15 degC .*did you mean '80 degC'"):
        convert(parse_assignment("j.temperature_c=80 K"), var)
    count = replace(_var("n", "Integer"), minimum=1.0, maximum=None)
    with pytest.raises(ConfigError, match=r"outside the FMU's range \[1, inf\]"):
        convert(parse_assignment("j.n=0"), count)


def test_a_temperature_below_absolute_zero_is_refused_for_any_fmu():
    """Without a declared range (a supplier's FMU), -300 degC is still no temperature."""
    with pytest.raises(ConfigError, match="below absolute zero"):
        convert(parse_assignment("j.temperature_c=-300"), _var("temperature_c", unit="degC"))
