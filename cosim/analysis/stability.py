"""Stability maps of straight-ahead running: Routh–Hurwitz over speed V0 × trailer stiffness C3.

The characteristic polynomial of ``M⁻¹A`` (monic, ``det M > 0``)

    λ⁴ + a3 λ³ + a2 λ² + a1 λ + a0

is computed in closed form (Faddeev–LeVerrier: three batched 4×4 products), for
whole grids at once. A is affine in C3 (the trailer tyre is a rank-one term), so
every coefficient is affine in C3 too: on a V0 × C3 grid the coefficients are
found for C3 = 0 and 1 per speed and broadcast; there is no per-point loop.

Routh–Hurwitz: Δ2 = a3 a2 − a1, Δ3 = a1 Δ2 − a3² a0; stable ⇔ a3, Δ2, Δ3, a0 > 0.
An unstable point is *divergent* when a0 < 0 (an odd number of real eigenvalues
in the right half-plane: a real root has crossed zero) and *oscillatory* (Hopf,
'jackknifing') otherwise. Threshold kinds: a0 = 0 divergence, Δ3 = 0 Hopf with
frequency ω² = a1/a3.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from vehicle_model.linear import mass_matrix, stiffness_matrix
from vehicle_model.params import VehicleParams

from ..master import ConfigError

KMH = 1 / 3.6
STABLE, HOPF, DIVERGENCE = 0, 1, 2
KIND_NAMES = {STABLE: "stable", HOPF: "hopf", DIVERGENCE: "divergence"}


@dataclass(frozen=True)
class MapCase:
    """Vehicle and linear joint of one stability map.

    Parameters
    ----------
    params : VehicleParams
    c : float
        Joint damping [N m s/rad].
    k : float
        Joint stiffness [N m/rad].
    label : str
        Free text for legends and CSV files.
    """

    params: VehicleParams
    c: float = 0.0
    k: float = 0.0
    label: str = ""


class Coefficients(NamedTuple):
    """Monic characteristic polynomial coefficients (arrays of one shape)."""

    a3: np.ndarray
    a2: np.ndarray
    a1: np.ndarray
    a0: np.ndarray

    @property
    def delta2(self):
        return self.a3 * self.a2 - self.a1

    @property
    def delta3(self):
        return self.a1 * self.delta2 - self.a3 ** 2 * self.a0


def char_poly(N: np.ndarray) -> Coefficients:
    """Faddeev–LeVerrier coefficients of ``det(λI − N)`` for ``N`` of shape (..., 4, 4)."""
    eye = np.eye(4)
    Mk = N
    a3 = -np.trace(Mk, axis1=-2, axis2=-1)
    Mk = N @ (Mk + a3[..., None, None] * eye)
    a2 = -np.trace(Mk, axis1=-2, axis2=-1) / 2
    Mk = N @ (Mk + a2[..., None, None] * eye)
    a1 = -np.trace(Mk, axis1=-2, axis2=-1) / 3
    Mk = N @ (Mk + a1[..., None, None] * eye)
    a0 = -np.trace(Mk, axis1=-2, axis2=-1) / 4
    return Coefficients(a3, a2, a1, a0)


def coefficients(case: MapCase, v_kmh, c3_n_per_rad) -> Coefficients:
    """Coefficients at the points (``v_kmh``, ``c3_n_per_rad``), broadcast together."""
    A = stiffness_matrix(case.params, np.asarray(v_kmh, float) * KMH, case.c, case.k,
                         np.asarray(c3_n_per_rad, float))
    Minv = np.linalg.inv(mass_matrix(case.params))
    return char_poly(Minv @ A)


def grid_coefficients(case: MapCase, v_kmh, c3_n_per_rad) -> Coefficients:
    """Coefficients on the grid ``v_kmh`` (rows) × ``c3_n_per_rad`` (columns).

    Uses that each coefficient is affine in C3: two evaluations per speed.
    """
    v = np.asarray(v_kmh, float)[:, None]
    c0 = coefficients(case, v, np.array([[0.0, 1.0]]))
    c3 = np.asarray(c3_n_per_rad, float)[None, :]
    return Coefficients(*(x[:, :1] + c3 * (x[:, 1:] - x[:, :1]) for x in c0))


def classify(co: Coefficients) -> np.ndarray:
    """Kind per point: :data:`STABLE`, :data:`HOPF` or :data:`DIVERGENCE` (int8 array)."""
    stable = (co.a3 > 0) & (co.delta2 > 0) & (co.delta3 > 0) & (co.a0 > 0)
    kind = np.where(co.a0 <= 0, DIVERGENCE, HOPF).astype(np.int8)
    kind[stable] = STABLE
    return kind


def classify_grid(case: MapCase, v_kmh, c3_n_per_rad) -> np.ndarray:
    """Kinds on the grid ``v_kmh`` × ``c3_n_per_rad`` (shape (len(v), len(c3)))."""
    return classify(grid_coefficients(case, v_kmh, c3_n_per_rad))


class Threshold(NamedTuple):
    """Points where stability is lost or regained along V0 at fixed C3."""

    c3_n_per_rad: np.ndarray
    v_kmh: np.ndarray
    kind: np.ndarray          # HOPF or DIVERGENCE
    loses_stability: np.ndarray  # True where stable below and unstable above in V0


def _refine(case, v_lo, v_hi, c3, use_a0, iterations=40):
    """Vectorized bisection of a0 (or Δ3) between bracketing speeds."""
    def f(v):
        co = coefficients(case, v, c3)
        return np.where(use_a0, co.a0, co.delta3)
    f_lo = f(v_lo)
    for _ in range(iterations):
        mid = 0.5 * (v_lo + v_hi)
        f_mid = f(mid)
        same = np.sign(f_mid) == np.sign(f_lo)
        v_lo, f_lo = np.where(same, mid, v_lo), np.where(same, f_mid, f_lo)
        v_hi = np.where(same, v_hi, mid)
    return 0.5 * (v_lo + v_hi)


def thresholds(case: MapCase, v_kmh, c3_n_per_rad) -> Threshold:
    """All stability thresholds along V0 for each C3, refined far below 0.01 km/h.

    ``v_kmh`` is the scan grid (ascending); an instability window narrower
    than its spacing can be missed.
    """
    v = np.asarray(v_kmh, float)
    c3 = np.asarray(c3_n_per_rad, float)
    co = grid_coefficients(case, v, c3)
    stable = classify(co) == STABLE
    i, j = np.nonzero(stable[1:] != stable[:-1])
    flip_a0 = np.sign(co.a0[i, j]) != np.sign(co.a0[i + 1, j])
    flip_d3 = np.sign(co.delta3[i, j]) != np.sign(co.delta3[i + 1, j])
    # Δ3 decides when it flipped and a0 did not; a0 decides otherwise
    use_a0 = flip_a0 | ~flip_d3
    root = _refine(case, v[i], v[i + 1], c3[j], use_a0)
    kind = np.where(use_a0, DIVERGENCE, HOPF)
    order = np.lexsort((root, c3[j]))
    return Threshold(c3[j][order], root[order], kind[order], stable[i, j][order])


class CriticalSpeed(NamedTuple):
    """Lowest speed where straight-ahead running loses stability."""

    v_crit_kmh: float | None
    kind: str                 # 'hopf', 'divergence' or 'none'
    frequency_hz: float | None
    eigenvalues: np.ndarray   # at v_crit (complex), empty if none


def critical_speed(case: MapCase, c3_n_per_rad: float | None = None, v_max_kmh: float = 300.0,
                   v_min_kmh: float = 1.0, dv_kmh: float = 0.05) -> CriticalSpeed:
    """Lowest V0 in [v_min_kmh, v_max_kmh] at which stability is lost, its kind and frequency."""
    if not 0 < v_min_kmh < v_max_kmh:
        raise ConfigError(f"speed scan: need 0 < v_min_kmh < v_max_kmh (--v-max), got "
                          f"v_min = {v_min_kmh:g} km/h, v_max = {v_max_kmh:g} km/h")
    c3 = case.params.C3 if c3_n_per_rad is None else float(c3_n_per_rad)
    v = np.linspace(v_min_kmh, v_max_kmh, int(np.ceil((v_max_kmh - v_min_kmh) / dv_kmh)) + 1)
    co = coefficients(case, v, c3)
    kinds = classify(co)
    unstable = np.nonzero(kinds != STABLE)[0]
    if unstable.size == 0:
        return CriticalSpeed(None, "none", None, np.array([]))
    i = unstable[0]
    if i == 0:
        v_crit, kind = v[0], int(kinds[0])
    else:
        use_a0 = np.sign(co.a0[i - 1]) != np.sign(co.a0[i])
        v_crit = float(_refine(case, v[i - 1], v[i], c3, use_a0))
        kind = DIVERGENCE if use_a0 else HOPF
    at = coefficients(case, v_crit, c3)
    freq = float(np.sqrt(max(at.a1 / at.a3, 0.0)) / (2 * np.pi)) if kind == HOPF else 0.0
    return CriticalSpeed(float(v_crit), KIND_NAMES[kind], freq, eigenvalues(case, v_crit, c3))


def eigenvalues(case: MapCase, v_kmh, c3_n_per_rad=None) -> np.ndarray:
    """Eigenvalues [1/s] of the linear model, sorted by decreasing real part.

    ``v_kmh`` and ``c3_n_per_rad`` (default: the case's C3) broadcast together; the result
    has their shape plus an axis of the 4 eigenvalues.
    """
    c3 = case.params.C3 if c3_n_per_rad is None else c3_n_per_rad
    A = stiffness_matrix(case.params, np.asarray(v_kmh, float) * KMH, case.c, case.k,
                         np.asarray(c3, float))
    ev = np.linalg.eigvals(np.linalg.solve(mass_matrix(case.params), A))
    return np.take_along_axis(ev, np.argsort(-ev.real, axis=-1, kind="stable"), axis=-1)


def classify_by_eigenvalues(case: MapCase, v_kmh, c3_n_per_rad):
    """Reference classification from eigenvalues (for tests and benchmarks): the kind per
    point of ``v_kmh`` × ``c3_n_per_rad`` broadcast together (an int for scalars)."""
    ev = eigenvalues(case, v_kmh, c3_n_per_rad)
    real_unstable = (np.abs(ev.imag) < 1e-9 * (1 + np.abs(ev))) & (ev.real > 0)
    kind = np.where(real_unstable.sum(axis=-1) % 2 == 1, DIVERGENCE, HOPF)
    kind = np.where(ev.real.max(axis=-1) < 0, STABLE, kind).astype(np.int8)
    return int(kind) if kind.ndim == 0 else kind


def critical_speed_scheduled(params, speeds_kmh, c_values, k_values, v_max_kmh: float = 300.0,
                             dv_kmh: float = 0.05) -> CriticalSpeed:
    """Critical speed of a joint whose c, k depend on the speed (speed-scheduled valves).

    Parameters
    ----------
    params : VehicleParams
    speeds_kmh, c_values, k_values : sequences
        c(V) [N m s/rad] and k(V) [N m/rad] identified at the speeds V [km/h]; between
        them interpolated linearly, outside them held constant.

    The stability at V is that of the linear model with c(V), k(V); the first
    unstable speed of a ``dv_kmh`` scan is refined by bisection on the real part
    of the least-stable eigenvalue.
    """
    order = np.argsort(np.asarray(speeds_kmh, dtype=float))
    sv = np.asarray(speeds_kmh, dtype=float)[order]
    cv, kv = np.asarray(c_values, float)[order], np.asarray(k_values, float)[order]

    def lead(v):
        case = MapCase(params, float(np.interp(v, sv, cv)), float(np.interp(v, sv, kv)))
        return eigenvalues(case, v)

    grid = np.arange(1.0, v_max_kmh + dv_kmh / 2, dv_kmh)
    # the scan's eigenvalues in one stack (the same LAPACK calls as lead(v) at each v)
    A = stiffness_matrix(params, grid * KMH, np.interp(grid, sv, cv), np.interp(grid, sv, kv),
                         np.full_like(grid, params.C3))
    scan = np.linalg.eigvals(np.linalg.solve(mass_matrix(params), A)).real.max(axis=-1)
    hits = np.nonzero(scan > 0)[0]
    if hits.size == 0:
        return CriticalSpeed(None, "none", None, np.array([]))
    unstable = int(hits[0])
    lo, hi = (grid[unstable - 1], grid[unstable]) if unstable else (grid[0], grid[0])
    while hi - lo > 1e-4:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if lead(mid)[0].real <= 0 else (lo, mid)
    ev = lead(hi)
    osc = abs(ev[0].imag) > 1e-9
    return CriticalSpeed(float(hi), "hopf" if osc else "divergence",
                         float(abs(ev[0].imag) / (2 * np.pi)) if osc else 0.0, ev)
