"""A grid of small time-series panels, each with its own symmetric y-scale, drawn fast.

A matplotlib Axes costs about 70 ms to create and draw (its ticks are artists of their own):
a comparison's 90 panels took 7 s. Here the whole grid is one Axes in inch coordinates:
the panels' frames, zero lines, tick marks and traces are three line collections, and the
tick labels and titles plain texts (about 0.5 s for 90 panels).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: a panel's box inside its slot [in]: room for the y labels, the title and the x labels
_PAD_LEFT, _PAD_RIGHT, _PAD_TOP, _PAD_BOTTOM = 0.42, 0.08, 0.24, 0.22
_MARGIN_LEFT, _MARGIN_TOP, _MARGIN_BOTTOM = 0.25, 0.5, 0.3
_FONT = 6


@dataclass(frozen=True)
class Panel:
    """One panel: its title, the series ``t``, ``y`` (None: an empty panel) and its colour."""

    title: str
    t: object = None
    y: object = None
    color: str = "C0"


def nice_bound(peak: float) -> float:
    """The smallest of 1, 2, 2.5, 5 × 10^n that is ≥ ``peak`` (1 for no or a zero peak)."""
    if not (peak > 0 and math.isfinite(peak)):
        return 1.0
    e = 10.0 ** math.floor(math.log10(peak))
    return next(s * e for s in (1.0, 2.0, 2.5, 5.0, 10.0) if s * e >= peak * (1 - 1e-12))


def x_ticks(x_max: float) -> list:
    """About four ticks from 0 to ``x_max`` at a step of 1, 2, 2.5 or 5 × 10^n."""
    step = nice_bound(x_max / 4) if x_max > 0 else 1.0
    return [k * step for k in range(int(x_max / step + 1e-9) + 1)]


def draw_grid(fig, panels, xlabel: str, ylabel: str, suptitle: str) -> None:
    """Draw ``panels`` (rows of :class:`Panel`) on ``fig`` (its size sets the slots)."""
    from matplotlib.collections import LineCollection
    width, height = fig.get_size_inches()
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    rows, cols = len(panels), max(len(r) for r in panels)
    slot_w = (width - _MARGIN_LEFT) / cols
    slot_h = (height - _MARGIN_TOP - _MARGIN_BOTTOM) / rows
    x_max = max((float(np.max(p.t)) for r in panels for p in r if p.t is not None
                 and len(p.t)), default=1.0)
    frames, light, traces, colors = [], [], [], []
    for i, row in enumerate(panels):
        for j, p in enumerate(row):
            x0 = _MARGIN_LEFT + j * slot_w + _PAD_LEFT
            y1 = height - _MARGIN_TOP - i * slot_h - _PAD_TOP
            box = (x0, x0 + slot_w - _PAD_LEFT - _PAD_RIGHT,
                   y1 - (slot_h - _PAD_TOP - _PAD_BOTTOM), y1)
            _panel(ax, p, box, x_max, frames, light, traces, colors)
            if i == rows - 1 or (i + 1 < rows and j >= len(panels[i + 1])):
                _x_labels(ax, box, x_max, xlabel)
            if j == 0:
                ax.text(x0 - _PAD_LEFT + 0.02, (box[2] + box[3]) / 2, ylabel, rotation=90,
                        ha="left", va="center", fontsize=_FONT + 1)
    ax.add_collection(LineCollection(light, colors="0.85", linewidths=0.5))
    ax.add_collection(LineCollection(traces, colors=colors, linewidths=0.9))
    ax.add_collection(LineCollection(frames, colors="0.2", linewidths=0.6))
    ax.text(width / 2, height - 0.12, suptitle, ha="center", va="top", fontsize=10)


def _panel(ax, p: Panel, box, x_max, frames, light, traces, colors) -> None:
    xa, xb, ya, yb = box
    mid, half = (ya + yb) / 2, (yb - ya) / 2
    frames.append([(xa, ya), (xb, ya), (xb, yb), (xa, yb), (xa, ya)])
    ax.text((xa + xb) / 2, yb + 0.04, p.title, ha="center", va="bottom", fontsize=_FONT + 1)
    has = p.t is not None and len(p.t) > 0
    y = np.asarray(p.y, dtype=float) if has else np.zeros(0)
    finite = y[np.isfinite(y)]
    bound = nice_bound(float(np.max(np.abs(finite))) if finite.size else 0.0)
    scale = half / (1.1 * bound)
    for v, label in ((bound, f"{bound:g}"), (0.0, "0"), (-bound, f"{-bound:g}")):
        yy = mid + v * scale
        light.append([(xa, yy), (xb, yy)])
        frames.append([(xa - 0.04, yy), (xa, yy)])
        ax.text(xa - 0.06, yy, label, ha="right", va="center", fontsize=_FONT)
    for xt in x_ticks(x_max):
        xx = xa + (xb - xa) * xt / x_max
        light.append([(xx, ya), (xx, yb)])
        frames.append([(xx, ya), (xx, ya - 0.04)])
    if has:
        t = np.asarray(p.t, dtype=float)
        yy = np.clip(mid + y * scale, ya, yb)          # a non-finite value leaves a gap
        traces.append(np.column_stack([xa + (xb - xa) * t / x_max, yy]))
        colors.append(p.color)


def _x_labels(ax, box, x_max, xlabel) -> None:
    xa, xb, ya, _ = box
    for xt in x_ticks(x_max):
        ax.text(xa + (xb - xa) * xt / x_max, ya - 0.06, f"{xt:g}", ha="center", va="top",
                fontsize=_FONT)
    ax.text((xa + xb) / 2, ya - 0.16, xlabel, ha="center", va="top", fontsize=_FONT + 1)
