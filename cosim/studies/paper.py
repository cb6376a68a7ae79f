"""The paper's stability-map panels (Figs. 5–15) as data, and their regeneration.

"Low"/"high" damping are not single values in the paper; we take the top of
its ranges, c = 1e4 and 1e5 N m s/rad (Table 1), and print that on each panel.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.cases import build_case, family
from ..analysis.maps import Family, MapGrid, compute, plot, write_csv
from ..master import ensure_dir

C_LOW = 1e4
C_HIGH = 1e5
_PCT = "-20%,-10%,0%,10%,20%"
_PCT10 = "-10%,-5%,0%,5%,10%"
_C_LOW_RANGE = "0,2e3,4e3,6e3,8e3,1e4"
_C_HIGH_RANGE = "0,2e4,4e4,6e4,8e4,1e5"
_BR = "0%,3%,6%,9%,12%"


@dataclass(frozen=True)
class Panel:
    """One panel: load case, base damping/stiffness and the varied parameter."""

    name: str
    caption: str
    load: str
    c: float
    vary: str
    k: float = 0.0
    highlight: str | None = None


def _pair(fig, caption, load, vary, **kw):
    return [Panel(f"fig{fig}a", caption + ", low damping", load, C_LOW, vary, **kw),
            Panel(f"fig{fig}b", caption + ", high damping", load, C_HIGH, vary, **kw)]


PANELS = [
    *_pair(5, "C1 varied, empty", "empty", "C1=" + _PCT),
    *_pair(6, "C2 varied, empty", "empty", "C2=" + _PCT),
    Panel("fig7a", "c in the low range, full load", "full", 0.0, "c=" + _C_LOW_RANGE),
    Panel("fig7b", "c in the low range, empty", "empty", 0.0, "c=" + _C_LOW_RANGE),
    Panel("fig8a", "c in the high range, full load", "full", 0.0, "c=" + _C_HIGH_RANGE),
    Panel("fig8b", "c in the high range, empty", "empty", 0.0, "c=" + _C_HIGH_RANGE),
    Panel("fig9a", "c in the high range, front empty + trailer full", "front_empty_trailer_full",
          0.0, "c=" + _C_HIGH_RANGE),
    Panel("fig9b", "b_R (fraction of l_R, l_R kept), front empty + trailer full, high damping",
          "front_empty_trailer_full", C_HIGH, "b_R_frac=" + _BR),
    *_pair(10, "b_R (fraction of l_R, l_R kept), empty", "empty", "b_R_frac=" + _BR),
    *_pair(11, "l_R varied with b_R = 0, empty", "empty", "l_R_keep_b0=" + _PCT10),
    *_pair(12, "total mass and inertias varied, full load", "full", "mass_scale=" + _PCT10),
    *_pair(13, "total mass and inertias varied, empty", "empty", "mass_scale=" + _PCT10),
    Panel("fig14a", "trailer mass and inertia varied (full ±10 %), front empty, high damping",
          "front_empty_trailer_full", C_HIGH, "trailer_mass_scale=" + _PCT10),
    Panel("fig14b", "front mass and inertia varied (full ±10 %), trailer empty, high damping",
          "front_full_trailer_empty", C_HIGH, "front_mass_scale=" + _PCT10),
    Panel("fig15a", "k in the low range, empty, low damping", "empty", C_LOW,
          "k=0,1e4,2e4,3e4,4e4", highlight="0"),
    Panel("fig15b", "k in the high range, empty, low damping", "empty", C_LOW,
          "k=0,2.5e5,5e5,7.5e5,1e6", highlight="0"),
]


def panel_family(panel: Panel) -> Family:
    base = build_case(panel.load, panel.c, panel.k)
    name, members = family(base, panel.vary)
    return Family(name, tuple(members), panel.highlight)


def make_figures(out_dir, grid: MapGrid | None = None, panels=None, progress=None) -> list[Path]:
    """Write ``<panel>.png`` and ``<panel>.csv`` for each panel; return the PNG paths."""
    out = ensure_dir(out_dir)
    grid = grid or MapGrid.from_ranges()
    written = []
    for panel in panels or PANELS:
        fam = panel_family(panel)
        result = compute(fam, grid, base=dict(fam.members).get("0%", fam.members[0][1]))
        damping = ("c varied" if fam.name == "c" else
                   f"c = {panel.c:.0e} N m s/rad ({'low' if panel.c == C_LOW else 'high'} damping: "
                   "top of the paper's range, assumed)")
        title = f"{panel.name}: {panel.caption}\nload {panel.load}, {damping}, k = {panel.k:g} N m/rad"
        write_csv([result], out / f"{panel.name}.csv")
        plot(result, out / f"{panel.name}.png", title,
             note=f"shading: {fam.name} = {_base_value(fam)}")
        written.append(out / f"{panel.name}.png")
        if progress:
            progress(panel.name)
    return written


def _base_value(fam: Family) -> str:
    values = [v for v, _ in fam.members]
    return "0%" if "0%" in values else values[0]
