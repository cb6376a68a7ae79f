"""Linear model of straight-ahead running (paper eqs. 13–14, corrected).

State x = (v, r, s, theta), inputs w = (steer_rad, joint_torque_nm, gust_force_n);
``M x' = A x + B w``. The joint is the linear one, ``joint_torque = c s + k theta``
(resisting), already folded into ``A``; the joint-torque input column of ``B`` is
for an *additional* torque. Row 1 uses the total mass m = m_F + m_R: the paper's
eq. 13 prints m_F, which contradicts its own eq. 8 (see the vehicle spec).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .params import VehicleParams, validate_speed

class LinearModel(NamedTuple):
    """Descriptor form ``M x' = A x + B w`` (SI units)."""

    M: np.ndarray
    A: np.ndarray
    B: np.ndarray

    def state_matrix(self) -> np.ndarray:
        """``M⁻¹ A``."""
        return np.linalg.solve(self.M, self.A)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``M⁻¹ A`` [1/s], sorted by decreasing real part."""
        ev = np.linalg.eigvals(self.state_matrix())
        return ev[np.argsort(-ev.real, kind="stable")]


def mass_matrix(p: VehicleParams) -> np.ndarray:
    """Mass matrix M of eq. 13 (constant in speed and tyre stiffness)."""
    mR, aR, d = p.m_R, p.a_R, p.d
    J1 = p.J_F + p.J_R + mR * (d + aR) ** 2
    J2 = p.J_R + mR * (aR * aR + d * aR)
    J3 = p.J_R + mR * aR * aR
    return np.array([
        [p.m, -mR * (d + aR), mR * aR, 0.0],
        [-mR * (d + aR), J1, -J2, 0.0],
        [mR * aR, -J2, J3, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ])


def stiffness_matrix(p: VehicleParams, speed_mps, c: float, k: float, C3=None) -> np.ndarray:
    """Matrix A of ``M x' = A x`` for scalar or array ``speed_mps`` and ``C3`` [N/rad].

    Broadcasts ``speed_mps`` against ``C3`` and returns shape ``(..., 4, 4)``.
    """
    u = np.asarray(speed_mps, dtype=float)
    C3 = np.asarray(p.C3 if C3 is None else C3, dtype=float)
    u, C3 = np.broadcast_arrays(u, C3)
    if np.any(~(u > 0)):
        raise ValueError("speed_mps must be > 0 everywhere")
    C1, C2, aF, bF, d, lR = p.C1, p.C2, p.a_F, p.b_F, p.d, p.l_R
    mR, aR = p.m_R, p.a_R
    FA = 0.5 * p.rho_air * p.S * p.Cx * u * u
    # dF_y/d(v, r, s, theta) of the three axles (eq. 14)
    f1 = np.stack([-C1 / u, -C1 * aF / u, 0 * u, 0 * u], -1)
    f2 = np.stack([-C2 / u, C2 * bF / u, 0 * u, 0 * u], -1)
    f3 = np.stack([-C3 / u, C3 * (d + lR) / u, -C3 * lR / u, -C3], -1)
    zero = 0 * u
    A = np.empty(u.shape + (4, 4))
    A[..., 0, :] = f1 + f2 + f3 + np.stack([zero, -p.m * u, zero, -FA], -1)
    A[..., 1, :] = aF * f1 - bF * f2 - (d + lR) * f3 + np.stack([zero, mR * (d + aR) * u, zero, FA * d], -1)
    A[..., 2, :] = lR * f3 + np.stack([zero, -mR * aR * u, -np.full_like(u, c), -np.full_like(u, k)], -1)
    A[..., 3, :] = np.stack([zero, zero, 1 + zero, zero], -1)
    return A


def input_matrix(p: VehicleParams) -> np.ndarray:
    """Matrix B for the inputs (steer_rad, joint_torque_nm, gust_force_n)."""
    return np.array([
        [p.C1, 0.0, 1.0],
        [p.a_F * p.C1, 0.0, -(p.d + p.a_R)],
        [0.0, -1.0, p.a_R],
        [0.0, 0.0, 0.0],
    ])


def linear_model(p: VehicleParams, speed_mps: float, c: float = 0.0, k: float = 0.0) -> LinearModel:
    """Linear model at ``speed_mps`` with joint damping c [N m s/rad] and stiffness k [N m/rad]."""
    validate_speed(speed_mps)
    return LinearModel(mass_matrix(p), stiffness_matrix(p, speed_mps, c, k), input_matrix(p))
