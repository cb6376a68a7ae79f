"""Hydraulic joint physics: conservation, energy balance, step-size robustness, state, errors."""
import math
import random

import numpy as np
import pytest

from joint_model import HydraulicJoint, LinearJoint, Settings, shipped_designs
from joint_model.geometry import kinematics

DESIGNS = shipped_designs()


@pytest.mark.parametrize("name", DESIGNS)
def test_network_conserves_oil(name):
    """Σ of all branch flows into the nodes is zero: no oil is made or lost by the valves."""
    j = HydraulicJoint(name)
    c = j.circuit
    rng = random.Random(3)
    from joint_model import components as comp
    for _ in range(50):
        x = c.trim_state(10.0)
        x[0] *= rng.uniform(0.3, 8.0)
        x[1] *= rng.uniform(0.3, 8.0)
        for i in range(c.n_acc):
            x[2 + i] *= rng.uniform(0.7, 1.2)
        th, s = rng.uniform(-0.8, 0.8), rng.uniform(-0.5, 0.5)
        dx = c.rhs(x, th, s, 10.0)
        kin = kinematics(c.geometry, th)
        flows = []
        for line, vol, disp in ((0, kin.v_x, kin.d_x), (1, kin.v_y, kin.d_y)):
            beta = comp.effective_bulk_modulus(x[line], c.temperature_k, c.hose_fraction, *c.air)
            flows.append(dx[line] * vol / beta + disp * s)      # net valve inflow of the line
        flows += [-dx[2 + i] for i in range(c.n_acc)]
        scale = max(abs(f) for f in flows) or 1.0
        assert abs(sum(flows)) <= 1e-9 * scale


def _triangle_cycle_energy(joint, rate=0.3, theta_max=math.radians(50), dt=1e-3):
    """W_in = ∫M s dt and W_diss over the second cycle of a ±θ_max triangle."""
    quarter = int(round(theta_max / rate / dt))
    plan = [(+1, quarter)] + [(-1, 2 * quarter), (+1, 2 * quarter)] * 2
    joint.reset(0.0, 12.0)
    theta, w_in, e0 = 0.0, 0.0, None
    m_prev = joint.outputs(0.0, rate, 12.0).torque_nm
    for i, (sign, n) in enumerate(plan):
        s = sign * rate
        if i == 3:
            e0, w_in = joint.energy_dissipated_j, 0.0
        for _ in range(n):
            m_start = joint.outputs(theta, s, 12.0).torque_nm
            out = joint.step(theta, s, 12.0, dt)
            w_in += 0.5 * (m_start + out.torque_nm) * s * dt
            theta += s * dt
    return w_in, joint.energy_dissipated_j - e0


@pytest.mark.parametrize("name", DESIGNS)
def test_energy_balance_over_a_large_cycle(name):
    w_in, w_diss = _triangle_cycle_energy(HydraulicJoint(name))
    assert w_in > 0
    # a periodic cycle stores nothing net: in = dissipated within 1 % (spec REF <= 0.7 %)
    assert abs(w_in - w_diss) / w_in <= 0.01


def test_linear_joint_energy_and_series_spring():
    lj = LinearJoint(5e3, 2e4)
    lj.reset()
    out = lj.step(0.01, 0.2, 0.0, 1e-3)
    assert out.torque_nm == pytest.approx(5e3 * 0.2 + 2e4 * (0.01 + 0.2e-3), rel=1e-12)
    assert lj.energy_dissipated_j == pytest.approx(5e3 * 0.2 ** 2 * 1e-3, rel=1e-12)
    maxwell = LinearJoint(5e3, 0.0, k_series_nm_per_rad=1e6)
    maxwell.reset()
    for _ in range(1000):           # 1 s at constant rate: the damper torque saturates at c s
        out = maxwell.step(0.0, 0.1, 0.0, 1e-3)
    assert out.torque_nm == pytest.approx(500.0, rel=1e-9)


def _sinusoid(joint, dt, f=1.0, amp=math.radians(2.0), t_end=3.0):
    w = 2 * math.pi * f
    joint.reset(0.0, 12.0)
    n = int(round(t_end / dt))
    times, torques = [], []
    for k in range(n):
        t = k * dt
        out = joint.step(amp * math.sin(w * t), amp * w * math.cos(w * t), 12.0, dt)
        times.append((k + 1) * dt)
        torques.append(out.torque_nm)
    return np.array(times), np.array(torques)


@pytest.mark.parametrize("name", DESIGNS)
def test_step_size_robustness(name):
    """The same smooth input at 0.5, 1, 5 and 10 ms gives torques within 1 % of each other."""
    ref_t, ref_m = _sinusoid(HydraulicJoint(name), 0.5e-3)
    grid = np.arange(0.5, 3.0, 0.01)       # after the start-up transient, on a 10 ms grid
    ref = np.interp(grid, ref_t, ref_m)
    scale = np.max(np.abs(ref))
    for dt in (1e-3, 5e-3, 10e-3):
        t, m = _sinusoid(HydraulicJoint(name), dt)
        err = np.max(np.abs(np.interp(grid, t, m) - ref)) / scale
        assert err <= 0.01, f"{name} at {dt * 1e3:g} ms: {100 * err:.2f} %"


def test_state_round_trip_is_exact():
    j = HydraulicJoint("Bhi")
    j.reset()
    for k in range(30):
        j.step(0.001 * k, 0.05, 10.0, 1e-3)
    saved = j.get_state()
    a = [j.step(0.03 + 0.001 * k, 0.05, 10.0, 1e-3).torque_nm for k in range(20)]
    j.set_state(saved)
    b = [j.step(0.03 + 0.001 * k, 0.05, 10.0, 1e-3).torque_nm for k in range(20)]
    assert a == b


def test_nan_input_is_rejected():
    j = HydraulicJoint("A")
    with pytest.raises(ValueError, match="theta_rad"):
        j.step(float("nan"), 0.0, 0.0, 1e-3)


def test_symmetry_of_torque():
    """M(−θ, −s) = −M(θ, s) for the symmetric default geometry (../shared/specs/joint.md §1)."""
    for name in ("A", "B"):
        j = HydraulicJoint(name, Settings(friction_scale=1.0))
        up = [j.step(1e-4 * k, 0.1, 0, 1e-3).torque_nm for k in range(2000)]
        j.reset()
        down = [j.step(-1e-4 * k, -0.1, 0, 1e-3).torque_nm for k in range(2000)]
        np.testing.assert_allclose(up, -np.array(down), rtol=1e-9, atol=1e-6)
