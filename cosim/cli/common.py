"""What every command shares: exit codes, notes and progress on stderr, list options."""
from __future__ import annotations

import argparse
import sys

from ..master import (
    ConfigError, CosimError, FmuFileError, ModelError, OutputError, UnsupportedFmuError,
    parse_quantity)

PROGRESS = {"on": True}       # set by the command line: --quiet, or not a terminal

EXIT_OK, EXIT_CONFIG, EXIT_MODEL, EXIT_OUTPUT, EXIT_INTERRUPTED = 0, 2, 3, 4, 130


def note(text: str) -> None:
    """A notice of a run on stderr: ``note: …``, or as it is when it is a warning."""
    print(text if text.startswith("warning: ") else f"note: {text}", file=sys.stderr)


def info(text: str) -> None:
    print(text, file=sys.stderr)


class Progress:
    """A tqdm bar on stderr for ``total`` items; silent with --quiet or off a terminal.

    Calling it with ``(done, total[, failed])`` moves the bar to ``done`` (with the count of
    failures); :meth:`fraction` takes
    ``(fraction, elapsed_s)`` (the master's ProgressObserver).
    """

    def __init__(self, desc: str, total: float, unit: str = "it"):
        if not (PROGRESS["on"] and sys.stderr.isatty()):
            self.bar = _NoBar(total)           # (tqdm not even imported: a faster start)
            return
        from tqdm import tqdm
        self.bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
                        dynamic_ncols=True)

    def __call__(self, done, total=None, failed=None) -> None:
        if total is not None and total != self.bar.total:   # e.g. a resumed sweep: what is left
            self.bar.total = total
        if failed:
            self.bar.set_postfix(failed=failed, refresh=False)
        self.bar.update(done - self.bar.n)
        if total is not None and done >= total:
            self.close()

    def fraction(self, fraction: float, elapsed_s: float = 0.0) -> None:
        self(round(fraction * self.bar.total, 3))

    def close(self) -> None:
        self.bar.close()


class _NoBar:
    """What :class:`Progress` uses of a tqdm bar, showing nothing."""

    def __init__(self, total):
        self.n, self.total = 0, total

    def update(self, n) -> None:
        self.n += n

    def set_postfix(self, **kwargs) -> None:
        pass

    def close(self) -> None:
        pass


def progress_bar(fraction: float, elapsed: float) -> None:
    """A progress report from another process (picklable): a line per call on a terminal."""
    if PROGRESS["on"] and sys.stderr.isatty():
        print(f"\r  {100 * fraction:5.1f} %  {elapsed:6.1f} s", end="" if fraction < 1 else "\n",
              file=sys.stderr, flush=True)


def print_fmu_log(instance: str, status: str, message: str) -> None:
    """--verbose: every FMU log message on stderr."""
    print(f"  [{instance}] {status}: {message}", file=sys.stderr)


def parse_floats(text: str, unit: str, name: str) -> list[float]:
    """``"30,40,50"`` (each with an optional unit) → floats in ``unit``."""
    return [parse_quantity(x, unit, name) for x in str(text).split(",") if x.strip()]


def check_distinct_outputs(outputs: dict) -> None:
    """Refuse two outputs of one command on one file (``{"--plot": path, ...}``, None skipped;
    a run's sidecar counts as ``--out``'s), before anything runs (ConfigError)."""
    from pathlib import Path

    from ..master import ConfigError
    seen: dict = {}
    problems = []
    for option, path in outputs.items():
        if not path:
            continue
        key = Path(path).resolve()
        if key in seen:
            problems.append(f"{seen[key]} and {option} are the same file {path}; give each "
                            "output a name of its own")
        seen.setdefault(key, option)
    if problems:
        raise ConfigError("; ".join(problems))


def check_output_folder(path, option: str = "--out") -> None:
    """Refuse, before any worker starts, an output folder that is a file or cannot be made
    (ConfigError naming the option)."""
    import os
    from pathlib import Path

    from ..master import ConfigError
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{option} {p}: is a file, not a folder; give a folder name")
    existing = next(a for a in [p, *p.resolve().parents] if a.exists())
    if not os.access(existing, os.W_OK):
        raise ConfigError(f"{option} {p}: folder {existing} is not writable")


def add_scheduler_timeout(p) -> None:
    """``--scheduler-timeout`` beside a command's ``--scheduler``."""
    p.add_argument("--scheduler-timeout", default="10", metavar="SECONDS",
                   help="give up on an unreachable --scheduler after this long (default 10 s)")


def reach_scheduler(args) -> None:
    """Reach ``--scheduler`` once before any case is planned: ConfigError (exit 2) naming the
    address and the fix when it cannot be reached."""
    if args.scheduler:
        from ..master import parse_quantity
        from ..studies.scheduler import check_scheduler
        timeout = parse_quantity(args.scheduler_timeout, "s", "--scheduler-timeout")
        info(f"reaching the Dask scheduler at {args.scheduler} (up to {timeout:g} s)")
        check_scheduler(args.scheduler, timeout)


