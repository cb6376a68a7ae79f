"""What every command shares: exit codes, notes and progress on stderr, list options."""
from __future__ import annotations

import sys

from ..master.units import parse_quantity

EXIT_OK, EXIT_CONFIG, EXIT_MODEL, EXIT_OUTPUT, EXIT_INTERRUPTED = 0, 2, 3, 4, 130


def note(text: str) -> None:
    print(f"note: {text}", file=sys.stderr)


def info(text: str) -> None:
    print(text, file=sys.stderr)


def progress_bar(fraction: float, elapsed: float) -> None:
    """A one-line bar with the elapsed time and an estimate of the rest (module level: picklable)."""
    eta = elapsed / fraction - elapsed if fraction > 0 else float("nan")
    bar = "#" * int(30 * fraction)
    print(f"\r  [{bar:30s}] {100 * fraction:5.1f} %  {elapsed:6.1f} s, eta {eta:5.1f} s",
          end="" if fraction < 1 else "\n", file=sys.stderr, flush=True)


def case_counter(done: int, total: int) -> None:
    print(f"\r  {done}/{total} cases", end="" if done < total else "\n", file=sys.stderr,
          flush=True)


def parse_floats(text: str, unit: str, name: str) -> list[float]:
    """``"30,40,50"`` (each with an optional unit) → floats in ``unit``."""
    return [parse_quantity(x, unit, name) for x in str(text).split(",") if x.strip()]
