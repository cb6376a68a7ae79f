"""The ``buscosim`` command line: the parser, error → exit-code mapping and the console entry.

Exit codes: 0 ok, 2 configuration/FMU error, 3 model error, 4 output error,
130 interrupted. This package is the only place that prints or exits.
"""
from __future__ import annotations

import argparse
import signal
import sys

from .._version import __version__
from . import analysis_cmds, bus_cmds, diff_cmd, install_early_handlers, postcritical_cmd, \
    study_cmds
from .common import EXIT_INTERRUPTED, PROGRESS, exit_code_of, info, print_fmu_log

DESCRIPTION = ("Stability analysis and FMI 2.0/3.0 co-simulation (Co-Simulation and Model "
               "Exchange FMUs) of pusher articulated buses with hydraulic articulation joints.")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """One default per option: none when the help states it, when the option is required,
    or when there is none to state (None, empty, False)."""

    def _get_help_string(self, action) -> str:
        text = action.help or ""
        default = action.default
        if "default" in text.lower() or action.required or default in (None, "", False, []) \
                or default is argparse.SUPPRESS or not action.option_strings:
            return text
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="buscosim", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"buscosim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    bus_cmds.add_parsers(sub)
    study_cmds.add_parsers(sub)
    analysis_cmds.add_parsers(sub)
    postcritical_cmd.add_parsers(sub)
    diff_cmd.add_parsers(sub)
    for p in sub.choices.values():      # every command: defaults in --help, --quiet, --verbose
        p.formatter_class = _HelpFormatter
        p.add_argument("--quiet", action="store_true", help="no progress bar")
        p.add_argument("--verbose", action="store_true", help="print every FMU log message")
        p.add_argument("--accept-problems", action="store_true",
                       help="run FMUs whose model description fails validation in ways the "
                            "master can live with (each problem is named in the notices and "
                            "the sidecar)")
    return parser


def _interrupt(signum, frame):
    """Ctrl-C / SIGTERM: a running co-simulation stops after its current step; anything else
    is interrupted at once.

    The request is noted first: a KeyboardInterrupt raised while Python runs a weakref
    callback or a ``__del__`` (an import's module-lock callback, measured once in CI) is
    swallowed by the interpreter, and the noted request then stops the next run at its
    first step and the command with exit 130 (:func:`_unraisable` keeps it quiet)."""
    from ..master.process import request_stop
    if not request_stop():                     # no run stepping: interrupt at once
        raise KeyboardInterrupt


def _unraisable(unraisable) -> None:
    """``sys.unraisablehook``: a swallowed KeyboardInterrupt of :func:`_interrupt` is
    carried by the noted request, not printed as a traceback; anything else as Python does."""
    if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
        return
    sys.__unraisablehook__(unraisable)


def main(argv=None) -> int:
    """Run one command; return its exit code (errors are reported on stderr)."""
    args = build_parser().parse_args(argv)
    from ..master.process import (ACCEPT_ENV, clear_stop_request,  # after --help: it
                                  send_fmu_log_to, stop_requested)  # needs none
    PROGRESS["on"] = not args.quiet
    clear_stop_request()                 # (main may be called again in a process)
    signal.signal(signal.SIGTERM, _interrupt)      # SIGTERM ends a command like Ctrl-C
    signal.signal(signal.SIGINT, _interrupt)       # also when started ignoring it
    sys.unraisablehook = _unraisable
    if args.verbose:
        send_fmu_log_to(print_fmu_log)
    if args.accept_problems:              # also for the workers this command starts
        import os
        os.environ[ACCEPT_ENV] = "1"
    rc = exit_code_of(lambda: args.func(args))
    if stop_requested() and rc != EXIT_INTERRUPTED:   # (130: said already)
        info("interrupted")                    # a run stopped early: the command too
        return EXIT_INTERRUPTED
    return rc


def entry() -> None:
    """Console entry point: :func:`main`, then the process ends through the PythonFMU rules,
    without the interpreter's teardown (every output is written and closed by then)."""
    from ..master import exit_process
    from ..master.process import abandoned_calls
    code = EXIT_INTERRUPTED
    try:
        code = main()
        install_early_handlers(ending=True)
    except KeyboardInterrupt:   # a signal in the instant between the command's end and the
        install_early_handlers(ending=True)          # handlers' swap: every output is written
        sys.stderr.write("interrupted (while ending)\n")
        code = EXIT_INTERRUPTED
    _forget_handled_interrupt()
    exit_process(code, hard=bool(abandoned_calls()), teardown=False)


def _forget_handled_interrupt() -> None:
    """Let ``python -m cosim.cli`` end with our exit code after a handled Ctrl-C/SIGTERM.

    CPython marks a KeyboardInterrupt that leaves code run by a string ``exec`` (dataclasses
    and namedtuple make their methods so) as unhandled even when a caller catches it, and
    under ``-m`` it then ends the process by SIGINT, exit -2 whatever the code (``Py_RunMain``
    in CPython's Modules/main.c). Every string exec clears that mark first: an empty one here.
    """
    exec("")
