"""A page of ours in headless Chromium (Debian's /usr/bin/chromium, driven by Playwright),
with every request beyond ``file://`` refused: the reports must open offline.

Used by the browser tests and ``benchmarks/report.py``. :func:`browser_problem` says why no
browser can be started (the tests skip with that reason, never silently).
"""
from __future__ import annotations

import contextlib
import functools
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

#: Chromium's flags for a container without a display or a GPU
ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
        "--disable-background-networking", "--no-first-run", "--disable-extensions"]


def chromium_path() -> str | None:
    """Chromium's executable: $BUSCOSIM_CHROMIUM, else chromium on the PATH."""
    return os.environ.get("BUSCOSIM_CHROMIUM") or shutil.which("chromium") or \
        shutil.which("chromium-browser")


@functools.lru_cache(maxsize=1)
def browser_problem() -> str | None:
    """None when a browser can be driven here, else the reason and the fix (Chromium is
    started once to find out: a binary that lacks its libraries is a reason too)."""
    try:
        from playwright.sync_api import Error, sync_playwright
    except ImportError:
        return "playwright is not installed (pip install -e '.[test]')"
    if chromium_path() is None:
        return ("no Chromium on this machine (apt-get install chromium, as .ci/run does, or "
                "set BUSCOSIM_CHROMIUM)")
    try:
        with sync_playwright() as pw:
            pw.chromium.launch(executable_path=chromium_path(), args=ARGS).close()
    except Error as exc:
        return f"{chromium_path()} does not start: {str(exc).splitlines()[0]}"
    return None


@dataclass
class Loaded:
    """An opened page, the problems it reported and the requests refused."""

    page: object
    errors: list = field(default_factory=list)
    refused: list = field(default_factory=list)
    load_s: float = 0.0


@contextlib.contextmanager
def opened(path: Path, charts: bool = True, timeout_ms: float = 120_000):
    """Open ``path``; with ``charts`` wait until its charts are drawn
    (``document.body.dataset.chartsDrawn``). ``load_s``: from navigation to that moment."""
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium_path(), args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            loaded = Loaded(page)
            page.on("console", lambda m: loaded.errors.append(f"console: {m.text}")
                    if m.type == "error" else None)
            page.on("pageerror", lambda e: loaded.errors.append(f"page error: {e}"))

            def refuse(route):
                loaded.refused.append(route.request.url)
                route.abort()
            page.route(lambda url: not url.startswith(("file://", "data:")), refuse)
            start = time.perf_counter()
            page.goto(Path(path).resolve().as_uri(), wait_until="load", timeout=timeout_ms)
            if charts:
                page.wait_for_function("document.body.dataset.chartsDrawn !== undefined",
                                       timeout=timeout_ms)
            loaded.load_s = time.perf_counter() - start
            yield loaded
        finally:
            browser.close()
