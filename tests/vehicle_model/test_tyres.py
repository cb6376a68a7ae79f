"""The magic (saturating) tyre: exact small-slip slope, saturation at μ F_z, same Jacobian."""
import math

import numpy as np
import pytest

from vehicle_model import linear_model, load_case
from vehicle_model.params import GRAVITY_MPS2, VehicleParams
from vehicle_model.physics import magic_force_n

from .test_models import _jacobian


@pytest.mark.parametrize("load", ["empty", "full", "front_empty_trailer_full"])
def test_small_slip_slope_is_the_cornering_stiffness(load):
    p = load_case(load).replace(tyre="magic", mu=0.8)
    for c_i, fz in zip((p.C1, p.C2, p.C3), p.axle_loads_n()):
        h = 1e-7                       # central difference: error ~ h² F''' ~ 1e-14 relative
        slope = (magic_force_n(h, c_i, fz, p) - magic_force_n(-h, c_i, fz, p)) / (2 * h)
        assert slope == pytest.approx(c_i, rel=1e-9)


@pytest.mark.parametrize("shape_c, curvature_e", [(1.3, 0.0), (1.6, -0.5), (1.2, 0.5)])
def test_the_force_saturates_at_mu_times_the_axle_load(shape_c, curvature_e):
    p = load_case("full").replace(tyre="magic", mu=0.7, tyre_C=shape_c, tyre_E=curvature_e)
    for c_i, fz in zip((p.C1, p.C2, p.C3), p.axle_loads_n()):
        # the curve's own range (B α up to ±30), beyond the slips the bus reaches
        alphas = np.linspace(-30, 30, 60001) * shape_c * p.mu * fz / c_i
        forces = np.array([magic_force_n(a, c_i, fz, p) for a in alphas])
        # the peak is μ F_z (C > 1), reached on the grid to 1e-6; never exceeded (round-off)
        assert np.max(np.abs(forces)) == pytest.approx(p.mu * fz, rel=1e-6)
        assert np.max(np.abs(forces)) <= p.mu * fz * (1 + 1e-12)
        assert np.all(np.sign(forces) == np.sign(alphas))


def test_axle_loads_carry_the_weight_and_balance_the_moments():
    p = load_case("full").replace(a_R=3.8)          # b_R > 0: the pivot carries a load
    fz1, fz2, fz3 = p.axle_loads_n()
    g = GRAVITY_MPS2
    assert fz1 + fz2 + fz3 == pytest.approx((p.m_F + p.m_R) * g, rel=1e-12)
    pivot = p.m_R * g * p.b_R / p.l_R
    # moments of the front section about G_F (x forward, loads up): axle 1 at +a_F, axle 2
    # at −b_F, the pivot's downward load at −d
    assert fz1 * p.a_F - fz2 * p.b_F + pivot * p.d == pytest.approx(0, abs=1e-9 * fz1)


@pytest.mark.parametrize("load", ["empty", "full"])
def test_the_jacobian_at_straight_running_is_unchanged(load):
    lin, magic = load_case(load), load_case(load).replace(tyre="magic", mu=0.5)
    N = linear_model(lin, 15.0, 5e3, 3e4).state_matrix()
    # central differences: truncation ~ h² (with the tyres' cubic term), rounding ~ eps/h
    np.testing.assert_allclose(_jacobian(magic, 15.0, 5e3, 3e4), N, rtol=1e-6,
                               atol=1e-6 * np.abs(N).max())


def test_bad_tyre_parameters_are_named():
    with pytest.raises(ValueError, match="tyre = 'pacejka'"):
        VehicleParams(tyre="pacejka")
    with pytest.raises(ValueError, match="mu > 0"):
        VehicleParams(tyre="magic", mu=0.0)
