"""The ``buscosim`` command line (argument parsing and commands only).

Importing this package is light on purpose: :func:`entry` puts the signal handlers in place
before the heavy imports (numpy, fmpy, the commands), so that a signal in the first instant
of a command ends it with exit 130 and a word, never a traceback.
"""
import signal as _signal
import sys as _sys

from ..master import exit_process as _exit_process   # light (os, sys, gc): ends the process

__all__ = ["build_parser", "entry", "main"]


def _interrupted_while_starting(signum, frame):
    _sys.stderr.write("interrupted (while starting)\n")
    _exit_process(130, hard=True)      # nothing is written yet: nothing to finish


def _interrupted_while_ending(signum, frame):
    _sys.stderr.write("interrupted (while ending)\n")
    _exit_process(130, hard=True)      # every output is written and closed


def install_early_handlers(ending: bool = False) -> None:
    """SIGINT and SIGTERM end the process with 130 until the command installs its own, and
    again once it is over (``ending``: no traceback from the last instants either)."""
    for sig in (_signal.SIGINT, _signal.SIGTERM):
        _signal.signal(sig, _interrupted_while_ending if ending else _interrupted_while_starting)


def entry() -> None:
    """Console entry point (see :func:`cosim.cli.app.entry`)."""
    install_early_handlers()
    from .app import entry as app_entry
    app_entry()


def __getattr__(name):
    if name in ("build_parser", "main"):
        from . import app
        return getattr(app, name)
    raise AttributeError(f"module 'cosim.cli' has no attribute {name!r}")
