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


_SWALLOWED = """
import argparse, os, signal, sys, weakref
from cosim.cli import app
parse = app.build_parser


class Thing:
    pass


def in_a_weakref_callback(ref):      # our handler runs here; Python swallows what it raises
    os.kill(os.getpid(), signal.SIGINT)
    for _ in range(1000):
        pass


def build_parser():
    parser = parse()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    run = sub.choices["run"].get_default("func")

    def func(args):                   # after main() installed its handlers, before the run
        thing = Thing()
        ref = weakref.ref(thing, in_a_weakref_callback)
        del thing
        return run(args)
    sub.choices["run"].set_defaults(func=func)
    return parser


app.build_parser = build_parser
sys.exit(app.main(sys.argv[1:]))
"""


def test_an_interrupt_python_swallows_still_stops_the_run_quietly(fmu_dir, tmp_path):
    """A KeyboardInterrupt raised while Python runs a weakref callback or a __del__ is
    ignored by the interpreter ("Exception ignored in ..."; CI once hit an import's
    module-lock callback): the noted request stops the run at its first step, exit 130."""
    out = tmp_path / "s.csv"
    r = subprocess.run([sys.executable, "-c", _SWALLOWED, "run", "--quiet", "--vehicle",
                        str(fmu_dir / "vehicle.fmu"), "--joint", str(fmu_dir / "joint_A.fmu"),
                        "--stop-time", "600", "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 130, r.stderr
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr
    assert r.stderr.count("interrupted") == 1, r.stderr
    import json
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "interrupted" and side["failed_at_s"] < 10    # of 600 s
