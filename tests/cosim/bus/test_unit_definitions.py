"""The BaseUnits our FMUs declare, and values converted through them both ways (issue 36).

Every importing tool reads our FMUs' ``UnitDefinitions``: a factor or offset written the
wrong way round makes "19 bar" 1.9e11 Pa there and here. Hand values: 1 bar = 1e5 Pa,
1 deg = pi/180 rad, 1 l = 1e-3 m3, 1 mm2 = 1e-6 m2, degC = K - 273.15. Comparisons are
to 1e-12 relative: each conversion is one multiplication and one addition in doubles.
"""
import math
import xml.etree.ElementTree as ET
import zipfile

import pytest

from cosim.master import Assignment, convert, load_model_info
from cosim.master.model.units import unit_conversion

#: unit: (factor, offset, exponents) of its BaseUnit, by hand
HAND = {"bar": (1e5, 0.0, {"kg": 1, "m": -1, "s": -2}),
        "deg": (math.pi / 180, 0.0, {"rad": 1}),
        "l": (1e-3, 0.0, {"m": 3}),
        "mm2": (1e-6, 0.0, {"m": 2}),
        "degC": (1.0, 273.15, {"K": 1}),
        "N.m": (1.0, 0.0, {"kg": 1, "m": 2, "s": -2}),
        "Pa": (1.0, 0.0, {"kg": 1, "m": -1, "s": -2})}
REL = 1e-12


def _declared(fmu) -> dict:
    root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    out = {}
    for unit in root.iter("Unit"):
        base = unit.find("BaseUnit").attrib
        out[unit.get("name")] = (float(base.get("factor", 1.0)), float(base.get("offset", 0.0)),
                                 {k: int(v) for k, v in base.items()
                                  if k not in ("factor", "offset")})
    return out


@pytest.mark.parametrize("fmu", ["joint_A.fmu", "vehicle.fmu"])
def test_the_base_units_our_fmus_declare_are_the_hand_values(fmu_dir, fmu):
    declared = _declared(fmu_dir / fmu)
    checked = [u for u in HAND if u in declared]
    assert checked, f"{fmu} declares none of {sorted(HAND)}"
    for unit in checked:
        factor, offset, exps = declared[unit]
        want = HAND[unit]
        assert factor == pytest.approx(want[0], rel=REL), unit
        assert offset == pytest.approx(want[1], rel=REL), unit
        assert exps == want[2], unit


def test_the_joint_declares_bar_deg_l_mm2_and_degC(fmu_dir):
    assert {"bar", "deg", "l", "mm2", "degC"} <= set(_declared(fmu_dir / "joint_A.fmu"))


#: (parameter of joint_A, as given, the value in the parameter's own unit by hand)
GIVEN = [("charge_pressure_bar", "19 bar", 19.0),               # its own unit: unchanged
         ("charge_pressure_bar", "1.9 MPa", 19.0),              # factor 1e6 -> 1e5
         ("charge_pressure_bar", "1.9e6 Pa", 19.0),
         ("fluid_hose_bulk_modulus_pa", "19 bar", 1.9e6),        # the other way
         ("temperature_c", "300 K", 300.0 - 273.15),             # offset, K -> degC
         ("temperature_c", "80 degC", 80.0),
         ("laminar1_angle_gain_to_deg", "0.5 rad", 0.5 * 180 / math.pi),   # rad -> deg
         ("accumulator_Z_precharge_volume_l", "2e-3 m3", 2.0),   # m3 -> l
         ("relief1_area_mm2", "3e-6 m2", 3.0)]                   # m2 -> mm2


@pytest.mark.parametrize("name, text, want", GIVEN, ids=[f"{n}={t}" for n, t, _ in GIVEN])
def test_a_parameter_given_in_another_unit_is_converted_through_the_fmus_base_unit(
        fmu_dir, name, text, want):
    var = load_model_info(fmu_dir / "joint_A.fmu").variables[name]
    assert var.unit_def is not None, f"{name}: no BaseUnit read"
    assert convert(Assignment("joint", name, text), var) == pytest.approx(want, rel=REL)


@pytest.mark.parametrize("text, scale, offset", [
    ("bar->Pa", 1e5, 0.0), ("Pa->bar", 1e-5, 0.0), ("degC->K", 1.0, 273.15),
    ("K->degC", 1.0, -273.15), ("deg->rad", math.pi / 180, 0.0), ("rad->deg", 180 / math.pi, 0.0),
    ("kN.m->N.m", 1e3, 0.0), ("N.m->kN.m", 1e-3, 0.0)])
def test_a_connections_unit_conversion_both_ways(text, scale, offset):
    got = unit_conversion(text)
    assert got[0] == pytest.approx(scale, rel=REL)
    assert got[1] == pytest.approx(offset, rel=REL, abs=0.0)
