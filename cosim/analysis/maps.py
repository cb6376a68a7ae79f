"""Stability-map families: thresholds of several cases on one V0 × C3 map, CSV and plot."""
from __future__ import annotations

import io
from dataclasses import dataclass, field

import numpy as np

from ..bus.plots import legend_outside, save_figure
from ..master import atomic_write_text
from .stability import DIVERGENCE, HOPF, KIND_NAMES, MapCase, classify_grid, thresholds

C3_TABLE1 = 152e3
CSV_HEADER = "family,value,c3_n_per_rad,v_crit_kmh,kind"


@dataclass(frozen=True)
class MapGrid:
    """Scan grid: speeds [km/h] (ascending, > 0) and trailer cornering stiffnesses [N/rad]."""

    v_kmh: np.ndarray
    c3_n_per_rad: np.ndarray

    @classmethod
    def from_ranges(cls, v=(0.0, 150.0, 301), c3=(50e3, 300e3, 251)) -> "MapGrid":
        v_kmh = np.linspace(*v[:2], int(v[2]))
        return cls(v_kmh[v_kmh > 0.5], np.linspace(*c3[:2], int(c3[2])))


@dataclass(frozen=True)
class Family:
    """Cases that differ in one parameter, e.g. C1 = -20 % … +20 %."""

    name: str
    members: tuple            # ((value_text, MapCase), ...)
    highlight: str | None = None  # value drawn thicker (e.g. k = 0 in Fig. 15)


@dataclass(frozen=True)
class MapResult:
    family: Family
    base: MapCase
    grid: MapGrid
    curves: dict = field(default_factory=dict)   # value_text -> Threshold


def compute(family: Family, grid: MapGrid, base: MapCase | None = None) -> MapResult:
    """Threshold curves of every family member."""
    curves = {val: thresholds(case, grid.v_kmh, grid.c3_n_per_rad) for val, case in family.members}
    return MapResult(family, base or family.members[0][1], grid, curves)


def csv_text(results) -> str:
    """Long-format thresholds, one row per threshold point (see :data:`CSV_HEADER`)."""
    out = io.StringIO()
    out.write(CSV_HEADER + "\n")
    for res in results:
        for val, th in res.curves.items():
            for c3, v, kind in zip(th.c3_n_per_rad, th.v_kmh, th.kind):
                out.write(f"{res.family.name},{val},{c3:.6g},{v:.4f},{KIND_NAMES[int(kind)]}\n")
    return out.getvalue()


def write_csv(results, path) -> None:
    atomic_write_text(path, csv_text(results))


def _legend(result: MapResult, value: str) -> str:
    """``k = 1e4 N*m/rad``; for a map without a family, the case's c and k."""
    name = result.family.name
    if name == "base":
        return f"c = {result.base.c:g} N m s/rad, k = {result.base.k:g} N m/rad"
    from .cases import unit_of
    try:
        unit = unit_of(name)
    except ValueError:
        unit = ""
    text = str(value).strip()
    relative = text.endswith("%") or any(ch.isalpha() for ch in text.replace("e", ""))
    return f"{name} = {text}" + (f" {unit}" if unit and not relative else "")


def plot(result: MapResult, path, title: str, note: str = "") -> None:
    """Draw the map: unstable region of the base case shaded by kind, family thresholds on top."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    g = result.grid
    kinds = classify_grid(result.base, g.v_kmh, g.c3_n_per_rad)
    fig, ax = plt.subplots(figsize=(10, 6), dpi=110)
    ax.pcolormesh(g.v_kmh, g.c3_n_per_rad / 1e3, kinds.T, shading="nearest", vmin=0, vmax=2,
                  cmap=ListedColormap(["white", "#fde0c5", "#cfe3f5"]), rasterized=True)
    colors = plt.cm.viridis(np.linspace(0, 0.9, max(len(result.curves), 1)))
    for color, (val, th) in zip(colors, result.curves.items()):
        bold = val == result.family.highlight
        color = "red" if bold else color
        for kind, marker, size in ((HOPF, "o", 5), (DIVERGENCE, "x", 14)):
            sel = th.kind == kind
            if sel.any():
                ax.scatter(th.v_kmh[sel], th.c3_n_per_rad[sel] / 1e3, s=size * (2 if bold else 1),
                           marker=marker, color=color, linewidths=1.0,
                           label=f"{_legend(result, val)} ({KIND_NAMES[kind]})")
    ax.axhline(C3_TABLE1 / 1e3, color="black", ls="--", lw=2, label="C3 = 152 kN/rad (Table 1)")
    ax.set_xlim(0, g.v_kmh.max())
    ax.set_ylim(g.c3_n_per_rad.min() / 1e3, g.c3_n_per_rad.max() / 1e3)
    ax.set_xlabel("V0 [km/h]")
    ax.set_ylabel("C3 [kN/rad]")
    ax.set_title(title, fontsize=10)
    shading = "shaded (base case): orange = unstable oscillatory (Hopf), blue = divergent"
    ax.text(0.0, -0.09, shading + (("\n" + note) if note else ""), transform=ax.transAxes,
            fontsize=7, va="top")                     # below the axes, never on the curves
    legend_outside(ax, fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
