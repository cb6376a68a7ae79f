"""``buscosim diff --plot DIR``: per signal a PNG (reference, tube, run, violations) and one
self-contained ``diff.html`` with the same as interactive charts and the verdict table."""
from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np

from ..analysis.diff import TraceDiff
from ..bus.plots import save_figure
from ..master import atomic_write_text, ensure_dir
from .charts import CHART_STYLE, chart_div, charts_html, envelope, layout, line, rounded

_REF, _RUN, _TUBE, _BAD = "#000000", "#0072B2", "rgba(0,114,178,0.15)", "#D55E00"
_MAX_MARKS = 400        # violation markers per chart (every one is in --json's counts)


def write_diff_outputs(diff: TraceDiff, out_dir) -> dict:
    """Write ``<signal>.png`` per compared signal and ``diff.html``; return their paths."""
    out = ensure_dir(out_dir)
    pngs, figures = {}, []
    for s in diff.signals:
        tube = diff.tubes[s.name]              # the tube the signal was judged by
        pngs[s.name] = _png(s, tube, out / f"{_file_name(s.name)}.png")
        figures.append(_figure(s, tube))
    page = out / "diff.html"
    atomic_write_text(page, _page(diff, figures, pngs))
    return {"html": page, "png": pngs}


def _file_name(signal: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in signal) or "signal"


def _title(s) -> str:
    word = "within the tube" if s.passed else f"outside from t = {s.first_violation_s:.6g} s"
    return f"{s.name}" + (f" [{s.unit}]" if s.unit else "") + f": {word}"


