import math

import numpy as np
import pytest

from joint_model import components as comp

RHO = 844.0


def test_smoothstep_is_c1_and_clamped():
    assert comp.smoothstep(-1) == 0 and comp.smoothstep(2) == 1
    h = 1e-7
    for x in (0.0, 1.0):      # slope vanishes at both ends
        assert (comp.smoothstep(x + h) - comp.smoothstep(x - h)) / (2 * h) == pytest.approx(0, abs=1e-6)
    assert comp.smoothstep(0.5) == 0.5


def test_orifice_odd_continuous_and_laminar_at_zero():
    dps = np.linspace(-1e5, 1e5, 2001)
    q = np.array([comp.orifice_flow(d, 40e-6, RHO) for d in dps])
    np.testing.assert_allclose(q, -q[::-1], rtol=0, atol=1e-18)      # odd
    assert comp.orifice_flow(0.0, 40e-6, RHO) == 0.0
    # linear (laminar) near 0: Q/Δp tends to C_d A sqrt(2/ρ)/sqrt(p_t), the steepest slope
    slope0 = 0.7 * 40e-6 * math.sqrt(2 / RHO) / math.sqrt(0.5e5)
    assert comp.orifice_flow(1.0, 40e-6, RHO) == pytest.approx(slope0, rel=1e-6)
    # continuous: no increment on the 100 Pa grid exceeds the steepest slope times the spacing
    assert np.max(np.abs(np.diff(q))) <= 1.001 * slope0 * (dps[1] - dps[0])
    # turbulent far from 0: Q ~ sqrt(Δp)
    q1, q4 = comp.orifice_flow(1e7, 40e-6, RHO), comp.orifice_flow(4e7, 40e-6, RHO)
    assert q4 / q1 == pytest.approx(2.0, rel=1e-3)


def test_relief_valve_bounds_pressure_difference():
    # a closed 1 L volume charged by a constant 1 L/min flow, relieved to 0 through the valve
    crack, full, area = 120e5, 130e5, 40e-6
    p, vol, beta, q_in, dt = 0.0, 1e-3, 1e9, 1e-3 / 60, 1e-4
    for _ in range(200_000):
        p += beta / vol * (q_in - comp.relief_flow(p, crack, full, area, RHO)) * dt
    assert crack < p < full
    assert comp.relief_flow(crack * 0.99, crack, full, area, RHO) == 0.0
    # two-way valve is odd, one-way valve blocks the reverse direction
    assert comp.relief_flow(-125e5, crack, full, area, RHO) == -comp.relief_flow(125e5, crack, full, area, RHO)
    assert comp.relief_flow(-125e5, crack, full, area, RHO, two_way=False) == 0.0


def test_check_valve_is_one_way():
    assert comp.check_flow(-5e5, 1e5, 1.5e5, 50e-6, RHO) == 0.0
    assert comp.check_flow(0.9e5, 1e5, 1.5e5, 50e-6, RHO) == 0.0
    assert comp.check_flow(2e5, 1e5, 1.5e5, 50e-6, RHO) > 0.0


def test_shuttle_feeds_only_the_low_line():
    qx, qy = comp.shuttle_flows(p_z=20e5, p_x=10e5, p_y=30e5, conductance=1e-8)
    assert qx > 0 and qy == 0
    assert comp.shuttle_flows(20e5, 20e5, 20e5, 1e-8) == (0.0, 0.0)


def test_accumulator_follows_polytropic_law_and_stops():
    v_pre, p_pre, p_ch, n = 4e-3, 31e5, 61e5, 1.4
    v_gc = comp.charged_gas_volume(v_pre, p_pre, p_ch)
    assert v_gc == pytest.approx(v_pre * p_pre / p_ch)
    assert comp.accumulator_pressure(v_gc, v_pre, p_pre, p_ch, n) == pytest.approx(p_ch, rel=1e-12)
    for v in (0.5 * v_gc, 0.9 * v_gc, 1.2 * v_gc):
        p = comp.accumulator_pressure(v, v_pre, p_pre, p_ch, n)
        assert p * v ** n == pytest.approx(p_ch * v_gc ** n, rel=1e-12)
    # beyond the precharge volume (empty) the pressure falls steeply, below 5 % it rises steeply
    assert comp.accumulator_pressure(1.01 * v_pre, v_pre, p_pre, p_ch) < 0.5 * p_pre
    v_full = 0.04 * v_pre
    excess = comp.accumulator_pressure(v_full, v_pre, p_pre, p_ch) - p_ch * (v_gc / v_full) ** n
    assert excess == pytest.approx(1e12 * 0.01 * v_pre, rel=1e-9)


