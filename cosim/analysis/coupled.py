"""Coupled linearization: vehicle + the joint's internal states, against the (c, k) reduction.

For our own designs the Python models are linearized together by central finite
differences at straight-ahead trim: z = (v, r, s, θ, joint states). The
least-stable eigenvalue is compared with that of the paper's 4-state model with
the joint reduced to c, k (the closed-form K(jω) of ../shared/specs/joint.md §7 at the
frequency of the critical mode). Seal friction is switched off: Coulomb friction
has no linearization at rest (its tanh slope would be a model artefact).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from joint_model import Circuit, Settings, load_design
from joint_model.smallsignal import dynamic_stiffness
from vehicle_model.params import VehicleParams
from vehicle_model.physics import Inputs, derivative, straight_ahead_state

from .stability import MapCase, eigenvalues

_VEH = (5, 6, 7, 3)        # v, r, s, θ inside the vehicle state


class CoupledResult(NamedTuple):
    design: str
    v_kmh: float
    lead_coupled: complex        # coupled eigenvalue nearest the reduced model's least-stable one
    lead_reduced: complex
    max_real_coupled: complex    # least-stable coupled eigenvalue (may be a slow joint mode)
    c_nms_per_rad: float
    k_nm_per_rad: float
    frequency_hz: float


def coupled_jacobian(p: VehicleParams, circuit: Circuit, speed_mps: float) -> np.ndarray:
    """Jacobian of (vehicle 4 states + joint states) at trim, central differences."""
    xv0 = np.array(straight_ahead_state(speed_mps))
    xj0 = np.array(circuit.trim_state(speed_mps))
    z0 = np.concatenate([xv0[list(_VEH)], xj0])

    def f(z):
        xv = xv0.copy()
        xv[list(_VEH)] = z[:4]
        xj = list(z[4:])
        th, s = xv[3], xv[7]
        dxj, out = circuit.rhs(xj, th, s, speed_mps, want_outputs=True)
        dv = np.array(derivative(xv, Inputs(joint_torque_nm=out.torque_nm), p))[list(_VEH)]
        return np.concatenate([dv, dxj])
    scale = np.concatenate([[1e-3, 1e-3, 1e-3, 1e-3], np.maximum(np.abs(xj0), 1e-12) * 1e-6])
    J = np.empty((len(z0), len(z0)))
    for j, h in enumerate(scale):
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        J[:, j] = (f(zp) - f(zm)) / (2 * h)
    return J


def compare(design: str, p: VehicleParams, v_kmh: float) -> CoupledResult:
    """Least-stable eigenvalues of the coupled and of the (c, k)-reduced model at ``v_kmh``."""
    circuit = Circuit(load_design(design), Settings(friction_scale=0.0))
    u = v_kmh / 3.6
    ev = np.linalg.eigvals(coupled_jacobian(p, circuit, u))
    ev = ev[np.argsort(-ev.real)]
    # reduced model: c, k at the critical-mode frequency, found by a short fixed point
    f_hz = 0.2
    for _ in range(4):
        K = dynamic_stiffness(circuit, f_hz, u)
        c, k = K.imag / (2 * math.pi * f_hz), K.real
        red = eigenvalues(MapCase(p, c, k), v_kmh)
        osc = [e for e in red if abs(e.imag) > 1e-9]
        f_hz = abs(max(osc, key=lambda e: e.real).imag) / (2 * math.pi) if osc else f_hz
    # structural zeros (conserved oil volume of closed chambers, the bleeds' integrators)
    # are not modes of the bus: never match them
    modes = [e for e in ev if abs(e) > 1e-8] or list(ev)
    match = complex(min(modes, key=lambda e: abs(e - red[0])))
    return CoupledResult(design, v_kmh, match, complex(red[0]), complex(ev[0]), c, k, f_hz)
