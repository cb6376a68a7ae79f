"""``--step-check``, ``--step auto`` and ``--step-tolerance`` of ``buscosim run``: what they
parse, and how their result is said (stdout) and kept (the sidecar's ``step_check``)."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from ..master import ConfigError, atomic_write_text, json_text, parse_quantity
from .common import info


def add_step_check_options(p) -> None:
    p.add_argument("--step-check", action="store_true",
                   help="also run the case at half the step and say how much each reported "
                        "number (growth rate, frequency, peak θ, peak torque) changes, with "
                        "the Richardson estimate of its h -> 0 value (docs/step-check.md)")
    p.add_argument("--step-tolerance", default="1%", metavar="REL",
                   help="the change a step check accepts, relative (default 1%%); also "
                        "--step auto's")


def step_choice(args) -> tuple[bool, bool, float]:
    """(--step auto, --step-check (or auto), the tolerance); ConfigError for what cannot be."""
    auto = str(args.step).strip().lower() == "auto"
    tol = parse_quantity(args.step_tolerance, "1", "--step-tolerance")
    problems = []
    if not 0 < tol < 1:
        problems.append(f"--step-tolerance {args.step_tolerance}: give a fraction between 0 "
                        "and 1, e.g. 1% or 0.01")
    if (auto or args.step_check) and args.system:
        problems.append("--step-check and --step auto judge the bus run: not with --system "
                        "(run the file at --step h and h/2)")
    if problems:
        raise ConfigError("; ".join(problems))
    return auto, args.step_check or auto, tol


def choose_step(opts, tol: float):
    """``--step auto``: (the options at the chosen step, its check, every check made)."""
    from ..analysis.step_check import auto_step
    h, checks, limit = auto_step(opts, tol)
    info(f"--step auto: {h * 1e3:g} ms (" + "; ".join(
        [f"{c.step_s * 1e3:g} ms: {c.sentence()}" for c in checks] + ([limit] if limit else []))
        + ")")
    return dataclasses.replace(opts, step_s=h), (checks[-1] if checks else None), checks


def keep_step_check(check, sidecar_path, checks=()) -> str:
    """Add the check to the run's sidecar (``step_check``; with ``--step auto`` also
    ``step_auto``: every check made, coarsest first); the line to say."""
    line = f"step check: {check.sentence()}"
    if sidecar_path is None or not Path(sidecar_path).is_file():
        return line
    side = json.loads(Path(sidecar_path).read_text(encoding="utf-8"))
    side["step_check"] = check.as_dict()
    if checks:
        side["step_auto"] = {"chosen_step_s": check.step_s if check.fine else None,
                             "checks": [c.as_dict() for c in checks]}
    atomic_write_text(sidecar_path, json_text(side, indent=2) + "\n")
    return line
