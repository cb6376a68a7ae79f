"""Nonlinear 4-dof single-track model of the articulated bus (paper eqs. 8 and 12).

State (tuple of 8 floats, SI units)::

    X, Y      position of G_F in the ground frame [m]
    psi       yaw of the front section [rad]
    theta     articulation angle [rad]; trailer yaw = psi - theta
    u, v      longitudinal / lateral velocity of G_F in the front frame [m/s]
    r         yaw rate of the front section [rad/s]
    s         articulation rate d(theta)/dt [rad/s]

Inputs: steering angle ``steer_rad`` (axle 1), joint torque ``joint_torque_nm``
(resisting: it enters the theta equation as ``-joint_torque_nm``, like
``-c s - k theta`` of the linear model), ``gust_force_n`` (lateral, along the
trailer's y axis, applied at G_R) and, only when the speed is free,
``traction_n`` (along the trailer axis at axle 3).

With ``held_speed=True`` (default) u' = 0 and the traction force F_x3 is the
unknown that holds it, as in the paper's linearization. Slip angles are exact
(arctangents of the axle velocities, eq. 3 with t_R = 0); tyres are linear (eq. 14) or,
with ``tyre = "magic"``, saturating Magic-Formula curves with the same slope at zero slip.
This module imports nothing but the standard library so that the FMU's hot path
stays scalar and fast.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .params import VehicleParams


class Inputs(NamedTuple):
    """External inputs of the vehicle model (SI)."""

    steer_rad: float = 0.0
    joint_torque_nm: float = 0.0
    gust_force_n: float = 0.0
    traction_n: float = 0.0


class AxleForces(NamedTuple):
    """Slip angles [rad] and lateral forces [N] of the three axles."""

    alpha1: float
    alpha2: float
    alpha3: float
    Fy1: float
    Fy2: float
    Fy3: float


class Evaluation(NamedTuple):
    """State derivative together with the forces that produced it."""

    derivative: tuple
    axles: AxleForces
    traction_n: float
    drag_n: float


def axle_forces(state, steer_rad: float, p: VehicleParams) -> AxleForces:
    """Exact slip angles and lateral tyre forces (linear or magic, ``p.tyre``) of the axles."""
    _, _, _, th, u, v, r, s = state
    sth, cth = math.sin(th), math.cos(th)
    alpha1 = steer_rad - math.atan2(v + p.a_F * r, u)
    alpha2 = -math.atan2(v - p.b_F * r, u)
    # velocity of the trailer axle in the trailer frame (eq. 3 with t_R = 0)
    u3 = u * cth - v * sth + p.d * r * sth
    v3 = u * sth + v * cth - p.d * r * cth - p.l_R * (r - s)
    alpha3 = -math.atan2(v3, u3)
    if p.tyre == "magic":
        fz1, fz2, fz3 = p.axle_loads_n()
        return AxleForces(alpha1, alpha2, alpha3, magic_force_n(alpha1, p.C1, fz1, p),
                          magic_force_n(alpha2, p.C2, fz2, p), magic_force_n(alpha3, p.C3, fz3, p))
    return AxleForces(alpha1, alpha2, alpha3, p.C1 * alpha1, p.C2 * alpha2, p.C3 * alpha3)


def magic_force_n(alpha_rad: float, stiffness_n_per_rad: float, load_n: float,
                  p: VehicleParams) -> float:
    """Lateral force of one axle, Magic Formula with slope ``stiffness_n_per_rad`` at α = 0.

    F = D sin(C atan(B α − E (B α − atan(B α)))), D = μ F_z, B = C_α / (C D) [N].
    """
    peak = p.mu * load_n
    b = stiffness_n_per_rad / (p.tyre_C * peak)
    x = b * alpha_rad
    return peak * math.sin(p.tyre_C * math.atan(x - p.tyre_E * (x - math.atan(x))))


def evaluate(state, inputs: Inputs, p: VehicleParams, held_speed: bool = True) -> Evaluation:
    """Right-hand side of the nonlinear model and the forces behind it.

    Parameters
    ----------
    state : sequence of 8 floats
        See the module docstring; ``u`` must be > 0.
    inputs : Inputs
    p : VehicleParams
    held_speed : bool
        If True the traction holds u constant (u' = 0, F_x3 solved for);
        otherwise ``inputs.traction_n`` is applied and u' is solved for.
    """
    X, Y, psi, th, u, v, r, s = state
    ax = axle_forces(state, inputs.steer_rad, p)
    sth, cth = math.sin(th), math.cos(th)
    sd, cd = math.sin(inputs.steer_rad), math.cos(inputs.steer_rad)
    mR, aR, d = p.m_R, p.a_R, p.d
    m = p.m_F + mR
    drag = 0.5 * p.rho_air * p.S * p.Cx * u * abs(u)
    Fg = inputs.gust_force_n
    Fy1, Fy2, Fy3 = ax.Fy1, ax.Fy2, ax.Fy3
    # generalized forces without the traction F_x3 (added below as a column or a value)
    Qu = Fy3 * sth - Fy1 * sd - drag + Fg * sth
    Qv = Fy1 * cd + Fy2 + Fy3 * cth + Fg * cth
    Qpsi = p.a_F * Fy1 * cd - p.b_F * Fy2 - Fy3 * (d * cth + p.l_R) - Fg * (d * cth + aR)
    Qth = p.l_R * Fy3 + aR * Fg - inputs.joint_torque_nm
    J1 = p.J_F + p.J_R + mR * (d * d + aR * aR + 2 * d * aR * cth)
    J2 = p.J_R + mR * (aR * aR + d * aR * cth)
    J3 = p.J_R + mR * aR * aR
    w2 = (r - s) ** 2
    # rows: longitudinal, lateral, yaw, articulation; columns: u', v', r', s'
    mat = [
        [m, 0.0, -mR * aR * sth, mR * aR * sth],
        [0.0, m, -mR * (d + aR * cth), mR * aR * cth],
        [-mR * aR * sth, -mR * (d + aR * cth), J1, -J2],
        [mR * aR * sth, mR * aR * cth, -J2, J3],
    ]
    rhs = [
        Qu + m * v * r - mR * d * r * r - mR * aR * w2 * cth,
        Qv - m * u * r + mR * aR * w2 * sth,
        Qpsi + mR * (d + aR * cth) * u * r - mR * aR * sth * v * r
        + mR * aR * d * (2 * r * s - s * s) * sth,
        Qth - mR * aR * cth * u * r + mR * aR * sth * v * r - mR * aR * d * r * r * sth,
    ]
    # traction F_x3 along the trailer axis: generalized force column (cos, -sin, d sin, 0)
    if held_speed:
        traction, sol = _solve_held(mat, rhs, cth, sth, d)
        du = 0.0
    else:
        traction = inputs.traction_n
        for i, ci in enumerate((cth, -sth, d * sth, 0.0)):
            rhs[i] += ci * traction
        sol = _solve4(mat, rhs)
        du = sol[0]
    cpsi, spsi = math.cos(psi), math.sin(psi)
    deriv = (u * cpsi - v * spsi, u * spsi + v * cpsi, r, s, du, sol[1], sol[2], sol[3])
    return Evaluation(deriv, ax, traction, drag)


def derivative(state, inputs: Inputs, p: VehicleParams, held_speed: bool = True) -> tuple:
    """``state' = f(state, inputs, params)`` (see :func:`evaluate`)."""
    return evaluate(state, inputs, p, held_speed).derivative


def trailer_lateral_acceleration(state, deriv, p: VehicleParams) -> float:
    """Lateral acceleration of G_R along the trailer's y axis [m/s^2]."""
    _, _, _, th, u, v, r, s = state
    du, dv, dr, ds = deriv[4:8]
    w, dw = r - s, dr - ds
    sth, cth = math.sin(th), math.cos(th)
    # velocity of G_R in the front frame and its time derivative (frame rotating at r)
    vx = u - p.a_R * sth * w
    vy = v - r * p.d - p.a_R * cth * w
    dvx = du - p.a_R * (cth * s * w + sth * dw)
    dvy = dv - dr * p.d - p.a_R * (-sth * s * w + cth * dw)
    ax, ay = dvx - r * vy, dvy + r * vx
    return ax * sth + ay * cth


def kinetic_energy_j(state, p: VehicleParams) -> float:
    """Kinetic energy of both sections [J] (used to check the equations)."""
    _, _, _, th, u, v, r, s = state
    w = r - s
    vx = u - p.a_R * math.sin(th) * w
    vy = v - r * p.d - p.a_R * math.cos(th) * w
    return 0.5 * (p.m_F * (u * u + v * v) + p.J_F * r * r
                  + p.m_R * (vx * vx + vy * vy) + p.J_R * w * w)


def straight_ahead_state(speed_mps: float) -> tuple:
    """Trim state of straight-ahead running at ``speed_mps``."""
    return (0.0, 0.0, 0.0, 0.0, float(speed_mps), 0.0, 0.0, 0.0)


def rk4_step(state, inputs: Inputs, p: VehicleParams, h: float, held_speed: bool = True) -> tuple:
    """One classical Runge–Kutta step of length ``h`` [s] with inputs held."""
    k1 = derivative(state, inputs, p, held_speed)
    k2 = derivative([x + 0.5 * h * k for x, k in zip(state, k1)], inputs, p, held_speed)
    k3 = derivative([x + 0.5 * h * k for x, k in zip(state, k2)], inputs, p, held_speed)
    k4 = derivative([x + h * k for x, k in zip(state, k3)], inputs, p, held_speed)
    return tuple(x + h / 6.0 * (a + 2 * b + 2 * c + e)
                 for x, a, b, c, e in zip(state, k1, k2, k3, k4))


def _solve_held(mat, rhs, cth, sth, d):
    """Held speed: u' = 0, unknowns (F_x3, v', r', s').

    The longitudinal row gives F_x3 = −(rhs0 + q (r' − s'))/cos θ with
    q = m_R a_R sin θ; substituted into the other rows it leaves a 3×3 system
    in (v', r', s'), solved by Cramer's rule (|θ| < 90° keeps cos θ ≠ 0).
    """
    q = mat[0][3]                       # m_R a_R sin θ
    r0 = rhs[0]
    t1, t2 = sth / cth, d * sth / cth
    a = ((mat[1][1], mat[1][2] - t1 * q, mat[1][3] + t1 * q),
         (mat[2][1], mat[2][2] + t2 * q, mat[2][3] - t2 * q),
         (mat[3][1], mat[3][2], mat[3][3]))
    b = (rhs[1] + t1 * r0, rhs[2] - t2 * r0, rhs[3])
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    c0 = a11 * a22 - a12 * a21
    c1 = a12 * a20 - a10 * a22
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 + a01 * c1 + a02 * c2
    b0, b1, b2 = b
    dv = (b0 * c0 + a01 * (a12 * b2 - b1 * a22) + a02 * (b1 * a21 - a11 * b2)) / det
    dr = (a00 * (b1 * a22 - a12 * b2) + b0 * c1 + a02 * (a10 * b2 - b1 * a20)) / det
    ds = (a00 * (a11 * b2 - b1 * a21) + a01 * (b1 * a20 - a10 * b2) + b0 * c2) / det
    traction = -(r0 + q * (dr - ds)) / cth
    return traction, (0.0, dv, dr, ds)


def _solve4(a, b):
    """Solve the 4x4 system a x = b (Gaussian elimination, partial pivoting, unrolled loops)."""
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(4):
        piv = col
        best = abs(m[col][col])
        for i in range(col + 1, 4):
            v = abs(m[i][col])
            if v > best:
                piv, best = i, v
        if best == 0.0:
            raise ZeroDivisionError("singular mass matrix")
        if piv != col:
            m[col], m[piv] = m[piv], m[col]
        pc = m[col]
        inv = 1.0 / pc[col]
        for i in range(col + 1, 4):
            ai = m[i]
            f = ai[col] * inv
            if f != 0.0:
                for j in range(col + 1, 5):
                    ai[j] -= f * pc[j]
    x3 = m[3][4] / m[3][3]
    x2 = (m[2][4] - m[2][3] * x3) / m[2][2]
    x1 = (m[1][4] - m[1][2] * x2 - m[1][3] * x3) / m[1][1]
    x0 = (m[0][4] - m[0][1] * x1 - m[0][2] * x2 - m[0][3] * x3) / m[0][0]
    return [x0, x1, x2, x3]
