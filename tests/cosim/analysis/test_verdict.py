"""Verdicts from synthetic traces with known modes (analytic references, issue 41).

Each trace is a sum of modes whose σ and f are the truth; the identification (matrix
pencil) must recover the least-damped one. Tolerances: noise-free sums of exponentials are
exact up to the block averaging's round-off (rtol 1e-6 is 1000× the measured 1e-9); with
noise at 1e-6 of the peak the measured error is below 1e-4 1/s (atol 1e-3).
"""
import math

import numpy as np
import pytest

from cosim.analysis.modes import MARGINAL_PER_S, identify_modes
from cosim.analysis.verdict import LINEAR_LIMIT_RAD, run_words, verdict

T = np.arange(8.0, 40.0, 1e-3)


def modes(t, *parts):
    """Σ a e^{στ} cos(2π f τ + φ), τ = t − t[0]; parts: (a, σ, f[, φ])."""
    tau = np.asarray(t) - t[0]
    return sum(a * np.exp(s * tau) * np.cos(2 * np.pi * f * tau + (rest[0] if rest else 0.0))
               for a, s, f, *rest in parts)


@pytest.mark.parametrize("sigma", [-0.2, -0.05, 0.02, 0.3])
def test_one_oscillatory_mode(sigma):
    f = 0.18
    v = verdict(T, modes(T, (1e-4, sigma, f, 0.3)), 8.0)
    assert v.word == ("unstable" if sigma > 0 else "stable") and v.mode == "oscillatory"
    assert v.growth_rate_per_s == pytest.approx(sigma, rel=1e-6)
    assert v.frequency_hz == pytest.approx(f, rel=1e-6)


def test_real_divergence_and_decay():
    grow = verdict(T, modes(T, (1e-5, 0.1, 0.0)), 8.0)
    assert grow.word == "unstable" and grow.mode == "non-oscillatory"
    assert grow.growth_rate_per_s == pytest.approx(0.1, rel=1e-6)
    decay = verdict(T, modes(T, (1e-2, -0.5, 0.0)), 8.0)
    assert decay.word == "stable" and decay.growth_rate_per_s == pytest.approx(-0.5, rel=1e-6)


def test_the_least_damped_of_two_modes_is_reported_not_their_average():
    """The issue's linear-joint case: a non-oscillatory −0.081 beside an oscillation at −0.149,
    0.425 Hz of a larger amplitude: the verdict is the slow real mode's."""
    y = modes(T, (2e-5, -0.081, 0.0), (8e-5, -0.149, 0.425, 1.0))
    v = verdict(T, y, 8.0)
    assert v.word == "stable" and v.mode == "non-oscillatory"
    assert v.growth_rate_per_s == pytest.approx(-0.081, rel=1e-6)
    found = sorted((round(m.growth_rate_per_s, 4), round(m.frequency_hz, 3)) for m in v.modes)
    assert found == [(-0.149, 0.425), (-0.081, 0.0)]


def test_bhi_like_offset_and_crossing_troughs():
    """Joint Bhi full 60 km/h: a slowly decaying offset (−0.149), a 0.615 Hz oscillation
    (−0.297), a fast real mode and the equilibrium the joint settles to (σ ≈ 0, 0.4 % of
    the peak): stable at −0.149, the constant offset told apart, never "unstable"."""
    y = modes(T, (6.3e-5, -0.149, 0.0), (5.7e-5, -0.297, 0.615, 0.4), (1.2e-5, -1.118, 0.0),
              (7e-7, -0.0007, 0.0))
    v = verdict(T, y, 8.0)
    assert v.word == "stable" and v.mode == "non-oscillatory"
    assert v.growth_rate_per_s == pytest.approx(-0.149, rel=1e-6)
    assert v.fit.offset is not None and v.fit.offset.growth_rate_per_s == pytest.approx(-0.0007,
                                                                                   rel=1e-4)
    assert not v.marginal


def test_a_large_constant_offset_is_a_marginal_mode_not_an_equilibrium():
    """A σ ≈ 0 real mode as large as the motion is the least-damped mode: marginal."""
    y = modes(T, (5e-5, -0.0005, 0.0), (5e-5, -0.3, 0.5))
    v = verdict(T, y, 8.0)
    assert v.word == "stable" and v.marginal and v.mode == "non-oscillatory"
    assert v.growth_rate_per_s == pytest.approx(-0.0005, abs=1e-6)


def test_beats_of_two_close_frequencies():
    """0.40 and 0.44 Hz beating (a 25 s envelope): both found, the less damped reported."""
    y = modes(T, (1e-4, -0.05, 0.40), (1e-4, -0.08, 0.44, 2.0))
    v = verdict(T, y, 8.0)
    assert v.growth_rate_per_s == pytest.approx(-0.05, rel=1e-6)
    assert v.frequency_hz == pytest.approx(0.40, rel=1e-6)


