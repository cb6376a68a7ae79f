"""report.html in a real browser (headless Chromium, every request beyond file:// refused):
it loads without a console or page error, the overlay zooms and a legend click hides a
design, verdict cells carry their colours, a jackknifed cell keeps its whole sentence.

The rows are synthetic (every verdict word once, known traces), the page is built by the
same code as compare's (cells, charts, html_report); the compare run's own report.html is
checked in test_compare_labels.
"""
import math

import pytest

from cosim.studies.charts import MAX_POINTS, VERDICT_COLOURS, envelope
from cosim.studies.compare.charts import growth_chart, overlay_charts
from cosim.studies.case import Joint
from cosim.studies.compare.report import _cell
from cosim.studies.report_html import html_report
from tests.browser import browser_problem, opened

SPEEDS = (40.0, 60.0, 80.0)


def _row(design, v, status, verdict, sigma, **extra):
    t = [k * 0.01 for k in range(3001)]
    theta = [0.05 * math.exp(sigma * x) * math.sin(2 * math.pi * 0.6 * x) for x in t]
    return dict(design=design, load="empty", speed_kmh=v, status=status, verdict=verdict,
                growth_rate_per_s=sigma, mode="oscillatory", frequency_hz=0.6,
                settling_time_s=None, v_crit_kmh=55.0, kind="hopf", _trace=(t, theta),
                _torque=[1e4 * x for x in theta], **extra)


ROWS = [_row("A", 40.0, "ok", "stable", -0.1),
        _row("A", 60.0, "ok", "unstable", 0.05),
        _row("A", 80.0, "terminated", "unstable", 0.324, failed_at_s=25.4),
        _row("B", 40.0, "ok", "stable", -0.2),
        _row("B", 60.0, "ok", "undetermined", float("nan"),
             verdict_reason="|θ| stayed below the floor"),
        _row("B", 80.0, "failed", None, float("nan"), error="boom")]


def _page(tmp_path):
    designs = ("A", "B")
    lines = ["# Joint comparison", "", "| design | " + " | ".join(f"{v:g} km/h" for v in SPEEDS)
             + " |", "|---|---|---|---|"]
    lines += [f"| {d} | " + " | ".join(_cell(ROWS, d, "empty", v) for v in SPEEDS) + " |"
              for d in designs]
    lines += ["", "| design | empty |", "|---|---|",
              "| A | 55.0 km/h hopf: stable / **unstable** / **jackknifed** |"]
    lines += ["", "![growth](growth_rate.png)", "", "![empty](overlay_empty.png)", ""]
    (tmp_path / "report.md").write_text("\n".join(lines))
    for name in ("growth_rate.png", "overlay_empty.png"):
        (tmp_path / name).write_bytes(b"\x89PNG\r\n\x1a\n")
    charts = overlay_charts(ROWS, ["empty"], SPEEDS)
    charts["growth_rate.png"] = [growth_chart(ROWS, [Joint(d, f"{d}.fmu") for d in designs],
                                              ["empty"])]
    return html_report(tmp_path / "report.md", tmp_path / "report.html", charts=charts)


def test_the_jackknifed_cell_keeps_its_sentence_and_cells_their_verdict_class(tmp_path):
    html = _page(tmp_path).read_text()
    assert ('<td class="v-jackknifed"><strong>jackknifed</strong> at t = 25.4 s (|θ| beyond '
            "the vehicle's limit, grew at σ = +0.324 1/s)</td>") in html
    for word in VERDICT_COLOURS:
        assert f'class="v-{word}"' in html, word
    # the summary's lists of verdicts: each word tinted, the cell itself not
    assert ('<td>55.0 km/h hopf: <span class="v-stable">stable</span> / <span '
            'class="v-unstable"><strong>unstable</strong></span> / <span class="v-jackknifed">'
            "<strong>jackknifed</strong></span></td>") in html
    assert html.count('class="chart"') == 4          # growth + one overlay per speed
    assert html.count("<script>") == 2               # Plotly once, the drawing code once


def test_a_long_trace_keeps_its_peaks_in_at_most_max_points():
    t = list(range(100_000))
    y = [0.0] * 100_000
    y[54_321] = 7.0
    x, v = envelope(t, y)
    assert len(x) <= MAX_POINTS and max(v) == 7.0 and 54_321 in x


def test_report_in_chromium_zoom_legend_colours(tmp_path):
    problem = browser_problem()
    if problem:
        pytest.skip(f"no browser test: {problem}")
    path = _page(tmp_path)
    with opened(path) as loaded:
        page = loaded.page
        assert loaded.errors == [] and loaded.refused == []
        assert page.evaluate("document.body.dataset.chartsDrawn") == "4"
        for word, (rgb_hex, _) in VERDICT_COLOURS.items():
            got = page.evaluate(f"getComputedStyle(document.querySelector('td.v-{word}'))"
                                ".backgroundColor")
            want = tuple(int(rgb_hex[i:i + 2], 16) for i in (1, 3, 5))
            assert got == "rgb(%d, %d, %d)" % want, word
        # zoom: the overlay's x range follows a relayout (what a drag-zoom sends)
        overlay = "document.getElementById('chart-1')"
        page.evaluate(f"Plotly.relayout({overlay}, {{'xaxis.range': [5, 10]}})")
        page.wait_for_function(f"{overlay}._fullLayout.xaxis.range[1] === 10")
        # a click on design A's legend entry hides both its θ and its torque trace
        page.locator("#chart-1 .legend .traces").first.click()
        page.wait_for_function(f"{overlay}.data[0].visible === 'legendonly'")
        vis = page.evaluate(f"{overlay}.data.map(t => [t.legendgroup, t.visible])")
        assert [v for g, v in vis if g == "A"] == ["legendonly", "legendonly"], vis
        assert all(v in (None, True) for g, v in vis if g == "B"), vis
        assert loaded.errors == []
