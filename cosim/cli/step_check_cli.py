"""``--step-check``, ``--step auto`` and ``--step-tolerance`` of ``buscosim run``: the options
and what they parse (the check itself is made by the run, before its sidecar is written:
:func:`cosim.analysis.verdict_run.run_with_verdict`)."""
from __future__ import annotations

from ..master import ConfigError, parse_quantity


def add_step_check_options(p) -> None:
    p.add_argument("--step-check", action="store_true",
                   help="also run the case at half the step and say how much each reported "
                        "number (growth rate, frequency, peak θ, peak torque) changes, with "
                        "the Richardson estimate of its h -> 0 value (docs/step-check.md)")
    p.add_argument("--step-tolerance", default="1%", metavar="REL",
                   help="the change a step check accepts, relative (default 1%%); also "
                        "--step auto's")


def is_auto(args) -> bool:
    return str(args.step).strip().lower() == "auto"


def given_step_s(args) -> float | None:
    """``--step`` in seconds: the one parse of it (None: not given, or ``auto``: the run
    chooses its step, starting at 1 ms)."""
    if args.step is None or is_auto(args):
        return None
    return parse_quantity(args.step, "s", "--step")


def step_choice(args) -> tuple[bool, bool, float]:
    """(--step auto, --step-check (or auto), the tolerance); ConfigError for what cannot be."""
    auto = is_auto(args)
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
