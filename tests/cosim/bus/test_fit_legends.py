"""fit_legends (cosim.bus.plots): a figure laid out by hand grows until its outside legends
are in the picture, and its axes keep their size and place in inches."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from cosim.bus.plots import fit_legends, legend_outside, save_figure  # noqa: E402


def _inches(fig, ax, origin=(0.0, 0.0)):
    """The axes' box in inches from ``origin`` (the first axes' lower left corner)."""
    w, h = fig.get_size_inches()
    p = ax.get_position()
    return (round(p.x0 * w - origin[0], 9), round(p.y0 * h - origin[1], 9),
            round(p.width * w, 9), round(p.height * h, 9))


def _boxes(fig, axes):
    w, h = fig.get_size_inches()
    p = axes[0].get_position()
    return [_inches(fig, a, (p.x0 * w, p.y0 * h)) for a in axes]


@pytest.mark.parametrize("below", [True, False])
def test_the_legends_are_in_the_picture_and_the_axes_stay(below, tmp_path):
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.5), dpi=90)
    for ax in axes:
        for i in range(7):
            ax.plot([0, 1], [i, i + 1], label=f"a long enough legend entry number {i}")
        legend_outside(ax, below=below, fontsize=8)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.92, bottom=0.12)
    renderer = fig.canvas.get_renderer()
    boxes = [a.get_legend().get_window_extent(renderer) for a in axes]
    w, h = fig.get_size_inches() * fig.dpi
    assert any(b.y0 < 0 for b in boxes) if below else any(b.x1 > w for b in boxes)
    before = _boxes(fig, axes)
    fit_legends(fig)
    w, h = fig.get_size_inches() * fig.dpi
    for a in axes:
        b = a.get_legend().get_window_extent(fig.canvas.get_renderer())
        assert b.x0 >= 0 and b.y0 >= 0 and b.x1 <= w and b.y1 <= h       # (pixels)
    assert _boxes(fig, axes) == before
    save_figure(fig, tmp_path / "f.png", tight=False)
    assert (tmp_path / "f.png").stat().st_size > 1000
    plt.close(fig)


def test_a_figure_whose_legend_fits_keeps_its_size():
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([0, 1], [0, 1], label="inside")
    ax.legend(loc="upper left")
    fit_legends(fig)
    assert tuple(fig.get_size_inches()) == (6.0, 4.0)
    plt.close(fig)
