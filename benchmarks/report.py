"""The interactive comparison report: its size and its load time in a browser (issue 44).

``buscosim compare`` of the six joint FMUs in fmus/ with its defaults (96 cases), then
report.html opened in headless Chromium (Debian's, driven by Playwright; every request
beyond file:// refused), timed from navigation to the moment the last chart is drawn
(``document.body.dataset.chartsDrawn``), the median of three loads, each in a fresh
browser. Prints ``report_mb:`` (goal <= 12), ``report_charts:`` (how many charts),
``report_load_s:`` (goal <= 3) ``(when installed)`` — a browser and Playwright — and
``report_errors:`` (console and page errors, 0) ``(when installed)``. Quick mode: two
FMUs, one load, one speed. Needs about 1 minute beside the compare itself.
"""
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from _bench import ROOT, fmu_folder, size

JOINTS = size(("joint_A", "joint_B", "joint_Bhi", "joint_C", "joint_D", "joint_linear"),
              ("joint_A", "joint_linear"))
COMPARE_QUICK = size((), ("--speeds-kmh", "40", "--loads", "empty", "--stop-time", "18",
                          "--no-step-check"))


def main():
    sys.path.insert(0, str(ROOT))
    from tests.browser import browser_problem, opened
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmus = fmu_folder(tmp)
        r = subprocess.run([sys.executable, "-m", "cosim.cli", "compare",
                            *[fmus / f"{j}.fmu" for j in JOINTS], "--vehicle",
                            fmus / "vehicle.fmu", "--out", tmp / "cmp", "--quiet",
                            *COMPARE_QUICK], capture_output=True, text=True)
        if r.returncode not in (0, 3):
            sys.exit(f"compare failed: {r.stderr[-2000:]}")
        page = tmp / "cmp" / "report.html"
        print(f"report_mb: {page.stat().st_size / 1e6:.2f}")
        charts = page.read_text(encoding="utf-8").count('class="chart"')
        print(f"report_charts: {charts}")
        problem = browser_problem()
        if problem:
            print(f"no browser: {problem}")
            return
        loads, errors = [], 0
        for _ in range(3):
            with opened(page) as loaded:
                loads.append(loaded.load_s)
                errors += len(loaded.errors) + len(loaded.refused)
        print(f"loads in headless Chromium: {', '.join(f'{x:.2f}' for x in loads)} s")
        print(f"report_load_s: {statistics.median(loads):.2f}")
        print(f"report_errors: {errors}")


if __name__ == "__main__":
    main()
