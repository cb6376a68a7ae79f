"""Interactive charts in a self-contained HTML page: plotly.js inlined once.

A chart is a plain dict ``{"data": [...], "layout": {...}}`` in Plotly's JSON schema, built
by the report modules with the helpers here. :func:`charts_html` turns the charts of a page
into the HTML that draws them: one ``<div>`` each, the figures as one JSON block, Plotly's
script once and a few lines that draw every chart and then set
``document.body.dataset.chartsDrawn`` to their count (what the browser tests and the load
benchmark wait for). The page needs no request beyond its own file (mail, an intranet
without a CDN).

Numbers are rounded to 5 significant digits (a trace is read by eye here; the exact values
are in the CSV files) and a long series is reduced to the minimum and maximum of each of
≤ :data:`MAX_POINTS` // 2 bins, so that a peak keeps its height (a plain stride would
drop it).
"""
from __future__ import annotations

import html
import json
import math
from pathlib import Path

import numpy as np

#: the most points of one series in a chart
MAX_POINTS = 1000

#: Okabe & Ito's colour-blind-safe palette (blue, vermillion, bluish green, orange, reddish
#: purple, sky blue, yellow, black): one colour per design, in the order given
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#F0E442",
           "#000000")

#: the verdict cells' background tints (from the same palette) and their legend
VERDICT_COLOURS = {
    "stable": ("#d4e6f4", "stable (blue)"),
    "unstable": ("#f7d5bf", "unstable (vermillion)"),
    "jackknifed": ("#e8a47f", "jackknifed (strong vermillion)"),
    "undetermined": ("#f6efb8", "undetermined (yellow): no verdict from this trace"),
    "failed": ("#e6cfe0", "failed (purple): the run failed"),
}

CHART_STYLE = """.chart{width:100%;height:420px}.print-only{display:none}
.v-stable{background:#d4e6f4}.v-unstable{background:#f7d5bf}.v-jackknifed{background:#e8a47f}
.v-undetermined{background:#f6efb8}.v-failed{background:#e6cfe0}
.r-pass{background:#d4e6f4}.r-fail,.r-missing{background:#f7d5bf}
td span[class^="v-"]{padding:0 3px}.legend span{display:inline-block;padding:1px 8px;margin:0 4px 4px 0;border:1px solid #bbb}
@media print{.chart{display:none}.print-only{display:block}}"""

_DRAW = """(function(){const figs=JSON.parse(document.getElementById('chart-data').textContent);
const cfg={responsive:true,displaylogo:false};
Promise.all(figs.map((f,i)=>Plotly.newPlot('chart-'+i,f.data,f.layout,cfg))).then(()=>{
document.body.dataset.chartsDrawn=String(figs.length);});})();"""


def colour(i: int) -> str:
    """The i-th design's colour."""
    return PALETTE[i % len(PALETTE)]


def rounded(values) -> list:
    """5 significant digits, the numbers of ``float(f"{x:.5g}")``; NaN and ±inf as null
    (JSON has neither).

    In numpy (a compare report rounds about 400 000 numbers): ``x`` times ``10^k`` to the
    nearest integer ``m`` of five digits, then ``m / 10^k``, which IEEE division rounds to
    the double nearest the decimal, as ``float`` of the text does. The product is off by at
    most 1e-11: where that could flip the rounding (a half within 1e-9, or a power of ten
    misjudged by ``log10``), and for ``10^k`` not exact (|k| > 22), the text's way is taken.
    """
    x = np.asarray(values, dtype=float).ravel()
    finite = np.isfinite(x)
    out = np.where(finite, x, 0.0)                # zeros are their own rounding (±0)
    mag = np.abs(out)
    with np.errstate(all="ignore"):               # (|k| > 22: taken the text's way)
        k = 4 - np.floor(np.log10(np.where(mag > 0, mag, 1.0)))
        scale = 10.0 ** np.abs(k)
        up = k >= 0
        f = np.where(up, out * scale, out / scale)
        m, af = np.rint(f), np.abs(f)
        doubt = (mag > 0) & ((np.abs(af - np.trunc(af) - 0.5) < 1e-9)
                             | (af < 1e4) | (af >= 1e5) | (np.abs(k) > 22))
        out = np.where(mag > 0, np.where(up, m / scale, m * scale), out)
    listed = out.tolist()
    for i in np.nonzero(doubt & finite)[0].tolist():
        listed[i] = float(f"{x[i]:.5g}")
    for i in np.nonzero(~finite)[0].tolist():
        listed[i] = None
    return listed


