"""``buscosim diff REF RUN``: does a run reproduce a reference trace? Signal by signal in a
tube (cosim.analysis.tube). Exit 0: every signal within; 1: a violation or a missing
signal; 2: bad input; 4: an output could not be written."""
from __future__ import annotations

import sys

from ..master import ConfigError, atomic_write_text, json_text, parse_quantity
from .common import EXIT_OK, check_output_folder, info

#: a signal outside its tube or missing in the run (as diff(1) and cmp(1) say "differ")
EXIT_DIFFERS = 1


def _tolerance(args):
    from ..analysis.tolerance import Tolerance
    problems, values = [], {}
    for name, text, unit in (("--rel", args.rel, "1"), ("--abs", args.abs, ""),
                             ("--dt", args.dt, "s")):
        try:
            values[name] = float(text) if unit == "" else parse_quantity(text, unit, name)
        except ConfigError as exc:
            problems.append(str(exc))
        except ValueError:
            problems.append(f"{name} {text!r}: not a number (give it in the signal's own "
                            "unit, e.g. 1e-4)")
    problems += [f"{name} = {value:g} must be ≥ 0 and finite" for name, value in values.items()
                 if not 0 <= value < float("inf")]
    if problems:
        raise ConfigError("diff: " + "; ".join(problems))
    return Tolerance(values["--rel"], values["--abs"], values["--dt"])


def _table(diff) -> list[str]:
    rows = [("signal", "result", "first violation [s]", "largest deviation", "at [s]",
             "tube ±")]
    for s in diff.signals:
        unit = f" {s.unit}" if s.unit else ""
        rows.append((s.name, "pass" if s.passed else "FAIL",
                     "—" if s.first_violation_s is None else f"{s.first_violation_s:.6g}",
                     f"{s.max_deviation:.4g}{unit}", f"{s.max_deviation_at_s:.6g}",
                     f"{s.band:.4g}{unit}"))
    rows += [(m, "MISSING", "(in the reference only)", "", "", "")
             for m in diff.missing]
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]


def _summary(diff) -> str:
    tol = diff.tolerance
    band = (f"(tube: ±{100 * tol.rel:g} % of the reference's range, abs {tol.abs:g}, "
            f"±{tol.dt_s * 1e3:g} ms)")
    n = len(diff.signals) + len(diff.missing)
    if diff.passed:
        return f"diff: PASS: all {n} signals within their tube {band}"
    parts = [f"{len(diff.failed)} outside their tube"] if diff.failed else []
    parts += [f"{len(diff.missing)} missing in the run"] if diff.missing else []
    first = min((s.first_violation_s for s in diff.failed), default=None)
    when = f", first at t = {first:.6g} s ({next(s.name for s in diff.failed if s.first_violation_s == first)})" \
        if first is not None else ""
    return f"diff: FAIL: {' and '.join(parts)} of {n} signals{when} {band}"


def cmd_diff(args) -> int:
    from ..analysis.diff import check_tolerance, diff_traces
    from ..analysis.traces import read_trace
    tol = _tolerance(args)
    check_tolerance(tol)
    if args.plot:
        check_output_folder(args.plot, "--plot")
    signals = [s.strip() for s in args.signals.split(",") if s.strip()] if args.signals else None
    ref = read_trace(args.reference, "reference")
    run = read_trace(args.run, "run")
    diff = diff_traces(ref, run, tol, signals)
    to_stdout = args.json == "-"
    lines = _table(diff)
    if diff.extra:
        lines.append(f"only in the run (not compared): {', '.join(diff.extra)}")
    for name, a, b in diff.converted:
        lines.append(f"{name}: the run's {a} converted to {b}")
    for line in lines:
        (info if to_stdout else print)(line)
    if args.json:
        text = json_text(diff.as_dict(), indent=1)
        if to_stdout:
            sys.stdout.write(text + "\n")
        else:
            atomic_write_text(args.json, text + "\n")
    if args.plot:
        from ..studies.diff_page import write_diff_outputs
        written = write_diff_outputs(diff, args.plot)
        info(f"plots: {len(written['png'])} PNG and {written['html']}")
    info(_summary(diff))
    return EXIT_OK if diff.passed else EXIT_DIFFERS


def add_parsers(sub) -> None:
    from ..analysis.tolerance import DEFAULT_ABS, DEFAULT_DT_S, DEFAULT_REL
    p = sub.add_parser(
        "diff", help="does a run reproduce a reference trace? every signal in a tube "
        "(exit 0 within, 1 outside or missing, 2 bad input)",
        description="Compare RUN against REF signal by signal over their common time span, "
        "columns matched by name (values converted where both files give units). A signal "
        "passes when every run sample lies in [min y_ref − w, max y_ref + w] over "
        "[t − dt, t + dt], w = max(rel × the reference's range, abs) (the tube of Modelica's "
        "csv-compare and fmpy's validate_signal). CSV (a units row or a sidecar .json "
        "allowed) or Parquet.")
    p.add_argument("reference", help="reference trace (CSV or Parquet)")
    p.add_argument("run", help="trace to check (CSV or Parquet)")
    p.add_argument("--rel", default=str(DEFAULT_REL),
                   help="value tolerance as a fraction of the reference's range "
                        f"(default {DEFAULT_REL:g}: 1 %%)")
    p.add_argument("--abs", default=str(DEFAULT_ABS),
                   help="value tolerance in the signal's unit; the larger of rel and abs "
                        f"wins (default {DEFAULT_ABS:g})")
    p.add_argument("--dt", default=str(DEFAULT_DT_S),
                   help="time tolerance, e.g. 1e-3 or '1 ms' "
                        f"(default {DEFAULT_DT_S:g} s: one step of our runs)")
    p.add_argument("--signals", default="", metavar="A,B",
                   help="compare only these columns (default: every reference column)")
    p.add_argument("--json", default="", metavar="FILE",
                   help="write the result, one object per signal, to FILE ('-': stdout, "
                        "the table then goes to stderr)")
    p.add_argument("--plot", default="", metavar="DIR",
                   help="write per signal a PNG (reference, tube, run, violations) and "
                        "diff.html (the same, interactive) to DIR")
    p.set_defaults(func=cmd_diff)
