"""Plots of bus runs: θ, yaw rate, trailer lateral acceleration and joint torque over time."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..master import atomic_path
from .interface import JOINT, VEHICLE


MAX_POINTS = 20000


@dataclass
class TracePlot:
    """A figure of the main traces of one or more runs (label -> recorder dict)."""

    runs: dict = field(default_factory=dict)

    def save(self, path, title: str) -> None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        panels = ((f"{VEHICLE}.theta_rad", "θ [deg]", np.degrees),
                  (f"{VEHICLE}.yaw_rate_radps", "yaw rate [deg/s]", np.degrees),
                  (f"{VEHICLE}.ay_trailer_mps2", "a_y trailer [m/s²]", None),
                  ("joint_torque", "joint torque [kN m]", lambda x: x / 1e3))
        fig, axes = plt.subplots(len(panels), 1, figsize=(9, 9), sharex=True, dpi=100)
        for label, data in self.runs.items():
            for ax, (key, ylabel, fn) in zip(axes, panels):
                col = _find(data, key)
                if col is None:
                    continue
                t, y = data["time_s"], data[col]
                stride = max(1, len(t) // MAX_POINTS)   # a screen shows no more; memory stays small
                t, y = t[::stride], y[::stride]
                ax.plot(t, y if fn is None else fn(y), label=label, lw=1)
                ax.set_ylabel(ylabel)
                ax.grid(alpha=0.3)
        axes[0].set_title(title, fontsize=10)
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


def mark_without_value(ax, points) -> None:
    """Cases without a value, ``[(x, word)]`` with word 'failed' or 'undetermined', marked on
    the axes' lower edge (counted in the legend): shown as what they are, never left out."""
    for word, marker, color in (("failed", "x", "#c62828"), ("undetermined", "^", "#757575")):
        xs = [x for x, w in points if w == word]
        if xs:
            ax.plot(xs, [0.0] * len(xs), marker, ms=7, color=color, ls="none",
                    transform=ax.get_xaxis_transform(), clip_on=False,
                    label=f"{word} ({len(xs)})")


def save_figure(fig, path, tight: bool = True) -> None:
    """Write ``fig`` to ``path`` atomically, legends outside the axes included (``tight``;
    a figure of many panels laid out by hand saves without: the tight box costs a drawing)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", bbox_inches="tight" if tight else None)


def _find(data: dict, key: str):
    if key in data:
        return key
    if key == "joint_torque":
        return next((k for k in data if k.startswith(f"{JOINT}.")), None)
    return None
