import pytest

from vehicle_model import params as vp


def test_load_cases_reproduce_table1():
    full = vp.load_case("full")
    # 87 and 71 passengers of 75 kg give exactly Table 1's full masses
    assert full.m_F == pytest.approx(22398.0, abs=1e-9)
    assert full.m_R == pytest.approx(17452.0, abs=1e-9)
    assert full.J_F == pytest.approx(190000.0) and full.J_R == pytest.approx(81000.0)
    mixed = vp.load_case("front_empty_trailer_full")
    assert mixed.m_F == pytest.approx(15873.0) and mixed.m_R == pytest.approx(17452.0)


def test_inertia_interpolated_with_passengers():
    half = vp.with_passengers(0, 35)
    frac = 35 / 71
    assert half.J_R == pytest.approx(57000 + frac * 24000, rel=1e-12)


@pytest.mark.parametrize("changes, word", [
    ({"m_F": -1.0}, "m_F"), ({"a_R": 5.0}, "a_R"), ({"C3": 0.0}, "C3")])
def test_invalid_values_name_the_parameter(changes, word):
    with pytest.raises(ValueError, match=word):
        vp.VehicleParams(**changes)


def test_derived_overrides():
    p = vp.load_case("empty")
    q = vp.with_b_R_fraction(p, 0.06)
    assert q.l_R == p.l_R and q.b_R == pytest.approx(0.06 * p.l_R, rel=1e-12)
    r = vp.with_l_R(p, 4.5)
    assert r.l_R == 4.5 and r.b_R == 0
    s = vp.scale_inertia(p, 1.1, "trailer")
    assert s.m_R == pytest.approx(1.1 * p.m_R) and s.m_F == p.m_F


def test_unknown_names_and_speed():
    with pytest.raises(ValueError, match="valid"):
        vp.load_case("overloaded")
    with pytest.raises(ValueError, match="mass_kg"):
        vp.load_case("empty").replace(mass_kg=1)
    with pytest.raises(ValueError, match="speed_mps"):
        vp.validate_speed(0.0)
