"""The grid of small panels of the comparison's overlays (cosim.studies.panels)."""
import math

import numpy as np
import pytest

from cosim.studies.panels import Panel, draw_grid, nice_bound, x_ticks


@pytest.mark.parametrize("peak, bound", [(0.042, 0.05), (0.05, 0.05), (0.11, 0.2), (1.3, 2.0),
                                         (2.1, 2.5), (7.0, 10.0), (0.0, 1.0),
                                         (math.nan, 1.0)])
def test_the_bound_is_the_next_1_2_2p5_5_step(peak, bound):
    assert nice_bound(peak) == pytest.approx(bound, rel=1e-12)   # exact up to 10**n rounding


def test_x_ticks_start_at_zero_and_stay_within_the_range():
    assert x_ticks(30.0) == pytest.approx([0, 10, 20, 30])
    assert x_ticks(12.0) == pytest.approx([0, 5, 10])


def test_each_series_is_drawn_inside_its_own_panel_on_its_own_scale():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.linspace(0, 30, 301)
    grid = [[Panel("a", t, 0.04 * np.sin(t)), Panel("b", t, 3.0 * np.sin(t), "C1")],
            [Panel("c (no data)"), Panel("d", t, np.where(t > 20, np.nan, 1e-3 * t))]]
    fig = plt.figure(figsize=(6, 4), dpi=50)
    draw_grid(fig, grid, "time [s]", "θ [deg]", "title")
    [ax] = fig.axes
    texts = [x.get_text() for x in ax.texts]
    assert {"a", "b", "c (no data)", "d", "title"} <= set(texts)
    assert {"0.05", "-0.05", "5", "-5", "0.05"} <= set(texts)   # each panel its own bound
    traces = next(c for c in ax.collections if len(c.get_segments()) == 3
                  and len(c.get_segments()[0]) == 301).get_segments()
    frames = [s for s in ax.collections[2].get_segments() if len(s) == 5]   # closed boxes
    assert len(frames) == 4
    for seg, box in zip(traces, [frames[0], frames[1], frames[3]]):
        x, y = seg[:, 0], seg[:, 1][np.isfinite(seg[:, 1])]
        assert box[:, 0].min() <= x.min() and x.max() <= box[:, 0].max() + 1e-9
        assert box[:, 1].min() <= y.min() and y.max() <= box[:, 1].max()
        # the series fills most of its panel's height: its own scale, not a shared one
        assert np.ptp(y) > 0.4 * np.ptp(box[:, 1])
    plt.close(fig)
