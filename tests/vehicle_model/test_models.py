"""Nonlinear model checks: energy conservation and the linear model as its Jacobian."""
import numpy as np
import pytest

from vehicle_model import linear_model, load_case
from vehicle_model.params import with_b_R_fraction
from vehicle_model.physics import Inputs, derivative, kinetic_energy_j, rk4_step, \
    straight_ahead_state

LIN_IDX = [5, 6, 7, 3]   # (v, r, s, theta) inside the nonlinear state


def _jacobian(p, speed, c, k):
    x0 = np.array(straight_ahead_state(speed))

    def f(x):
        return np.array(derivative(x, Inputs(joint_torque_nm=c * x[7] + k * x[3]), p))
    J = np.zeros((4, 4))
    for j, i in enumerate(LIN_IDX):
        h = 1e-6
        xp, xm = x0.copy(), x0.copy()
        xp[i] += h
        xm[i] -= h
        J[:, j] = (f(xp) - f(xm))[LIN_IDX] / (2 * h)
    return J


@pytest.mark.parametrize("load", ["empty", "full", "front_empty_trailer_full"])
@pytest.mark.parametrize("speed, c, k, b_frac", [(8.0, 0, 0, 0), (15.0, 5e3, 3e4, 0),
                                                 (25.0, 1e5, 8.6e5, 0.06)])
def test_linear_model_is_jacobian_of_nonlinear(load, speed, c, k, b_frac):
    p = with_b_R_fraction(load_case(load), b_frac)
    N = linear_model(p, speed, c, k).state_matrix()
    J = _jacobian(p, speed, c, k)
    # central differences of a smooth model: truncation ~h^2, rounding ~eps/h -> 1e-6 relative
    np.testing.assert_allclose(J, N, rtol=1e-6, atol=1e-6 * np.abs(N).max())


def test_linear_input_matrix_matches_nonlinear():
    p, u = load_case("full"), 12.0
    lm = linear_model(p, u)
    x0 = straight_ahead_state(u)
    for col, inp in enumerate([Inputs(steer_rad=1e-6), Inputs(joint_torque_nm=1.0),
                               Inputs(gust_force_n=1.0)]):
        scale = 1e-6 if col == 0 else 1.0
        d = np.array(derivative(x0, inp, p))[LIN_IDX] / scale
        np.testing.assert_allclose(d, np.linalg.solve(lm.M, lm.B[:, col]), rtol=1e-5, atol=1e-12)


def test_free_motion_conserves_kinetic_energy():
    # no tyre or drag forces: the Lagrangian equations must conserve T exactly (RK4 error only)
    p = load_case("full").replace(C1=1e-12, C2=1e-12, C3=1e-12, Cx=0.0)
    x = (0.0, 0.0, 0.1, 0.4, 10.0, 1.0, 0.3, -0.6)
    e0 = kinetic_energy_j(x, p)
    for _ in range(3000):
        x = rk4_step(x, Inputs(), p, 1e-3, held_speed=False)
    assert kinetic_energy_j(x, p) == pytest.approx(e0, rel=1e-9)


def test_held_speed_keeps_u_and_traction_balances_drag():
    from vehicle_model.physics import evaluate
    p = load_case("empty")
    ev = evaluate(straight_ahead_state(20.0), Inputs(), p)
    assert ev.derivative[4] == 0.0
    assert ev.traction_n == pytest.approx(p.drag_force_n(20.0), rel=1e-12)


def test_joint_torque_resists_articulation():
    p = load_case("empty")
    d = derivative(straight_ahead_state(10.0), Inputs(joint_torque_nm=1000.0), p)
    # a positive (resisting) torque accelerates theta negatively
    assert d[7] < 0


def test_held_speed_reduction_matches_full_4x4_solve():
    """The 3x3 Cramer reduction of the held-speed system equals the pivoted 4x4 solve."""
    import math
    import random
    from vehicle_model import physics as ph
    p = load_case("full")
    rng = random.Random(1)
    for _ in range(200):
        th = rng.uniform(-1.2, 1.2)
        x = (0, 0, rng.uniform(-1, 1), th, rng.uniform(1, 30), rng.uniform(-2, 2),
             rng.uniform(-1, 1), rng.uniform(-1, 1))
        inp = Inputs(rng.uniform(-.2, .2), rng.uniform(-1e4, 1e4), rng.uniform(-1e3, 1e3))
        fast = ph.evaluate(x, inp, p)

        def generic(mat, rhs, c, s, d):
            m = [row[:] for row in mat]
            for i, ci in enumerate((c, -s, d * s, 0.0)):
                m[i][0] = -ci
            sol = ph._solve4(m, list(rhs))
            return sol[0], (0.0, sol[1], sol[2], sol[3])
        orig, ph._solve_held = ph._solve_held, generic
        try:
            ref = ph.evaluate(x, inp, p)
        finally:
            ph._solve_held = orig
        # both are exact solutions of a well-conditioned system: agree to round-off
        np.testing.assert_allclose(fast.derivative, ref.derivative, rtol=1e-9, atol=1e-12)
        assert fast.traction_n == pytest.approx(ref.traction_n, rel=1e-9, abs=1e-6)