def interrupted_study(out, total: int, what: str = "cases") -> int:
    """Ctrl-C of a study: one line with what is kept and how to resume; exit 130."""
    from pathlib import Path
    points = Path(out) / "points"
    done = len(list(points.glob("[!.]*.json"))) if points.is_dir() else 0
    info(f"interrupted: {min(done, total)} of {total} {what} finished and kept in {points}; "
         "run the same command again to resume")
    return EXIT_INTERRUPTED


def exit_code_of(func) -> int:
    """``func()``'s exit code, errors reported on stderr and mapped to theirs."""
    try:
        return func()
    except KeyboardInterrupt:
        info("interrupted")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # stdout closed by its reader (`inspect x.fmu | head`): the reader had what it
        # wanted, and every file was written before (stdout only reports), so it is no
        # failure: exit 0 as `head` users expect, nothing more printed
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except (ConfigError, FmuFileError, UnsupportedFmuError) as exc:
        info(f"error: {exc}")
        return EXIT_CONFIG
    except ModelError as exc:
        info(f"model error: {exc}")
        return EXIT_MODEL
    except OutputError as exc:
        info(f"output error: {exc}")
        return EXIT_OUTPUT
    except CosimError as exc:
        info(f"error: {exc}")
        return EXIT_CONFIG
    except Exception:                 # a bug of ours: say so, with the traceback to report
        import traceback
        traceback.print_exc()
        info("internal error: this is a bug in buscosim; please report it with the traceback "
             "above (files already written are complete)")
        return 1


def add_sandbox_options(p) -> None:
    """``--sandbox`` and ``--sandbox-allow-*`` (cosim.master.sandbox; README: Faults)."""
    p.add_argument("--sandbox", choices=("auto", "on", "off"), default=None,
                   help="confine the process that runs the FMUs (Landlock + seccomp: no "
                        "network, no programs, no files outside the run's): auto (default, "
                        "or the system file's) when an FMU was not built by buscosim, on for "
                        "every run, off for none")
    p.add_argument("--sandbox-allow-read", action="append", default=[], metavar="PATH",
                   help="a confined FMU may also read PATH (beneath it, for a folder)")
    p.add_argument("--sandbox-allow-write", action="append", default=[], metavar="PATH",
                   help="a confined FMU may also write PATH (beneath it, for a folder)")
    p.add_argument("--sandbox-allow-connect", action="append", default=[],
                   metavar="HOST:PORT", help="a confined FMU may connect to HOST:PORT "
                   "(a licence server; [::1]:PORT for IPv6)")
    p.add_argument("--sandbox-allow-exec", action="store_true", default=None,
                   help="a confined FMU may start programs")
    p.add_argument("--sandbox-memory-mb", default=None, metavar="MIB",
                   help="limit the confined process's address space (RLIMIT_AS, the "
                        "master's Python in it included: ~200 MiB); default none")


def sandbox_settings(args, base=None):
    """The sandbox settings of the command line over ``base`` (a system file's, else the
    defaults): the mode replaced, the allowances added."""
    import dataclasses
    from ..master import SandboxSettings
    base = base or SandboxSettings()
    return dataclasses.replace(
        base, mode=args.sandbox or base.mode,
        allow_read=base.allow_read + tuple(args.sandbox_allow_read),
        allow_write=base.allow_write + tuple(args.sandbox_allow_write),
        allow_connect=base.allow_connect + tuple(args.sandbox_allow_connect),
        allow_exec=base.allow_exec or bool(args.sandbox_allow_exec),
        memory_mb=base.memory_mb if args.sandbox_memory_mb is None else
        _mebibytes(args.sandbox_memory_mb))


def _mebibytes(text: str) -> float:
    """``--sandbox-memory-mb``'s value: a number of MiB (ConfigError naming the option)."""
    from ..master import ConfigError
    try:
        return float(text)
    except ValueError:
        raise ConfigError(f"--sandbox-memory-mb {text!r}: give a number of MiB, e.g. "
                          "2048") from None


class _JointOption(argparse.Action):
    """``--joint`` (the joint FMU's option in every command); ``--fmu``, its old name in
    linearize, map and characteristic, still read with a notice."""

    def __call__(self, parser, namespace, values, option_string=None):
        if option_string == "--fmu":
            note("--fmu is now --joint (the joint FMU's option in every command); --fmu "
                 "will be removed")
        setattr(namespace, self.dest, values)


def add_joint_option(p, required: bool, help_text: str) -> None:
    """The joint FMU's option: ``--joint`` (``--fmu`` kept as an old alias); ``args.fmu``."""
    p.add_argument("--joint", "--fmu", dest="fmu", metavar="JOINT.fmu", required=required,
                   action=_JointOption, help=help_text + " (--fmu: its old name)")
