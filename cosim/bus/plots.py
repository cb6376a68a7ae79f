"""Plots of bus runs: θ, yaw rate, trailer lateral acceleration and joint torque over time."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..master import atomic_path
from .interface import JOINT_TORQUE, VEHICLE, VEHICLE_THETA


MAX_POINTS = 20000


#: the bus panels: column, axis label, conversion from the column's SI unit
BUS_PANELS = ((VEHICLE_THETA, "θ [deg]", np.degrees),
              (f"{VEHICLE}.yaw_rate_radps", "yaw rate [deg/s]", np.degrees),
              (f"{VEHICLE}.ay_trailer_mps2", "a_y trailer [m/s²]", None),
              (JOINT_TORQUE, "joint torque [kN m]", lambda x: x / 1e3))
#: the most panels of a system that is not the bus (its first recorded columns)
MAX_OTHER_PANELS = 6


@dataclass
class TracePlot:
    """A figure of the main traces of one or more runs (label -> recorder dict).

    The bus panels draw the standard quantities: the joint torque is ``joint.torque_nm``
    after the joint map (resisting positive), its source named on the axis (``sources``:
    column -> text, as in the sidecar). A system without the bus's columns gets a panel per
    recorded column (the first :data:`MAX_OTHER_PANELS`), said in the title.
    """

    runs: dict = field(default_factory=dict)
    sources: dict = field(default_factory=dict)

    def panels(self) -> tuple[list, str]:
        """The panels to draw and a note for the title ('' for the bus)."""
        columns = [k for data in self.runs.values() for k in data if k != "time_s"]
        if any(key in columns for key, _, _ in BUS_PANELS):
            out = []
            for key, ylabel, fn in BUS_PANELS:
                source = self.sources.get(key, "")
                if key == JOINT_TORQUE and source and source != f"FMU variable {key}":
                    ylabel += f"\n= {source}"
                out.append((key, ylabel, fn))
            return out, ""
        names = list(dict.fromkeys(columns))
        shown = names[:MAX_OTHER_PANELS]
        note = ("" if len(names) <= MAX_OTHER_PANELS else
                f" (the first {len(shown)} of {len(names)} recorded columns)")
        return [(k, k, None) for k in shown], note

    def save(self, path, title: str) -> None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        panels, note = self.panels()
        if not panels:
            panels, note = [("time_s", "time [s]", None)], " (no recorded variable to draw)"
        fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.25 * len(panels) or 2.25),
                                 sharex=True, dpi=100, squeeze=False)
        axes = axes[:, 0]
        for label, data in self.runs.items():
            for ax, (key, ylabel, fn) in zip(axes, panels):
                if key not in data:
                    continue
                t, y = data["time_s"], data[key]
                stride = max(1, len(t) // MAX_POINTS)   # a screen shows no more; memory stays small
                t, y = t[::stride], y[::stride]
                ax.plot(t, y if fn is None else fn(y), label=label, lw=1)
                ax.set_ylabel(ylabel, fontsize=9)
                ax.grid(alpha=0.3)
        axes[0].set_title(title + note, fontsize=10)
        axes[-1].set_xlabel("time [s]")
        if len(self.runs) > 1:
            legend_outside(axes[0])
        fig.tight_layout()
        save_figure(fig, path)
        plt.close(fig)


def legend_outside(ax, below: bool = False, **kwargs) -> None:
    """The legend to the right of the axes (``below``: under them, for panels side by side),
    never over the data; :func:`save_figure` keeps it in the picture."""
    where = (dict(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2) if below else
             dict(loc="upper left", bbox_to_anchor=(1.01, 1.0)))
    ax.legend(borderaxespad=0.0, **where, **{"fontsize": 7, **kwargs})


def has_value(x) -> bool:
    """Whether a result cell holds a number to plot (None and NaN, an undetermined σ, do not:
    they are marked by :func:`mark_without_value` instead)."""
    return x is not None and bool(np.isfinite(float(x)))


def mark_without_value(ax, points) -> None:
    """Cases without a value, ``[(x, word)]`` with word 'failed' or 'undetermined', marked on
    the axes' lower edge (counted in the legend): shown as what they are, never left out."""
    for word, marker, color in (("failed", "x", "#c62828"), ("undetermined", "^", "#757575")):
        xs = [x for x, w in points if w == word]
        if xs:
            ax.plot(xs, [0.0] * len(xs), marker, ms=7, color=color, ls="none",
                    transform=ax.get_xaxis_transform(), clip_on=False,
                    label=f"{word} ({len(xs)})")


def fit_legends(fig, pad_in: float = 0.1) -> None:
    """Grow ``fig`` until the legends outside its axes (:func:`legend_outside`) are in the
    picture, ``pad_in`` [in] from its edges; every axes keeps its size, and its place
    relative to the others, in inches.

    For a figure whose margins are laid out by hand (the labels fit): what the tight box of
    :func:`save_figure` does for its legends, from their own extents, without the tight box's
    drawing of the whole figure (0.1-0.3 s of ticks and labels). Save it with ``tight=False``.
    """
    renderer = fig.canvas.get_renderer()
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None] + fig.legends
    if not legends:
        return
    width, height = fig.get_size_inches()
    boxes = [leg.get_window_extent(renderer) for leg in legends]
    dpi = fig.dpi
    left = max(0.0, pad_in - min(b.x0 for b in boxes) / dpi)
    below = max(0.0, pad_in - min(b.y0 for b in boxes) / dpi)
    right = max(0.0, max(b.x1 for b in boxes) / dpi + pad_in - width)
    above = max(0.0, max(b.y1 for b in boxes) / dpi + pad_in - height)
    if left == below == right == above == 0.0:
        return
    places = [(a, a.get_position()) for a in fig.axes]
    w, h = width + left + right, height + below + above
    fig.set_size_inches(w, h)
    for a, p in places:              # the same size, moved by the margins added
        a.set_position([(p.x0 * width + left) / w, (p.y0 * height + below) / h,
                        p.width * width / w, p.height * height / h])


def save_figure(fig, path, tight: bool = True) -> None:
    """Write ``fig`` to ``path`` atomically, legends outside the axes included (``tight``;
    a figure of many panels laid out by hand saves without: the tight box costs a drawing)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight" if tight else None)
