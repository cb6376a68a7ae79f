"""The first Lyapunov coefficient at the Hopf point: super- or subcritical, from the models.

For x' = f(x) with an equilibrium x0 whose Jacobian A has the pair ±iω (and no other
eigenvalue on the axis), with A q = iω q, Aᵀ p = −iω p, p̄ᵀ q = 1 (Kuznetsov, *Elements
of Applied Bifurcation Theory*, eq. 3.20):

    l1 = Re[ p̄ᵀ C(q, q, q̄) − 2 p̄ᵀ B(q, A⁻¹ B(q, q̄)) + p̄ᵀ B(q̄, (2iω − A)⁻¹ B(q, q)) ] / (2ω)

B and C, the second and third derivatives of f at x0, come from central differences of f
along real directions (polarization), extended to complex arguments by multilinearity.
l1 < 0: supercritical (small stable cycles where straight running is unstable); l1 > 0:
subcritical (unstable cycles where it is stable: the basin of straight running is bounded).

The model: the nonlinear vehicle (``vehicle_model.physics``, its tyre included) with held
speed, states (v, r, s, θ), and a joint torque M(θ, s) = c s + k θ (the joint reduced to
its equivalent c, k: its own nonlinearity is not in l1).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from vehicle_model.params import VehicleParams
from vehicle_model.physics import Inputs, derivative, straight_ahead_state

from .stability import MapCase, critical_speed

_STATES = (5, 6, 7, 3)        # v, r, s, θ inside the vehicle state


@dataclass(frozen=True)
class HopfPoint:
    """The Hopf point of a map case: V_crit, frequency, l1 and its meaning."""

    v_crit_kmh: float
    frequency_hz: float
    lyapunov_1: float
    kind: str                 # 'supercritical' | 'subcritical'


def reduced_rhs(p: VehicleParams, speed_mps: float, c: float, k: float):
    """f(z), z = (v, r, s, θ): the vehicle with the joint torque c s + k θ, held speed."""
    x0 = np.array(straight_ahead_state(speed_mps))

    def f(z):
        x = x0.copy()
        x[list(_STATES)] = z
        d = derivative(x, Inputs(joint_torque_nm=c * z[2] + k * z[3]), p)
        return np.array([d[i] for i in _STATES])
    return f


def _jacobian(f, x0, h=1e-6):
    n = len(x0)
    J = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        J[:, j] = (f(x0 + e) - f(x0 - e)) / (2 * h)
    return J


def _forms(f, x0, h2: float, h3: float):
    """Real symmetric B(x, y), C(x, y, z) of f at x0 by central differences."""
    f0 = f(x0)

    def quad(u):                                      # D²f[u, u], error O(h2²)
        return (f(x0 + h2 * u) - 2 * f0 + f(x0 - h2 * u)) / h2 ** 2

    def cube(u):                                      # D³f[u, u, u], error O(h3²)
        return (f(x0 + 2 * h3 * u) - 2 * f(x0 + h3 * u) + 2 * f(x0 - h3 * u)
                - f(x0 - 2 * h3 * u)) / (2 * h3 ** 3)

    def B(x, y):
        return (quad(x + y) - quad(x - y)) / 4

    def C(x, y, z):                                   # polarization of a symmetric form
        return (cube(x + y + z) - cube(x + y) - cube(x + z) - cube(y + z) + cube(x) + cube(y)
                + cube(z)) / 6
    return B, C


def _complex(form, *args):
    """A real multilinear form evaluated at complex vectors (expanded over real/imag parts)."""
    total = 0j
    for parts in itertools.product((0, 1), repeat=len(args)):
        vecs = [a.imag if p else a.real for a, p in zip(args, parts)]
        total = total + (1j ** sum(parts)) * form(*vecs)
    return total


def first_lyapunov(f, x0, h2: float = 1e-3, h3: float = 1e-2) -> tuple[float, float]:
    """(l1, ω [rad/s]) of x' = f(x) at the equilibrium x0 (see the module docstring).

    ``h2``, ``h3``: difference steps of the second and third derivatives in the units of the
    eigenvector q (normalized to |q| = 1).
    """
    A = _jacobian(f, np.asarray(x0, float))
    lam, vecs = np.linalg.eig(A)
    upper = np.nonzero(lam.imag > 0)[0]
    i = int(upper[np.argmin(np.abs(lam[upper].real))])            # the pair on the axis
    omega = float(lam[i].imag)
    q = vecs[:, i] / np.linalg.norm(vecs[:, i])
    lam_t, vecs_t = np.linalg.eig(A.T)
    p = vecs_t[:, int(np.argmin(np.abs(lam_t - (-1j * omega))))]
    p = p / np.conj(np.vdot(p, q))                    # p̄ᵀ q = 1 (vdot conjugates p)
    B, C = _forms(f, np.asarray(x0, float), h2, h3)
    qb = q.conj()
    b_qqb = _complex(B, q, qb)
    b_qq = _complex(B, q, q)
    term1 = np.vdot(p, _complex(C, q, q, qb))
    term2 = np.vdot(p, _complex(B, q, np.linalg.solve(A, b_qqb)))
    term3 = np.vdot(p, _complex(B, qb, np.linalg.solve(2j * omega * np.eye(len(q)) - A, b_qq)))
    return float((term1 - 2 * term2 + term3).real / (2 * omega)), omega


def hopf_point(case: MapCase, v_max_kmh: float = 300.0) -> HopfPoint | None:
    """The first Lyapunov coefficient at the critical speed of ``case`` (None if the
    threshold is a divergence or there is none up to ``v_max_kmh``)."""
    cs = critical_speed(case, v_max_kmh=v_max_kmh)
    if cs.v_crit_kmh is None or cs.kind != "hopf":
        return None
    u = cs.v_crit_kmh / 3.6
    l1, omega = first_lyapunov(reduced_rhs(case.params, u, case.c, case.k), np.zeros(4))
    return HopfPoint(cs.v_crit_kmh, omega / (2 * np.pi), l1,
                     "subcritical" if l1 > 0 else "supercritical")
