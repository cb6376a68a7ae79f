import math
import re

import pytest

from cosim.analysis.cases import apply_value, build_case, family
from cosim.master.errors import ConfigError
from cosim.master.model.units import parse_quantity, parse_range


def test_stiffness_units():
    assert parse_quantity("15000 N*m/deg", "N*m/rad") == pytest.approx(15000 * 180 / math.pi)
    assert parse_quantity("8.6e5", "N*m/rad") == 8.6e5
    assert parse_quantity("152 kN/rad", "N/rad") == pytest.approx(152e3)
    assert parse_quantity("36 km/h", "m/s") == pytest.approx(10.0)


@pytest.mark.parametrize("text, words", [("3 N*m", "does not convert to 'N*m/rad'"),
                                         ("12 furlongs", "unknown unit 'furlongs'"),
                                         ("abc", "cannot read 'abc' as a number")])
def test_bad_quantities(text, words):
    with pytest.raises(ConfigError, match="^stiffness_k: .*" + re.escape(words)):
        parse_quantity(text, "N*m/rad", "stiffness_k")


def test_relative_and_absolute_variations():
    base = build_case("empty", 0, 0)
    name, members = family(base, "C1=-20%,0%,200e3")
    assert name == "C1"
    assert [m.params.C1 for _, m in members] == pytest.approx([0.8 * 166e3, 166e3, 200e3])
    assert apply_value(base, "b_R_frac", "6%").params.b_R == pytest.approx(0.06 * 4.1)


def test_unknown_name_lists_valid():
    with pytest.raises(ConfigError, match="did you mean C1"):
        build_case("empty", 0, 0, ["C11=3"])


def test_ranges():
    assert parse_range("0:150:301", "km/h", "--v0") == (0.0, 150.0, 301)
    with pytest.raises(ConfigError):
        parse_range("10:5:3", "km/h", "--v0")
