"""The comparison report's interactive charts (report.html): per load and speed every
design's θ(t) and joint torque over each other, and the growth rate over speed.

Each design has one colour and one legend entry for all its traces in a chart (a click hides
the design everywhere in it). The PNGs of :mod:`.report` stay for report.md and print.
"""
from __future__ import annotations

from ...bus.plots import has_value
from ..charts import colour, layout, line, rounded
from ..kernel import outcome
from ...bus.metrics import GROWTH_RATE


def _word(r: dict) -> str:
    word = outcome(r) + (" (marginal)" if r.get("marginal") and outcome(r) in ("stable",
                                                                                "unstable")
                         else "")
    sigma = r.get(GROWTH_RATE.name)
    return word + (f", σ = {sigma:+.3f} 1/s" if has_value(sigma) else "")


def overlay_charts(rows, loads, speeds, supplier=None) -> dict:
    """``overlay_<load>.png`` → one chart per speed: θ [deg] above, joint torque [kN m]
    below, every design of that case; ``supplier``: (label, load, speed) → (time_s, θ [deg],
    torque [N m] or None) of a supplier's own trace, drawn dashed in the design's colour."""
    designs = list(dict.fromkeys(r["design"] for r in rows))
    charts = {}
    for load in loads:
        figs = []
        for v in speeds:
            mine = [(designs.index(r["design"]), r) for r in rows if r["load"] == load
                    and r["speed_kmh"] == float(v) and r.get("_trace")]
            if mine:
                figs.append(_overlay(load, v, mine, supplier or {}))
        charts[f"overlay_{load}.png"] = figs
    return charts


def _overlay(load: str, v, mine, supplier: dict) -> dict:
    data = []
    for j, r in mine:
        theirs = supplier.get((r["design"], load, float(v)))
        if theirs:
            data += _supplier_traces(r["design"], colour(j), *theirs)
        t, theta = r["_trace"]
        name = f"{r['design']}: {_word(r)}"
        data.append(line(t, theta, name, colour(j), group=r["design"]))
        torque = r.get("_torque")
        if torque:
            data.append(line(t[:len(torque)], [x / 1e3 for x in torque], name, colour(j),
                             group=r["design"], yaxis="y2", showlegend=False))
    lay = layout(f"load {load}, {v:g} km/h: gust response", "time [s]", "θ [deg]",
                 hovermode="x")
    lay["yaxis"].update(domain=[0.45, 1.0])
    lay["yaxis2"] = {"domain": [0.0, 0.38], "title": {"text": "joint torque [kN m]"},
                     "zeroline": False}
    lay["xaxis"]["anchor"] = "y2"
    return {"data": data, "layout": lay, "height_px": 480}


def _supplier_traces(design: str, colour_: str, t, theta, torque) -> list:
    name, dash = f"{design}: the supplier's trace", {"color": colour_, "width": 2, "dash": "dot"}
    group = f"{design} (supplier)"
    out = [line(t, theta, name, colour_, group=group, line=dash)]
    if torque is not None:
        out.append(line(t, [x / 1e3 for x in torque], name, colour_, group=group, line=dash,
                        yaxis="y2", showlegend=False))
    return out


def growth_chart(rows, joints, loads) -> dict:
    """σ over speed, one panel per load: per design its σ (lines), V_crit of the map (a
    dashed line in its colour); the cases without a value as grey crosses at σ = 0 whose
    hover says why."""
    data, lay = [], layout("growth rate σ of θ(t) after the gust (σ > 0: grows)",
                           "speed [km/h]", "σ [1/s]", hovermode="closest")
    lows, highs = [0.0], [0.0]
    width = 1.0 / len(loads)
    for i, load in enumerate(loads):
        ax = "" if i == 0 else str(i + 1)
        lay[f"xaxis{ax}"] = {"domain": [i * width + 0.03, (i + 1) * width - 0.03],
                             "title": {"text": f"speed [km/h], load {load}"},
                             "anchor": f"y{ax}"}
        if i:
            lay[f"yaxis{ax}"] = {"anchor": f"x{ax}", "matches": "y"}
        for j, joint in enumerate(joints):
            data += _design_traces(rows, joint.name, load, j, ax, first=i == 0, bounds=(lows, highs))
        data += _no_value_traces(rows, load, ax, first=i == 0)
    span = [min(lows), max(highs)]
    for trace in data:
        if trace.get("_vcrit"):
            trace.pop("_vcrit")
            trace["y"] = rounded(span)
    lay["shapes"] = [{"type": "line", "xref": f"x{'' if i == 0 else i + 1} domain",
                      "yref": f"y{'' if i == 0 else i + 1}", "x0": 0, "x1": 1, "y0": 0, "y1": 0,
                      "line": {"color": "#444", "width": 1}} for i in range(len(loads))]
    return {"data": data, "layout": lay, "height_px": 460}


def _design_traces(rows, design: str, load: str, j: int, ax: str, first: bool,
                   bounds: tuple) -> list:
    mine = sorted((r for r in rows if r["design"] == design and r["load"] == load
                   and has_value(r.get(GROWTH_RATE.name))), key=lambda r: r["speed_kmh"])
    axes = {"xaxis": f"x{ax}", "yaxis": f"y{ax}"}
    out = []
    if mine:
        sigma = [r[GROWTH_RATE.name] for r in mine]
        bounds[0].append(min(sigma))
        bounds[1].append(max(sigma))
        out.append({"type": "scatter", "mode": "lines+markers", "name": design,
                    "legendgroup": design, "showlegend": first,
                    "x": rounded([r["speed_kmh"] for r in mine]), "y": rounded(sigma),
                    "text": [f"{design}, {load}, {r['speed_kmh']:g} km/h: {_word(r)}"
                             for r in mine], "hovertemplate": "%{text}<extra></extra>",
                    "line": {"color": colour(j), "width": 1.3}, "marker": {"size": 6},
                    **axes})
    vc = next((r.get("v_crit_kmh") for r in rows if r["design"] == design
               and r["load"] == load and r.get("v_crit_kmh") is not None), None)
    if vc is not None:
        out.append({"type": "scatter", "mode": "lines", "name": f"{design} V_crit",
                    "legendgroup": design, "showlegend": False, "x": rounded([vc, vc]),
                    "_vcrit": True, "hovertemplate": f"{design}: V_crit of the map "
                    f"{vc:.1f} km/h ({load})<extra></extra>",
                    "line": {"color": colour(j), "width": 1, "dash": "dash"}, **axes})
    return out


def _no_value_traces(rows, load: str, ax: str, first: bool) -> list:
    none = [r for r in rows if r["load"] == load and not has_value(r.get(GROWTH_RATE.name))]
    if not none:
        return []
    return [{"type": "scatter", "mode": "markers", "name": "no σ (undetermined, failed)",
             "legendgroup": "no-value", "showlegend": first,
             "x": rounded([r["speed_kmh"] for r in none]), "y": [0.0] * len(none),
             "text": [_why(r) for r in none], "hovertemplate": "%{text}<extra></extra>",
             "marker": {"symbol": "x", "color": "#777", "size": 9},
             "xaxis": f"x{ax}", "yaxis": f"y{ax}"}]


def _why(r: dict) -> str:
    reason = (r.get("verdict_reason") or r.get("error") or "")[:200]
    return f"{r['design']}, {r['speed_kmh']:g} km/h: {outcome(r)}" + (f" ({reason})" if reason
                                                                       else "")