def test_fluid_properties_match_spec_reference():
    t = 313.15
    assert comp.oil_density(t) == pytest.approx(844, rel=1e-3)
    assert comp.oil_kinematic_viscosity(t) * 1e6 == pytest.approx(41.3, rel=2e-3)
    # REF beta_e [Pa] at 1, 5, 20, 30, 60 bar g (../shared/specs/joint.md §3, 3 significant digits)
    ref = {1: 1.64e8, 5: 6.03e8, 20: 8.82e8, 30: 9.07e8, 60: 9.36e8}
    frac = 0.4e-3 / 2.1745e-3
    for bar, beta in ref.items():
        got = comp.effective_bulk_modulus(comp.P_ATM_PA + bar * 1e5, t, frac)
        assert got == pytest.approx(beta, rel=5e-3)


def test_end_stop_pushes_only_and_limits_damping():
    stop = math.radians(53)
    assert comp.end_stop_torque(0.5, 1.0, stop, 2e6, 2e4) == (0.0, 0.0)
    m, elastic = comp.end_stop_torque(stop + 0.01, -10.0, stop, 2e6, 2e4)
    assert elastic == pytest.approx(2e4) and m >= 0     # never pulls
    m_neg, _ = comp.end_stop_torque(-(stop + 0.01), 0.0, stop, 2e6, 2e4)
    assert m_neg == pytest.approx(-2e4)


# Magnitudes against values computed by hand from ../shared/specs/joint.md §4 (rho = RHO,
# C_d = 0.7, p_t = 0.5 bar). Round-off only: rel 1e-12.
def _orifice_by_hand(dp, area):
    return 0.7 * area * (2.0 / RHO) ** 0.5 * dp / (dp ** 2 + (0.5e5) ** 2) ** 0.25


def test_check_valve_flow_magnitudes():
    # fully open beyond p_full: the plain orifice with the full area
    assert comp.check_flow(2e5, 1e5, 1.5e5, 50e-6, RHO) == \
        pytest.approx(_orifice_by_hand(2e5, 50e-6), rel=1e-12)
    # half way between crack and full: smoothstep(0.5) = 0.5 of the area
    assert comp.check_flow(1.25e5, 1e5, 1.5e5, 50e-6, RHO) == \
        pytest.approx(_orifice_by_hand(1.25e5, 25e-6), rel=1e-12)
    # a quarter of the way: S(0.25) = 3/16 - 2/64 = 0.15625
    assert comp.check_flow(1.125e5, 1e5, 1.5e5, 50e-6, RHO) == \
        pytest.approx(_orifice_by_hand(1.125e5, 0.15625 * 50e-6), rel=1e-12)


def test_relief_valve_flow_magnitudes():
    crack, full, area = 120e5, 130e5, 40e-6
    assert comp.relief_flow(125e5, crack, full, area, RHO) == \
        pytest.approx(_orifice_by_hand(125e5, 0.5 * area), rel=1e-12)
    assert comp.relief_flow(140e5, crack, full, area, RHO) == \
        pytest.approx(_orifice_by_hand(140e5, area), rel=1e-12)
    # the laminar region: at |dp| << p_t the orifice is linear, Q = C_d A sqrt(2/rho) dp / sqrt(p_t)
    q = comp.orifice_flow(10.0, area, RHO)
    assert q == pytest.approx(0.7 * area * (2 / RHO) ** 0.5 * 10.0 / (0.5e5) ** 0.5, rel=1e-6)


def test_shuttle_flow_magnitudes():
    # p_y - p_x = 20 bar >> p_full: X fully connected, G (p_z - p_x); Y closed
    qx, qy = comp.shuttle_flows(p_z=20e5, p_x=10e5, p_y=30e5, conductance=1e-8)
    assert qx == pytest.approx(1e-8 * 10e5, rel=1e-12) and qy == 0.0
    # p_y - p_x = 2.5 bar: half way between p_ov = 2 and p_full = 3 bar -> w = 0.5
    qx, qy = comp.shuttle_flows(p_z=20e5, p_x=10e5, p_y=12.5e5, conductance=1e-8)
    assert qx == pytest.approx(0.5 * 1e-8 * 10e5, rel=1e-12) and qy == 0.0
    # mirrored: X high, Y low, Z below Y: flow out of Y into Z is negative
    qx, qy = comp.shuttle_flows(p_z=5e5, p_x=30e5, p_y=10e5, conductance=1e-8)
    assert qx == 0.0 and qy == pytest.approx(1e-8 * (5e5 - 10e5), rel=1e-12)
