import math

import pytest

from joint_model import DesignError, load_design, shipped_designs
from joint_model.design import design_from_dict
from joint_model.geometry import Geometry, kinematics

# ../shared/specs/joint.md §2 table: θ [deg] -> l_L, l_R, h_L, h_R, D_X, D_Y (4 significant digits)
TABLE = {0: (0.9500, 0.9500, 0.3000, -0.3000, 1.932e-3, -1.932e-3),
         20: (1.0528, 0.8476, 0.2836, -0.2797, 1.816e-3, -1.811e-3),
         40: (1.1450, 0.7604, 0.2412, -0.2110, 1.475e-3, -1.437e-3),
         53: (1.1956, 0.7204, 0.2036, -0.1383, 1.142e-3, -1.060e-3)}


@pytest.mark.parametrize("deg", sorted(TABLE))
def test_kinematics_reference_table(deg):
    k = kinematics(Geometry(), math.radians(deg))
    got = (k.l_l, k.l_r, k.h_l, k.h_r, k.d_x, k.d_y)
    for g, ref in zip(got, TABLE[deg]):
        assert g == pytest.approx(ref, rel=1.5e-3, abs=1e-4)   # table rounding


def test_lever_arm_is_derivative_of_length():
    g, th, h = Geometry(), 0.4, 1e-6
    k = kinematics(g, th)
    dl = (kinematics(g, th + h).l_l - kinematics(g, th - h).l_l) / (2 * h)
    assert k.h_l == pytest.approx(dl, rel=1e-7)
    dv = (kinematics(g, th + h).v_x - kinematics(g, th - h).v_x) / (2 * h)
    assert k.d_x == pytest.approx(dv, rel=1e-7)


def test_shipped_designs_load():
    assert {"A", "B", "Bhi", "C", "D"} <= set(shipped_designs())
    for name in shipped_designs():
        assert load_design(name).name == name


def _base():
    import tomllib
    from joint_model.design import DESIGN_DIR
    return tomllib.loads((DESIGN_DIR / "A.toml").read_text())


@pytest.mark.parametrize("mutate, words", [
    (lambda d: d.update(charge_presure_bar=20), ["unknown key", "charge_presure_bar"]),
    (lambda d: d.setdefault("geometry", {}).update(bore_m=-0.07), ["bore_m", "allowed range"]),
    (lambda d: d["relief"][0].update(crack_bar=10.0), ["relief[0].crack_bar", "charge_pressure_bar"]),
    (lambda d: d.pop("charge_pressure_bar"), ["missing key", "charge_pressure_bar"]),
    (lambda d: d["laminar"][1].update(b="W"), ["unknown node", "'W'"]),
])
def test_bad_design_files_name_file_and_key(tmp_path, mutate, words):
    data = _base()
    mutate(data)
    with pytest.raises(DesignError) as exc:
        design_from_dict(data, "bad.toml")
    assert "bad.toml" in str(exc.value)
    for w in words:
        assert w in str(exc.value)


def test_bad_toml_and_missing_file(tmp_path):
    bad = tmp_path / "x.toml"
    bad.write_text("name = 'X'\ncharge_pressure_bar = \n")
    with pytest.raises(DesignError, match="x.toml.*not valid TOML"):
        load_design(bad)
    with pytest.raises(DesignError, match="unknown design 'Z'"):
        load_design("Z")
    latin = tmp_path / "latin1.toml"
    latin.write_bytes("name = 'Ölventil'\n".encode("latin-1"))
    with pytest.raises(DesignError, match=r"latin1.toml: not UTF-8 text \(byte 8"):
        load_design(latin)


def test_all_problems_reported_at_once():
    data = _base()
    data["typo"] = 1
    data["temperature_c"] = 500
    with pytest.raises(DesignError) as exc:
        design_from_dict(data, "two.toml")
    assert "typo" in str(exc.value) and "temperature_c" in str(exc.value)


@pytest.mark.parametrize("name", shipped_designs())
def test_a_design_written_back_as_toml_reads_as_the_same_design(name):
    import tomllib

    from joint_model.design import design_to_toml, design_with
    d = load_design(name)
    data = tomllib.loads(open(d.source, encoding="utf-8").read())
    assert design_from_dict(tomllib.loads(design_to_toml(data)), d.source) == d
    changed = design_with(data, {("laminar", 0, "angle_gain_max"): 2.5,
                                 ("friction", "preload_n"): 99.0})
    back = design_from_dict(tomllib.loads(design_to_toml(changed)))
    assert back.laminar[0]["angle_gain_max"] == 2.5 and back.friction["preload_n"] == 99.0
    assert data == tomllib.loads(open(d.source, encoding="utf-8").read())   # a copy changed