def _png(s, tube, path: Path) -> Path:
    """Above: reference, tube, run; below: run − reference inside the tube's bounds
    (the tube is too thin to see beside a large signal)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, dx) = plt.subplots(2, 1, figsize=(8, 5), dpi=90, sharex=True,
                                 gridspec_kw={"height_ratios": [3, 2]})
    t, bad, shade = tube.time_s, tube.outside, (0.0, 0.447, 0.698, 0.15)
    ax.fill_between(t, tube.lower, tube.upper, color=shade, lw=0, label="tube")
    ax.plot(t, tube.reference, color=_REF, lw=0.9, label="reference")
    ax.plot(t, tube.run, color=_RUN, lw=0.9, ls="--", label="run")
    dx.fill_between(t, tube.lower - tube.reference, tube.upper - tube.reference, color=shade,
                    lw=0, label="tube − reference")
    dx.plot(t, tube.run - tube.reference, color=_RUN, lw=0.9, label="run − reference")
    if bad.any():
        ax.plot(t[bad], tube.run[bad], "x", color=_BAD, ms=4, label="outside")
        dx.plot(t[bad], (tube.run - tube.reference)[bad], "x", color=_BAD, ms=4)
    unit = f" [{s.unit}]" if s.unit else ""
    ax.set_ylabel(s.name + unit)
    dx.set_ylabel("run − reference" + unit)
    dx.set_xlabel("time [s]")
    ax.set_title(_title(s), fontsize=9)
    for a in (ax, dx):
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="best")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return path


def _band(t, lower, upper, axes: str) -> list:
    """The tube as two traces, the upper filled down to the lower."""
    lo_t, lo = envelope(t, lower)
    hi_t, hi = envelope(t, upper)
    common = {"type": "scatter", "mode": "lines", "legendgroup": "tube", "hoverinfo": "skip",
              "line": {"width": 0, "color": _TUBE}, "xaxis": "x", "yaxis": axes}
    return [dict(common, x=lo_t, y=lo, name="tube", showlegend=False),
            dict(common, x=hi_t, y=hi, name="tube", fill="tonexty", fillcolor=_TUBE,
                 showlegend=axes == "y")]


def _figure(s, tube) -> dict:
    t, dev = tube.time_s, tube.run - tube.reference
    data = _band(t, tube.lower, tube.upper, "y") + [
        line(t, tube.reference, "reference", _REF),
        line(t, tube.run, "run", _RUN, line={"color": _RUN, "width": 1.3, "dash": "dash"}),
        *_band(t, tube.lower - tube.reference, tube.upper - tube.reference, "y2"),
        line(t, dev, "run − reference", _RUN, yaxis="y2", showlegend=False)]
    bad = np.flatnonzero(tube.outside)
    if len(bad):
        pick = bad[np.linspace(0, len(bad) - 1, min(len(bad), _MAX_MARKS)).astype(int)]
        marker = {"type": "scatter", "mode": "markers", "legendgroup": "outside",
                  "marker": {"symbol": "x", "color": _BAD, "size": 6},
                  "name": f"outside ({len(bad)} points)", "x": rounded(t[pick])}
        data += [dict(marker, y=rounded(tube.run[pick])),
                 dict(marker, y=rounded(dev[pick]), yaxis="y2", showlegend=False)]
    unit = f" [{s.unit}]" if s.unit else ""
    lay = layout(_title(s), "time [s]", s.name + unit, hovermode="closest")
    lay["yaxis"].update(domain=[0.42, 1.0])
    lay["yaxis2"] = {"domain": [0.0, 0.34], "title": {"text": "run − reference" + unit},
                     "zeroline": False}
    lay["xaxis"]["anchor"] = "y2"
    return {"data": data, "layout": lay}


def _row(s) -> str:
    d = s.as_dict()
    first = "—" if s.first_violation_s is None else f"{s.first_violation_s:.6g}"
    cells = [html.escape(s.name), html.escape(s.unit or ""), d["result"], first,
             f"{s.max_deviation:.4g} at {s.max_deviation_at_s:.6g} s", f"{s.band:.4g}",
             f"{100 * s.outside_fraction:.3g} %", str(s.points)]
    return f'<tr class="r-{d["result"]}">' + "".join(f"<td>{c}</td>" for c in cells) + "</tr>"


def _page(diff: TraceDiff, figures: list, pngs: dict) -> str:
    tol = diff.tolerance
    head = ("<tr><th>signal</th><th>unit</th><th>result</th><th>first violation [s]</th>"
            "<th>largest deviation</th><th>tube half-width</th><th>points outside</th>"
            "<th>points checked</th></tr>")
    rows = [_row(s) for s in diff.signals] + [
        f'<tr class="r-missing"><td>{html.escape(m)}</td><td></td><td>missing in the run</td>'
        + "<td></td>" * 5 + "</tr>" for m in diff.missing]
    word = "PASS: every signal within its tube" if diff.passed else (
        f"FAIL: {len(diff.failed)} signal(s) outside their tube"
        + (f", {len(diff.missing)} missing in the run" if diff.missing else ""))
    extra = (f"<p>Only in the run (not compared): {html.escape(', '.join(diff.extra))}</p>"
             if diff.extra else "")
    converted = "".join(f"<p>{html.escape(n)}: the run's {html.escape(a)} converted to "
                        f"{html.escape(b)}</p>" for n, a, b in diff.converted)
    charts = "\n".join(chart_div(i) for i in range(len(figures)))
    images = "".join(f'<img class="print-only" alt="{html.escape(name)}" src="data:image/png;'
                     f'base64,{base64.b64encode(path.read_bytes()).decode("ascii")}">'
                     for name, path in pngs.items())
    return (f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>diff</title><style>"
            "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
            "table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #bbb;"
            f"padding:3px 6px}}th{{background:#eee}}img{{max-width:100%}}{CHART_STYLE}</style>"
            f"</head><body>\n<h1>Trace comparison</h1>\n"
            f"<p>Reference <code>{html.escape(str(diff.reference.path))}</code>, run "
            f"<code>{html.escape(str(diff.run.path))}</code>. Tube: ±max({tol.rel:g} × the "
            f"reference's range, {tol.abs:g}) in value and ±{tol.dt_s:g} s in time "
            "(docs/commands.md, <code>buscosim diff</code>).</p>\n"
            f"<p><strong>{word}</strong></p>\n<table>{head}{''.join(rows)}</table>\n"
            f"{extra}{converted}\n{charts}\n{images}\n{charts_html(figures)}</body></html>\n")
