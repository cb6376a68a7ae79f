"""A fast start (issue 20): the parser of every command needs neither numpy nor fmpy."""
import subprocess
import sys


def test_help_imports_neither_numpy_nor_fmpy_nor_scipy():
    code = ("import sys\nfrom cosim.cli.app import build_parser\nbuild_parser()\n"
            "print(sorted(m for m in ('numpy', 'fmpy', 'scipy', 'matplotlib', 'dask', 'tqdm') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
    full = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--help"],
                          capture_output=True, text=True, timeout=60)
    assert full.returncode == 0 and "--engine" in full.stdout