@pytest.mark.parametrize("sigma", [-0.12, 0.05])
def test_noise_at_1e_6_of_the_peak(sigma):
    rng = np.random.default_rng(7)
    y = modes(T, (1e-4, sigma, 0.3), (3e-5, -0.6, 0.0))
    noisy = y + 1e-6 * np.max(np.abs(y)) * rng.standard_normal(T.size)
    v = verdict(T, noisy, 8.0)
    assert v.word == ("unstable" if sigma > 0 else "stable")
    assert v.growth_rate_per_s == pytest.approx(sigma, abs=1e-3)
    assert v.frequency_hz == pytest.approx(0.3, rel=1e-3)
    assert v.fit.amplitude_over_floor > 100       # the confidence says it is well above noise


@pytest.mark.parametrize("periods", [1.5, 3.0, 8.0, 20.0])
def test_windows_of_1_5_to_20_periods(periods):
    f, sigma = 0.5, -0.1
    t = np.arange(8.0, 8.0 + periods / f, 1e-3)
    v = verdict(t, modes(t, (1e-4, sigma, f, 0.7)), 8.0)
    assert v.word == "stable" and v.mode == "oscillatory"
    assert v.growth_rate_per_s == pytest.approx(sigma, rel=1e-5)
    assert v.frequency_hz == pytest.approx(f, rel=1e-6)
    assert v.fit.periods == pytest.approx(periods, rel=0.01)


def test_a_growing_swing_cut_short_by_the_window_is_undetermined_with_the_reason():
    """0.3 periods, growing by ×1.8: no evidence of anything; the reason names the periods."""
    t = np.arange(8.0, 11.0, 1e-3)
    v = verdict(t, modes(t, (1.0, 0.2, 0.1)), 8.0)
    assert v.word == "undetermined" and math.isnan(v.growth_rate_per_s)
    assert "periods" in v.reason and "--stop-time" in v.reason
    word, sentence = run_words("ok", "", v, 11.0)
    assert word == "undetermined" and v.reason in sentence


def test_a_short_window_with_a_large_growth_is_decisive():
    t = np.arange(0.0, 3.0, 1e-3)
    v = verdict(t, modes(t, (1e-4, 3.0, 0.2, 0.2)), 0.0, amplitude_limit=None)   # ×8000
    assert v.word == "unstable" and v.growth_rate_per_s == pytest.approx(3.0, rel=1e-6)


def test_nothing_moved_is_undetermined_not_stable():
    v = verdict(T, np.zeros_like(T), 8.0)
    assert v.word == "undetermined" and "nothing moved" in v.reason


def test_a_jackknife_is_judged_on_its_linear_part():
    """A growth through the linear limit to a saturation (the vehicle's limit): the window
    ends at |θ| = 1°, σ of the growth; the saturated part does not bend it."""
    t = np.arange(8.0, 40.0, 1e-3)
    grow = modes(t, (1e-4, 0.4, 0.2))
    y = np.clip(grow, -0.5, 0.5)
    v = verdict(t, y, 8.0)
    assert v.word == "unstable" and v.mode == "oscillatory"
    assert v.growth_rate_per_s == pytest.approx(0.4, rel=1e-5)
    assert v.fit.t_end_s < t[np.argmax(np.abs(y) > LINEAR_LIMIT_RAD)] + 1e-9


def test_a_long_decay_into_the_numerical_floor_keeps_its_growth_rate():
    """Over 900 s a decay at σ = −0.069 falls by e^−60 into round-off: the window ends at the
    floor, σ unchanged (issue 33, item 5)."""
    rng = np.random.default_rng(3)
    t = np.arange(8.0, 900.0, 5e-3)
    y = modes(t, (1e-3, -0.069, 0.2)) + 1e-17 * rng.standard_normal(t.size)
    v = verdict(t, y, 8.0)
    assert v.growth_rate_per_s == pytest.approx(-0.069, abs=1e-4)


def test_a_decay_with_a_tiny_undershoot_stays_non_oscillatory_at_its_real_rate():
    """ζ = 0.87: a pair of real-looking modes? No: one underdamped pair, f = 0.099 Hz, whose
    undershoot is 0.4 %; the mode is what it is, σ = −ζω_n."""
    zeta, wn = 0.87, 2 * np.pi * 0.2
    wd = wn * np.sqrt(1 - zeta ** 2)
    t = np.arange(8.0, 68.0, 1e-3)
    tau = t - 8.0
    y = np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta * wn / wd * np.sin(wd * tau))
    v = verdict(t, y, 8.0)
    assert v.word == "stable"
    assert v.growth_rate_per_s == pytest.approx(-zeta * wn, rel=1e-4)


