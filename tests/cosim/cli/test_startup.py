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


def test_python_m_ends_with_our_code_after_a_handled_interrupt(tmp_path):
    """A KeyboardInterrupt (our SIGINT/SIGTERM handler) raised inside a string exec and handled
    must still end ``python -m`` with our code, not with CPython's SIGINT exit (-2)."""
    (tmp_path / "interrupted_main.py").write_text(
        "from cosim.cli import app\n"
        "def main(argv=None):\n"
        "    try:\n"
        "        exec('raise KeyboardInterrupt')\n"
        "    except KeyboardInterrupt:\n"
        "        return 130\n"
        "app.main = main\n"
        "app.entry()\n")
    r = subprocess.run([sys.executable, "-m", "interrupted_main"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 130, (r.returncode, r.stderr)