def envelope(t, y, max_points: int = MAX_POINTS) -> tuple[list, list]:
    """(t, y) with at most ``max_points`` points: per bin its minimum and maximum, in time
    order, so that peaks and the band of a fast oscillation are kept (NaN never chosen
    while a bin holds a number)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    n = len(t)
    if n <= max_points:
        return rounded(t), rounded(y)
    size = -(-n // (max_points // 2))                 # samples per bin, the last shorter
    bins = -(-n // size)
    padded = np.full(bins * size, np.nan)
    padded[:n] = y
    block = padded.reshape(bins, size)
    finite = np.isfinite(block)
    lo = np.argmin(np.where(finite, block, np.inf), axis=1)
    hi = np.argmax(np.where(finite, block, -np.inf), axis=1)
    start = np.arange(bins) * size
    keep = np.unique(np.concatenate((start + lo, start + hi)))
    keep = keep[keep < n]
    return rounded(t[keep]), rounded(y[keep])


def line(t, y, name: str, colour_: str, group: str | None = None, **extra) -> dict:
    """A line trace (decimated by :func:`envelope`); ``group`` ties traces to one legend
    entry (a click hides all of them)."""
    x, v = envelope(t, y)
    trace = {"type": "scatter", "mode": "lines", "x": x, "y": v, "name": name,
             "line": {"color": colour_, "width": 1.3},
             "hovertemplate": f"{html.escape(name)}<br>%{{x:.4g}}, %{{y:.5g}}<extra></extra>"}
    if group is not None:
        trace["legendgroup"] = group
    trace.update(extra)
    return trace


def layout(title: str, x_title: str, y_title: str, **extra) -> dict:
    """A chart's layout: title, axis titles, zoom on x and y, hover on the nearest x."""
    base = {"title": {"text": title, "font": {"size": 14}}, "hovermode": "x unified",
            "xaxis": {"title": {"text": x_title}, "zeroline": False},
            "yaxis": {"title": {"text": y_title}, "zeroline": False},
            "margin": {"l": 70, "r": 20, "t": 50, "b": 50}}
    base.update(extra)
    return base


def chart_div(index: int, height_px: int = 420) -> str:
    """The placeholder of the page's ``index``-th chart."""
    return f'<div class="chart" id="chart-{index}" style="height:{height_px}px"></div>'


def charts_html(figures: list) -> str:
    """The figures' JSON, Plotly's script (inlined) and the drawing code: put it once,
    at the end of the page's body, after every :func:`chart_div`."""
    if not figures:
        return ""
    data = json.dumps(figures, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return (f'<script type="application/json" id="chart-data">{data}</script>\n'
            f"<script>{plotly_js()}</script>\n<script>{_DRAW}</script>\n")


def plotly_js() -> str:
    """plotly.js's basic bundle (scatter, bar, pie), vendored: assets/README.md says which
    and why."""
    return (Path(__file__).parent / "assets" / "plotly-basic.min.js").read_text(encoding="utf-8")


def verdict_legend() -> str:
    """The legend of the verdict cells' colours (the word stays in every cell)."""
    spans = "".join(f'<span class="v-{k}">{html.escape(text)}</span>'
                    for k, (_, text) in VERDICT_COLOURS.items())
    return f'<p class="legend">Verdict cells: {spans}</p>'
