"""The postcritical report's interactive chart (report.html): the limit cycles over speed
(stable filled, unstable open, hover: amplitude, period, Floquet multiplier) beside the
largest safe gust (log axis), V_crit marked in both. bifurcation.png stays for report.md,
print, and the branch lines between the cycles."""
from __future__ import annotations

from ...bus.scenario import GUST_FORCE_N as PAPER_GUST_N
from ..charts import layout, rounded

_CYCLE, _GUST, _VCRIT = "#0072B2", "#009E73", "#D55E00"


def bifurcation_chart(study, summary: dict, branches, safe) -> dict:
    """One chart, two panels; ``summary``: hopf.json's content."""
    vc = summary.get("v_crit_kmh")
    data = [_cycles(branches, stable) for stable in (True, False)
            if any(b["stable"] == stable for b in branches)]
    gusts = [s for s in safe if s.get("max_safe_gust_n")]
    if gusts:
        data.append({"type": "scatter", "mode": "lines+markers", "name": "largest safe gust",
                     "x": rounded([s["speed_kmh"] for s in gusts]),
                     "y": rounded([s["max_safe_gust_n"] for s in gusts]),
                     "xaxis": "x2", "yaxis": "y2", "line": {"color": _GUST},
                     "hovertemplate": "%{x:.4g} km/h: %{y:.4g} N<extra></extra>"})
    speeds = [s["speed_kmh"] for s in safe] or list(study.speeds_kmh)
    data.append({"type": "scatter", "mode": "lines", "name": "the paper's gust, 1 kN",
                 "x": rounded([min(speeds), max(speeds)]), "y": [PAPER_GUST_N] * 2,
                 "xaxis": "x2", "yaxis": "y2", "line": {"color": "#777", "dash": "dot"}})
    lay = layout(f"{study.joint.name}, {study.load}, {study.tyre} tyres: limit cycles and "
                 "safe gusts", "speed V0 [km/h]", "cycle amplitude max|θ| [deg]",
                 hovermode="closest")
    lay["xaxis"]["domain"] = [0.0, 0.46]
    lay["xaxis2"] = {"domain": [0.56, 1.0], "anchor": "y2",
                     "title": {"text": "speed V0 [km/h]"}}
    lay["yaxis2"] = {"anchor": "x2", "type": "log",
                     "title": {"text": "largest safe gust (0.2 s) [N]"}}
    if vc is not None:
        lay["shapes"] = [{"type": "line", "xref": x, "yref": f"{y} domain", "x0": vc,
                          "x1": vc, "y0": 0, "y1": 1, "line": {"color": _VCRIT, "width": 1}}
                         for x, y in (("x", "y"), ("x2", "y2"))]
        data.append({"type": "scatter", "mode": "lines", "name": f"straight running; "
                     f"V_crit (Routh–Hurwitz) {vc:.2f} km/h", "x": rounded([min(speeds), vc,
                                                                            max(speeds)]),
                     "y": [0, 0, 0], "line": {"color": "#000", "width": 2},
                     "hovertemplate": "straight running: stable below, unstable above "
                                      f"{vc:.2f} km/h<extra></extra>"})
    return {"data": data, "layout": lay, "height_px": 480}


def _cycles(branches, stable: bool) -> dict:
    mine = [b for b in branches if b["stable"] == stable]
    word = "stable" if stable else "unstable"
    return {"type": "scatter", "mode": "markers", "name": f"{word} cycle",
            "x": rounded([b["speed_kmh"] for b in mine]),
            "y": rounded([b["amplitude_deg"] for b in mine]),
            "text": [f"{word} cycle at {b['speed_kmh']:.4g} km/h: ±{b['amplitude_deg']:.3g}°, "
                     f"period {b['period_s']:.4g} s, multiplier {b['floquet_max']:.4g}"
                     for b in mine], "hovertemplate": "%{text}<extra></extra>",
            "marker": {"color": _CYCLE if stable else "white", "size": 8,
                       "line": {"color": _CYCLE, "width": 1.5}}}
