"""Verdicts from synthetic traces with known growth rate and frequency (analytic references)."""
import numpy as np
import pytest

from cosim.analysis.verdict import verdict

T = np.arange(0.0, 30.0, 1e-3)


@pytest.mark.parametrize("sigma", [-0.2, -0.05, 0.02, 0.3])
def test_damped_or_growing_oscillation(sigma):
    f = 0.18
    y = 1e-3 * np.exp(sigma * T) * np.cos(2 * np.pi * f * T + 0.3)
    v = verdict(T, y, 2.0)
    assert v.kind == ("oscillatory" if sigma > 0 else "stable")
    # extrema of e^{σt}cos(ωt) sit off the cosine's by atan(σ/ω)/ω, the same each period:
    # σ exact to the parabola refinement (1e-3 1/s), f within 0.5 %
    assert v.growth_rate_per_s == pytest.approx(sigma, abs=1e-3)
    assert v.frequency_hz == pytest.approx(f, rel=5e-3)


def test_real_divergence_and_decay():
    assert verdict(T, 1e-4 * np.exp(0.1 * T), 2.0).kind == "divergent"
    v = verdict(T, 1e-2 * np.exp(-0.5 * T), 2.0)
    assert v.kind == "stable" and v.growth_rate_per_s == pytest.approx(-0.5, rel=1e-6)


def test_half_a_period_uses_two_extrema():
    t = np.arange(0.0, 6.0, 1e-3)
    y = np.exp(0.1 * t) * np.cos(2 * np.pi * 0.2 * t)     # extrema at 0, 2.5, 5 s
    v = verdict(t, y, 1.0)                                 # the window holds two of them
    assert v.n_extrema == 2 and v.kind == "oscillatory"
    assert v.frequency_hz == pytest.approx(0.2, rel=0.02)


def test_too_short_window_is_undetermined():
    t = np.arange(0.0, 3.0, 1e-3)
    y = np.sin(2 * np.pi * 0.2 * t)                        # one extremum, one zero crossing
    v = verdict(t, y, 0.5)
    assert v.kind == "undetermined" and np.isnan(v.growth_rate_per_s)


def test_short_window_with_large_growth_is_decisive():
    t = np.arange(0.0, 3.0, 1e-3)
    y = 1e-4 * np.exp(3.0 * t) * np.sin(2 * np.pi * 0.2 * t + 0.2)   # ×8000 in the window
    v = verdict(t, y, 0.0)
    assert v.kind == "divergent" and v.growth_rate_per_s > 1.0


def test_decayed_trace_with_noise_is_stable():
    rng = np.random.default_rng(1)
    y = 1e-3 * np.exp(-1.0 * T) * np.cos(2 * np.pi * 0.5 * T) + 1e-12 * rng.standard_normal(T.size)
    assert verdict(T, y, 2.0).kind == "stable"


def test_an_overdamped_decay_that_creeps_through_zero_is_stable_non_oscillatory():
    """Design A at -20 °C: θ falls by orders of magnitude and crosses zero once at the end
    (two real modes); it was "undetermined" (issue 24, item 3)."""
    from cosim.analysis.verdict import run_words
    t = np.linspace(8.0, 20.0, 12001)
    tau = t - 8.0
    y = np.exp(-0.5 * tau) - 0.01 * np.exp(-0.05 * tau)
    assert y[0] > 0 > y[-1]                       # one crossing, no extremum in the window
    v = verdict(t, y, 8.0)
    assert v.kind == "stable" and v.mode == "non-oscillatory" and not v.marginal
    # σ of the fast mode -0.5 1/s, bent by the slow one near the crossing: within 40 %
    assert v.growth_rate_per_s == pytest.approx(-0.5, rel=0.4)
    assert run_words("ok", "", v, 20.0)[1].startswith("stable (non-oscillatory): decay rate")


@pytest.mark.parametrize("sigma", [0.004, -0.004])
def test_a_growth_rate_near_zero_keeps_its_word_and_is_marginal(sigma):
    from cosim.analysis.verdict import MARGINAL_PER_S, run_words
    t = np.linspace(8.0, 38.0, 30001)
    v = verdict(t, np.exp(sigma * t) * np.sin(2 * np.pi * 0.2 * t), 8.0)
    assert v.growth_rate_per_s == pytest.approx(sigma, abs=1e-4)   # measured error 1e-6
    assert v.marginal and abs(sigma) < MARGINAL_PER_S and v.mode == "oscillatory"
    word, sentence = run_words("ok", "", v, 38.0)
    assert word == ("unstable" if sigma > 0 else "stable")
    assert f"marginal: |σ| < {MARGINAL_PER_S:g} 1/s" in sentence


