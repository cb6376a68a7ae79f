"""Every benchmark runs: each script in benchmarks/ at its quick size (``--quick``).

A smoke run, not a timed test: it checks the exit status and that every key the script's
docstring documents (````key:````) is printed with a finite number (or True for the
``same_*`` checks of identical results). The timings of a quick run mean nothing. A key
documented "(when installed)" may be missing when that optional package is.
"""
import ast
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
SCRIPTS = sorted(p for p in BENCH.glob("*.py") if not p.name.startswith("_"))


def documented_keys(path: Path) -> tuple[list, set]:
    """(every key the docstring names, the keys it marks "(when installed)")."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    keys = re.findall(r"``([a-z][a-z_0-9]*):", doc)
    optional = set(re.findall(r"``([a-z][a-z_0-9]*):``\s*\(when installed\)", doc))
    return keys, optional


def test_every_benchmark_documents_its_keys():
    assert SCRIPTS, "no benchmarks found"
    for path in SCRIPTS:
        assert documented_keys(path)[0], f"{path.name}: its docstring names no ``key:``"


@pytest.mark.slow
@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_the_benchmark_runs_and_prints_its_keys(path, tmp_path):
    env = dict(os.environ, BUSCOSIM_BENCH_QUICK="1")
    r = subprocess.run([sys.executable, str(path), "--quick"], cwd=tmp_path, env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, f"{path.name} exit {r.returncode}:\n{r.stdout[-2000:]}\n" \
                              f"{r.stderr[-3000:]}"
    printed = dict(re.findall(r"^([a-z][a-z_0-9]*): (\S+)", r.stdout, re.M))
    keys, optional = documented_keys(path)
    for key in keys:
        if key not in printed:
            assert key in optional, f"{path.name} did not print {key}:\n{r.stdout[-2000:]}"
            continue
        value = printed[key]
        if key.startswith("same_"):
            assert value == "True", f"{path.name}: {key}: {value}"
        else:
            assert math.isfinite(float(value)), f"{path.name}: {key}: {value}"