@pytest.mark.parametrize("sigma", [0.004, -0.004])
def test_a_growth_rate_near_zero_keeps_its_word_and_is_marginal(sigma):
    t = np.linspace(8.0, 38.0, 30001)
    v = verdict(t, 1e-4 * np.exp(sigma * t) * np.sin(2 * np.pi * 0.2 * t), 8.0)
    assert v.growth_rate_per_s == pytest.approx(sigma, abs=1e-6)
    assert v.marginal and abs(sigma) < MARGINAL_PER_S and v.mode == "oscillatory"
    word, sentence = run_words("ok", "", v, 38.0)
    assert word == ("unstable" if sigma > 0 else "stable")
    assert f"marginal: |σ| < {MARGINAL_PER_S:g} 1/s" in sentence
    assert sentence.startswith(f"{word} (oscillatory): ")


def test_the_identification_is_rate_independent():
    """The full-rate trace and every 10th sample give the same modes (block means keep the
    poles): σ to 1e-6."""
    y = modes(T, (6e-5, -0.15, 0.0), (5e-5, -0.3, 0.6))
    a, b = verdict(T, y, 8.0), verdict(T[::10], y[::10], 8.0)
    assert b.growth_rate_per_s == pytest.approx(a.growth_rate_per_s, rel=1e-6)


def test_the_confidence_names_residual_window_and_floor():
    fit = identify_modes(T, modes(T, (1e-4, -0.1, 0.3)))
    c = fit.confidence()
    assert c["residual"] < 1e-6 and c["window_s"] == pytest.approx(T[-1] - T[0])
    assert c["periods"] == pytest.approx(0.3 * (T[-1] - T[0]), rel=1e-6)
    assert c["sigma_spread_per_s"] < 1e-6


def test_undetermined_cases_are_marked_in_the_growth_plot(tmp_path, monkeypatch):
    """σ of an undetermined case is NaN in memory: it is marked on the axis, not dropped."""
    from types import SimpleNamespace
    from cosim.studies.compare import report
    drawn = {}
    monkeypatch.setattr(report, "save_figure",
                        lambda fig, path, tight=True: drawn.update(fig=fig))
    rows = [dict(design="A", load="empty", speed_kmh=v, status="ok", verdict=kind,
                 growth_rate_per_s=sigma)
            for v, kind, sigma in ((30.0, "stable", -0.1), (40.0, "undetermined", float("nan")))]
    report.growth_plot(rows, [SimpleNamespace(name="A")], ["empty"], tmp_path)
    labels = [line.get_label() for line in drawn["fig"].axes[0].get_lines()]
    assert "undetermined (1)" in labels


@pytest.mark.parametrize("n", [24, 25, 57, 133, 400])
def test_the_pencils_right_factor_has_the_hankel_matrixs_singular_values_and_vectors(n):
    """The pencil takes its singular values and right vectors from R of the Hankel matrix's
    QR (no left vectors formed): those of the full SVD of the Hankel matrix itself, to
    round-off (rtol 1e-12 of the largest value; the vectors' signs are each SVD's own)."""
    from cosim.analysis.modes import right_factor
    rng = np.random.default_rng(n)
    t = np.arange(n) * 0.02
    y = (np.exp(-0.1 * t) * np.cos(2 * np.pi * 0.7 * t)
         + 0.4 * np.exp(0.05 * t) * np.cos(2 * np.pi * 1.9 * t) + 1e-4 * rng.standard_normal(n))
    hankel = np.lib.stride_tricks.sliding_window_view(y, n // 3 + 1)
    _, s_full, v_full = np.linalg.svd(np.array(hankel), full_matrices=False)
    _, s_r, v_r = np.linalg.svd(right_factor(hankel), full_matrices=False)
    np.testing.assert_allclose(s_r, s_full, rtol=0, atol=1e-12 * s_full[0])
    # the vectors of the modes' values (above the noise), each 1 % apart from its neighbours
    # (so that it is unique up to its sign)
    ratio = s_full[:-1] / s_full[1:]
    gap = np.minimum(np.r_[np.inf, ratio], np.r_[ratio, np.inf])
    unique = np.nonzero((s_full > 1e-2 * s_full[0]) & (gap > 1.01))[0]
    assert len(unique) >= 2
    signs = np.sign(np.sum(v_r[unique] * v_full[unique], axis=1))
    np.testing.assert_allclose(v_r[unique] * signs[:, None], v_full[unique], rtol=0, atol=1e-8)