def test_a_long_decay_into_the_numerical_floor_keeps_its_growth_rate():
    """Over 900 s a decay at σ = -0.069 1/s falls by e^-60 into round-off: the extrema there
    are noise and bent the fitted σ to -0.057 (issue 33, item 5); the floor ends the fit."""
    rng = np.random.default_rng(3)
    sigma, f = -0.069, 0.2
    t = np.arange(8.0, 900.0, 5e-3)
    y = 1e-3 * np.exp(sigma * (t - 8.0)) * np.cos(2 * np.pi * f * t)
    noisy = y + 1e-17 * rng.standard_normal(t.size)     # round-off of a 1e-3 rad signal
    short, long_ = verdict(t[t < 60.0], noisy[t < 60.0], 8.0), verdict(t, noisy, 8.0)
    # both within the parabola refinement of the extrema (1e-3 1/s, as above)
    assert short.growth_rate_per_s == pytest.approx(sigma, abs=1e-3)
    assert long_.growth_rate_per_s == pytest.approx(sigma, abs=1e-3)


def test_a_decay_with_a_tiny_undershoot_stays_non_oscillatory():
    """Extrema 0.4 % of their predecessor (ζ ≈ 0.87) are an undershoot, not an oscillation
    of 0.036 Hz: the word must not flip between neighbouring cases."""
    zeta, wn = 0.87, 2 * np.pi * 0.2
    wd = wn * np.sqrt(1 - zeta ** 2)
    t = np.arange(8.0, 68.0, 1e-3)
    tau = t - 8.0
    y = np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta * wn / wd * np.sin(wd * tau))
    ext = y[1:-1][(np.diff(y)[:-1] < 0) & (np.diff(y)[1:] >= 0)]
    assert ext.size and abs(ext[0]) / y[0] == pytest.approx(0.004, rel=0.3)  # the undershoot
    v = verdict(t, y, 8.0)
    assert v.kind == "stable" and v.mode == "non-oscillatory"
    assert v.growth_rate_per_s < -0.5                  # decays at about ζ ω_n = 1.1 1/s


def test_a_clear_damped_return_within_the_window_is_stable():
    """The cold joint's return: |θ| falls from the window's start, crosses zero once and
    swings back to 9 % (one extremum in the window): stable, σ and f of the one mode."""
    sigma, f = -0.23, 0.048
    t = np.arange(8.0, 20.0, 1e-3)
    y = 2.4e-4 * np.exp(sigma * (t - 8.0)) * np.cos(2 * np.pi * f * (t - 8.0))
    v = verdict(t, y, 8.0)
    assert v.kind == "stable" and v.mode == "oscillatory"
    # one mode fitted to the window: σ and f to the fit's convergence (rtol 1e-6 measured 1e-8)
    assert v.growth_rate_per_s == pytest.approx(sigma, rel=1e-6)
    assert v.frequency_hz == pytest.approx(f, rel=1e-6)
    # the window opening after the peak: the same mode, only the fit can tell
    late = verdict(t, y * 1.0, 9.0)
    assert late.growth_rate_per_s == pytest.approx(sigma, rel=1e-6)


def test_a_growing_swing_cut_short_by_the_window_is_not_called_stable():
    """Opening on a peak and ending just after the crossing (no extremum beyond it) is no
    evidence of decay, however small the last value."""
    t = np.arange(8.0, 11.0, 1e-3)
    y = np.exp(0.2 * (t - 8.0)) * np.cos(2 * np.pi * 0.1 * (t - 8.0))   # crosses at 10.5 s
    assert verdict(t, y, 8.0).kind == "undetermined"


def test_undetermined_cases_are_marked_in_the_growth_plot(tmp_path, monkeypatch):
    """σ of an undetermined case is NaN in memory: it is marked on the axis, not dropped."""
    from types import SimpleNamespace
    from cosim.studies.compare import report
    drawn = {}
    monkeypatch.setattr(report, "save_figure", lambda fig, path: drawn.update(fig=fig))
    rows = [dict(design="A", load="empty", speed_kmh=v, status="ok", verdict=kind,
                 growth_rate_per_s=sigma)
            for v, kind, sigma in ((30.0, "stable", -0.1), (40.0, "undetermined", float("nan")))]
    report.growth_plot(rows, [SimpleNamespace(name="A")], ["empty"], tmp_path)
    labels = [line.get_label() for line in drawn["fig"].axes[0].get_lines()]
    assert "undetermined (1)" in labels


def test_a_growth_from_far_below_the_final_amplitude_is_no_numerical_floor():
    """Extrema 1e-7 of the window's largest |θ| at its start belong to a growth, not to the
    noise a decay ends in: σ from all of them."""
    t = np.arange(8.0, 48.0, 1e-3)
    y = 1e-9 * np.exp(0.4 * (t - 8.0)) * np.cos(2 * np.pi * 0.2 * t)     # ×8.9e6
    v = verdict(t, y, 8.0)
    assert v.kind == "oscillatory" and v.n_extrema >= 15
    assert v.growth_rate_per_s == pytest.approx(0.4, abs=1e-3)
