"""The kick's following of θ in chunks (cosim/analysis/follow.py; postcritical on the
compiled core) against the step by step rules it replaced: the same crossings, rates, peaks
and end, however the steps are cut."""
import math

import numpy as np
import pytest

from cosim.analysis.follow import ESCAPE_RAD, MIN_RATE_RADPS, Follow

H, T0 = 1e-3, 0.0


def _one_by_one(th_prev, t_end, crossings, ks, ths, rates):
    """The per-step loop of Shooter.kick before chunks (the reference)."""
    times, rts, peaks, peak, end = [], [], [], 0.0, None
    for k, th, rate in zip(ks, ths, rates):
        time_s = T0 + int(k) * H
        peak = max(peak, abs(th))
        if abs(th) > ESCAPE_RAD:
            end = "escaped"
            break
        if th_prev < 0.0 <= th:
            frac = -th_prev / (th - th_prev)
            times.append(time_s - H + frac * H)
            rts.append(rate)
            if len(times) > 1:
                peaks.append(peak)
            peak = 0.0
            if len(times) >= crossings:
                end = "crossings"
                break
            if rts[-1] < MIN_RATE_RADPS:
                end = "died out"
                break
        th_prev = th
        if time_s > t_end:
            end = "died out"
            break
    return times, rts, peaks, end


@pytest.mark.parametrize("growth, crossings, t_end", [
    (-0.3, 4, 60.0), (0.9, 9, 60.0), (0.05, 30, 12.5), (-3.0, 4, 60.0), (0.0, 4, 7.3)])
@pytest.mark.parametrize("seed", [1, 2])
def test_chunks_follow_like_single_steps(growth, crossings, t_end, seed):
    rng = np.random.default_rng(seed)
    ks = np.arange(1, 40001)
    t = T0 + ks * H
    ths = 0.02 * np.exp(growth * t) * np.sin(2 * math.pi * 0.2 * t + 0.3) + 1e-12 * \
        rng.standard_normal(len(t))
    rates = np.gradient(ths, H)
    ref = _one_by_one(-1e-6, t_end, crossings, ks.tolist(), ths.tolist(), rates.tolist())
    f, done, cuts = Follow(-1e-6, t_end, crossings, H), 0, rng.integers(1, 3000, 200)
    rows = np.column_stack([ks, ths, rates])
    for c in cuts:
        if f.end is not None or done >= len(rows):
            break
        done += f.feed(rows[done:done + int(c)], T0)
    assert (f.times, f.rates, f.peaks, f.end) == ref
    assert ref[3] is not None or done == len(rows)
