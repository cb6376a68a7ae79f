"""A self-contained HTML copy of a Markdown report, to send as one file: the plots embedded,
interactive where the report hands charts for them (:mod:`cosim.studies.charts`; the PNG
stays for print and for report.md), verdict cells coloured by their verdict word."""
from __future__ import annotations

import base64
import re
from pathlib import Path

from ..master import atomic_write_text
from .charts import CHART_STYLE, VERDICT_COLOURS, chart_div, charts_html, verdict_legend

_STYLE = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4;color:#222}
table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #bbb;padding:3px 6px}
th{background:#eee}img{max-width:100%}code{background:#f4f4f4}"""

# a table cell whose text begins with a verdict word (bold or not): coloured by it
_VERDICT_CELL = re.compile(r"<td>(\s*(?:<strong>)?\s*)(" + "|".join(VERDICT_COLOURS) + r")\b")
# a verdict word in a list of them ("47.2 km/h hopf: stable / **unstable** / …"): a tinted span
_VERDICT_MARK = re.compile(r"(?<=[:/] )((?:<strong>)?(" + "|".join(VERDICT_COLOURS)
                           + r")(?: \(marginal\))?(?:</strong>)?)(?= /|\s*</td>)")
_IMAGE = re.compile(r'<p>\s*<img alt="([^"]*)" src="([^"]+\.png)"\s*/?>\s*</p>')


def html_report(md_path, html_path, title: str = "Joint comparison",
                charts: dict | None = None) -> Path:
    """Convert ``md_path`` (tables, images relative to it) into ``html_path``.

    ``charts``: PNG name (as the Markdown links it) → list of chart dicts drawn in its place;
    the PNG is then kept for print only. Every other PNG is embedded as it is."""
    import markdown
    md_path = Path(md_path)
    body = markdown.markdown(md_path.read_text(encoding="utf-8"), extensions=["tables"])
    figures: list = []

    def place(match):
        alt, name = match.group(1), match.group(2)
        src = md_path.parent / name
        img = (f'<img alt="{alt}" src="data:image/png;base64,'
               f'{base64.b64encode(src.read_bytes()).decode("ascii")}">' if src.is_file()
               else match.group(0))
        mine = (charts or {}).get(name) or []
        if not mine:
            return f"<p>{img}</p>" if src.is_file() else img
        divs = []
        for fig in mine:
            divs.append(chart_div(len(figures), fig.get("height_px", 420)))
            figures.append({"data": fig["data"], "layout": fig["layout"]})
        return "\n".join(divs) + f'\n<p class="print-only">{img}</p>'
    body = _IMAGE.sub(place, body)
    body, coloured = _VERDICT_CELL.subn(lambda m: f'<td class="v-{m.group(2)}">{m.group(1)}'
                                        f"{m.group(2)}", body)
    body, marked = _VERDICT_MARK.subn(r'<span class="v-\2">\1</span>', body)
    if coloured or marked:
        body = body.replace("</h1>", "</h1>\n" + verdict_legend(), 1)
    atomic_write_text(html_path, f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'>"
                                 f"<title>{title}</title><style>{_STYLE}\n{CHART_STYLE}"
                                 f"</style></head><body>\n{body}\n{charts_html(figures)}"
                                 "</body></html>\n")
    return Path(html_path)


def md_cell(text: str) -> str:
    """``text`` for a Markdown table cell: its ``|`` escaped (``|θ|`` would end the cell)."""
    return str(text).replace("\\|", "|").replace("|", "\\|")


# a map item or an option's value (torque_nm=Mz*-1, phi*57.3): code, so that its '*' is not
# Markdown's emphasis
_CODE_TOKEN = re.compile(r"(?<![`\w*])([\w./-]*(?:[=*][\w./+-]+)+)")


def md_text(text: str) -> str:
    """Plain text (a warning, a hint) for a Markdown report: map items and ``NAME*SCALE``
    terms set as code."""
    return _CODE_TOKEN.sub(r"`\1`", text)
