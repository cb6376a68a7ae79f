"""The tube of ``buscosim diff`` on synthetic traces whose violations are known by
construction, and against fmpy's ``validate_signal`` with the same band.

The reference: a 0.6 Hz sine (range 2) and a unit step at 5 s, 10 s on a 1 ms grid. The
runs: the same signals on a 1 ms and a 2 ms grid with (a) a bump of 5 % of the range for
0.2 s from 3 s, (b) a 1 ms delay, (c) noise of 1e-6, and one reference column left out.
Times are built as k / 1000 so that 3 s and 5 s are samples exactly.
"""
import numpy as np
import pytest

from cosim.analysis.diff import diff_traces
from cosim.analysis.traces import Trace
from cosim.analysis.tube import Tolerance, compare_signal, evaluate, _window_extrema

STOP_MS = 10_000


def grid(step_ms: int) -> np.ndarray:
    return np.arange(0, STOP_MS + 1, step_ms) / 1000.0


def sine(t):
    return np.sin(2 * np.pi * 0.6 * t)


def step(t):
    return (t >= 5.0).astype(float)


REF_T = grid(1)
REF = {"sine": sine(REF_T), "step": step(REF_T)}


def run_signals(t, case: str) -> dict:
    """The run's signals on grid t for one case (exact, not interpolated)."""
    if case == "delay":
        return {"sine": sine(t - 1e-3), "step": step(np.round(t - 1e-3, 9))}
    out = {"sine": sine(t), "step": step(t)}
    if case == "bump":
        bump = (t >= 3.0) & (t < 3.2)
        out = {k: v + 0.05 * (2.0 if k == "sine" else 1.0) * bump for k, v in out.items()}
    if case == "noise":
        rng = np.random.default_rng(7)
        out = {k: v + 1e-6 * rng.standard_normal(len(t)) for k, v in out.items()}
    return out


# (case, dt_s) -> expected first violation of (sine, step); None: passes
EXPECTED = {("bump", 1e-3): (3.0, 3.0), ("delay", 1e-3): (None, None),
            ("noise", 1e-3): (None, None), ("delay", 0.0): (None, 5.0),
            ("noise", 0.0): (None, None), ("bump", 0.0): (3.0, 3.0)}


@pytest.mark.parametrize("step_ms", [1, 2])
@pytest.mark.parametrize("case,dt_s", sorted(EXPECTED))
def test_verdicts_and_first_violations_are_the_constructed_ones(step_ms, case, dt_s):
    t = grid(step_ms)
    run = run_signals(t, case)
    for name, expected in zip(("sine", "step"), EXPECTED[(case, dt_s)]):
        s = compare_signal(name, "", (REF_T, REF[name]), (t, run[name]), Tolerance(0.01, 0, dt_s))
        assert s.passed is (expected is None), (name, s)
        # exact: the violations begin at a sample that is a constructed instant
        assert s.first_violation_s == expected, (name, s.first_violation_s)
        if case == "bump":          # 5 % of the range is the largest deviation, rtol: floats
            assert s.max_deviation == pytest.approx(0.05 * s.reference_range, rel=1e-9)
            assert 3.0 <= s.max_deviation_at_s < 3.2


def test_a_one_ms_delay_of_a_fast_signal_needs_the_time_tolerance():
    """20 Hz: a 1 ms delay moves the value by up to 2π·20·1e-3 = 12.6 % of the amplitude,
    beyond 1 % of the range, yet within the window of ±1 ms."""
    t = grid(1)
    ref, run = np.sin(2 * np.pi * 20 * t), np.sin(2 * np.pi * 20 * (t - 1e-3))
    assert compare_signal("x", "", (t, ref), (t, run), Tolerance(0.01, 0, 1e-3)).passed
    late = compare_signal("x", "", (t, ref), (t, run), Tolerance(0.01, 0, 0.0))
    assert not late.passed and late.first_violation_s < 0.02


@pytest.mark.parametrize("step_ms", [1, 2])
@pytest.mark.parametrize("case", ["bump", "delay", "noise"])
def test_the_same_verdicts_as_fmpy_validate_signal(step_ms, case):
    """fmpy's band with the same width: resampled on the reference's own 1 ms grid
    (num = its length), dx = 3 samples (±1 ms), dy = rel. Its i_out leaves out the first
    and last instants; ours checks them (none of these cases violates there)."""
    from fmpy.util import validate_signal
    t = grid(step_ms)
    run = run_signals(t, case)
    for name in REF:
        _, _, _, i_out = validate_signal(t, run[name], REF_T.copy(), REF[name],
                                         num=len(REF_T), dx=3, dy=0.01)
        ours = compare_signal(name, "", (REF_T, REF[name]), (t, run[name]), Tolerance(0.01, 0, 1e-3))
        assert ours.passed is (not i_out.any()), (name, case)
        if i_out.any():
            assert ours.first_violation_s == t[i_out][0]


def test_a_reference_column_missing_in_the_run_fails_and_is_named():
    t = grid(2)
    ref = Trace("ref.csv", REF_T, dict(REF))
    run = Trace("run.csv", t, {"sine": sine(t), "extra": t})
    d = diff_traces(ref, run, Tolerance())
    assert [s.name for s in d.signals] == ["sine"] and d.signals[0].passed
    assert d.missing == ("step",) and d.extra == ("extra",) and not d.passed
    assert {"signal": "step", "result": "missing"} in d.as_dict()["signals"]


def test_the_window_extrema_are_those_of_the_interpolated_reference():
    """Against brute force: the interpolated reference sampled at 1e-6 s over each window
    (atol 1e-12: the brute force's own sampling is exact at the samples it hits)."""
    rng = np.random.default_rng(3)
    t_ref = np.cumsum(rng.uniform(0.5e-3, 2e-3, 400))
    y_ref = np.cumsum(rng.standard_normal(400))
    t = rng.uniform(t_ref[0], t_ref[-1], 50)
    lo, hi = _window_extrema(t_ref, y_ref, t, 3e-3)
    for k, tk in enumerate(t):
        s = np.concatenate((np.linspace(tk - 3e-3, tk + 3e-3, 6001),
                            t_ref[(t_ref >= tk - 3e-3) & (t_ref <= tk + 3e-3)]))
        y = np.interp(s, t_ref, y_ref)
        assert lo[k] == pytest.approx(y.min(), abs=1e-12)
        assert hi[k] == pytest.approx(y.max(), abs=1e-12)


def test_the_band_of_a_constant_and_of_a_zero_reference():
    t = grid(10)
    const = evaluate(t, np.full(len(t), 4.0), t, np.full(len(t), 4.03), Tolerance(0.01, 0, 0))
    assert const.band == pytest.approx(0.04) and not const.outside.any()
    zero = evaluate(t, np.zeros(len(t)), t, np.full(len(t), 0.011), Tolerance(0.01, 0, 0))
    assert zero.band == pytest.approx(0.01) and zero.outside.all()


def test_a_run_value_that_is_no_number_is_a_violation_and_reference_gaps_are_skipped():
    t = grid(1)
    run = sine(t)
    run[4000] = np.nan                                   # t = 4 s
    s = compare_signal("sine", "", (REF_T, REF["sine"]), (t, run), Tolerance())
    assert not s.passed and s.first_violation_s == 4.0 and s.max_deviation == np.inf
    gappy = REF["sine"].copy()
    gappy[2000:2005] = np.nan                            # empty cells of another tool's CSV
    assert compare_signal("sine", "", (REF_T, gappy), (t, sine(t)), Tolerance()).passed
