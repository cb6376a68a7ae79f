"""A self-contained HTML copy of a Markdown report: the plots embedded, to send as one file."""
from __future__ import annotations

import base64
import re
from pathlib import Path

from ..master import atomic_write_text

_STYLE = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4;color:#222}
table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #bbb;padding:3px 6px}
th{background:#eee}img{max-width:100%}code{background:#f4f4f4}"""


def html_report(md_path, html_path, title: str = "Joint comparison") -> Path:
    """Convert ``md_path`` (tables, images relative to it) into ``html_path``."""
    import markdown
    md_path = Path(md_path)
    body = markdown.markdown(md_path.read_text(encoding="utf-8"), extensions=["tables"])

    def embed(match):
        src = md_path.parent / match.group(1)
        if not src.is_file():
            return match.group(0)
        data = base64.b64encode(src.read_bytes()).decode("ascii")
        return f'src="data:image/png;base64,{data}"'
    body = re.sub(r'src="([^"]+\.png)"', embed, body)
    atomic_write_text(html_path, f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'>"
                                 f"<title>{title}</title><style>{_STYLE}</style></head>"
                                 f"<body>\n{body}\n</body></html>\n")
    return Path(html_path)


# a map item or an option's value (torque_nm=Mz*-1, phi*57.3): code, so that its '*' is not
# Markdown's emphasis
_CODE_TOKEN = re.compile(r"(?<![`\w*])([\w./-]*(?:[=*][\w./+-]+)+)")


def md_text(text: str) -> str:
    """Plain text (a warning, a hint) for a Markdown report: map items and ``NAME*SCALE``
    terms set as code."""
    return _CODE_TOKEN.sub(r"`\1`", text)
