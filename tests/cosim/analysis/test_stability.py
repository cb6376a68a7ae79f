import numpy as np
import pytest
from scipy.optimize import brentq

from cosim.analysis.cases import build_case
from cosim.analysis.stability import DIVERGENCE, HOPF, STABLE, MapCase, char_poly, classify, \
    classify_by_eigenvalues, classify_grid, coefficients, critical_speed, eigenvalues, \
    grid_coefficients, thresholds
from vehicle_model import load_case


def test_char_poly_matches_numpy_poly():
    rng = np.random.default_rng(1)
    N = rng.normal(size=(50, 4, 4))
    co = char_poly(N)
    ref = np.array([np.poly(n) for n in N])
    got = np.stack([np.ones(50), co.a3, co.a2, co.a1, co.a0], -1)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9)


def test_grid_affine_in_c3_equals_direct():
    case = MapCase(load_case("full"), 5e3, 2e4)
    v, c3 = np.linspace(5, 150, 30), np.linspace(50e3, 300e3, 20)
    g = grid_coefficients(case, v, c3)
    d = coefficients(case, v[:, None], c3[None, :])
    for a, b in zip(g, d):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())


def _random_points(n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(2, 200, n), rng.uniform(30e3, 350e3, n)


@pytest.mark.parametrize("load, c, k", [("empty", 1e4, 0), ("full", 0, 3e4),
                                        ("front_empty_trailer_full", 1e5, 8.6e5),
                                        ("empty", 1e4, 4e4)])
def test_routh_hurwitz_agrees_with_eigenvalues(load, c, k):
    case = MapCase(load_case(load), c, k)
    v, c3 = _random_points(10_000, 7)
    kinds = classify(coefficients(case, v, c3))
    # away from the boundary: leading real part at least 1e-3 1/s from zero
    away = np.abs(eigenvalues(case, v, c3)[:, 0].real) >= 1e-3
    assert away.sum() > 8_000
    np.testing.assert_array_equal(kinds[away], classify_by_eigenvalues(case, v, c3)[away])


def test_the_eigenvalue_reference_is_the_same_point_by_point_and_in_a_stack():
    case = MapCase(load_case("empty"), 1e4, 4e4)
    v, c3 = _random_points(200, 3)
    stack, kinds = eigenvalues(case, v, c3), classify_by_eigenvalues(case, v, c3)
    assert set(kinds.tolist()) == {STABLE, HOPF, DIVERGENCE}
    for i in range(len(v)):       # LAPACK on one matrix or a stack: the same to rounding
        np.testing.assert_allclose(stack[i], eigenvalues(case, v[i], c3[i]), rtol=1e-12,
                                   atol=1e-12 * np.abs(stack[i]).max())
        assert kinds[i] == classify_by_eigenvalues(case, v[i], c3[i])


def test_classes_present_and_consistent():
    case = MapCase(load_case("empty"), 1e4, 4e4)
    v, c3 = np.linspace(1, 150, 100), np.linspace(50e3, 300e3, 60)
    kinds = classify_grid(case, v, c3)
    assert {STABLE, HOPF, DIVERGENCE} <= set(np.unique(kinds).tolist())
    # each class means what it says: divergence = a real eigenvalue > 0 (a0 < 0), Hopf = a
    # complex pair in the right half plane and no real one, stable = none in it
    checked = {STABLE: 0, HOPF: 0, DIVERGENCE: 0}
    for i in range(0, len(v), 3):
        for j in range(0, len(c3), 3):
            ev = eigenvalues(case, v[i], c3[j])
            right = ev[ev.real > 1e-9]
            if len(right) and abs(right.real).min() < 1e-4:
                continue                             # on a threshold: either class is right
            real_right = right[abs(right.imag) < 1e-9]
            kind = kinds[i, j]
            checked[kind] += 1
            if kind == STABLE:
                assert len(right) == 0
            elif kind == DIVERGENCE:
                assert len(real_right) % 2 == 1, (v[i], c3[j], ev)
            else:
                assert len(right) >= 2 and len(real_right) % 2 == 0, (v[i], c3[j], ev)
    assert min(checked.values()) >= 5, checked


@pytest.mark.parametrize("load, c, k", [("empty", 1e4, 0), ("empty", 1e4, 4e4),
                                        ("front_empty_trailer_full", 0, 8.594e5)])
def test_thresholds_match_eigenvalue_bisection(load, c, k):
    case = MapCase(load_case(load), c, k)
    c3 = np.linspace(50e3, 300e3, 11)
    th = thresholds(case, np.linspace(0.5, 150, 300), c3)
    assert len(th.v_kmh) >= 5

    def lead(v, c3v):
        return eigenvalues(case, v, c3v).real.max()
    for c3v, v in zip(th.c3_n_per_rad, th.v_kmh):
        lo, hi = v - 0.5, v + 0.5
        if np.sign(lead(lo, c3v)) == np.sign(lead(hi, c3v)):
            continue  # two thresholds within 1 km/h (angular point); covered elsewhere
        ref = brentq(lead, lo, hi, args=(c3v,), xtol=1e-5)
        assert abs(ref - v) < 0.01


def test_critical_speed_kinds_and_frequency():
    res = critical_speed(MapCase(load_case("empty")))
    assert res.kind == "hopf"
    lead = res.eigenvalues[0]
    assert abs(lead.real) < 1e-6
    assert res.frequency_hz == pytest.approx(abs(lead.imag) / (2 * np.pi), rel=1e-6)
    div = critical_speed(build_case("front_empty_trailer_full", 0, "15000 N*m/deg"))
    assert div.kind == "divergence" and div.frequency_hz == 0.0
    assert abs(div.eigenvalues[0]) < 1e-6


def test_damping_does_not_move_divergence():
    # a0 = det(A)/det(M) contains no c
    p = load_case("front_empty_trailer_full")
    a = critical_speed(MapCase(p, 0.0, 8.594e5))
    b = critical_speed(MapCase(p, 1e5, 8.594e5))
    assert a.kind == b.kind == "divergence"
    assert a.v_crit_kmh == pytest.approx(b.v_crit_kmh, abs=1e-6)


def test_none_when_stable_up_to_vmax():
    res = critical_speed(MapCase(load_case("empty"), 1e5), 300e3, v_max_kmh=150)
    assert res.kind == "none" and res.v_crit_kmh is None


def test_scheduled_critical_speed():
    from cosim.analysis.stability import critical_speed, critical_speed_scheduled
    p = load_case("empty")
    # constant c(V), k(V): the plain critical speed (its bisection tolerance ~1e-4 km/h)
    flat = critical_speed_scheduled(p, [30, 80], [1e4, 1e4], [2e4, 2e4])
    ref = critical_speed(MapCase(p, 1e4, 2e4))
    assert flat.kind == ref.kind and flat.v_crit_kmh == pytest.approx(ref.v_crit_kmh, abs=1e-3)
    # c rising with speed: V_crit between those of the lowest and the highest c
    rising = critical_speed_scheduled(p, [30, 40, 60, 80], [5e3, 1e4, 2e4, 3e4], [0, 0, 0, 0])
    lo, hi = critical_speed(MapCase(p, 5e3, 0)), critical_speed(MapCase(p, 3e4, 0))
    assert lo.v_crit_kmh < rising.v_crit_kmh < hi.v_crit_kmh
    # and there the linear model with the interpolated c is marginally stable
    c_at = np.interp(rising.v_crit_kmh, [30, 40, 60, 80], [5e3, 1e4, 2e4, 3e4])
    ev = eigenvalues(MapCase(p, c_at, 0.0), rising.v_crit_kmh)
    assert abs(ev[0].real) < 1e-4
