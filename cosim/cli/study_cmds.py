"""Commands of the studies: paper-figures, paper-claims, paper-manoeuvres, compare."""
from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

from ..master import parse_quantity
from ..studies.defaults import TRACE_DECIMATION
from .common import EXIT_MODEL, EXIT_OK, Progress, check_output_folder, info, \
    add_sandbox_options, add_scheduler_timeout, interrupted_study, parse_floats, \
    reach_scheduler, sandbox_settings


def cmd_paper_figures(args) -> int:
    from ..studies.paper import make_figures
    bar = Progress("paper figures", 22, "panel")
    paths = make_figures(args.out, progress=lambda name: bar(bar.bar.n + 1))
    bar.close()
    print(f"{len(paths)} panels written to {args.out}")
    return EXIT_OK


def cmd_paper_claims(args) -> int:
    from ..master import atomic_write_text
    from ..studies.claims import evaluate_claims, format_claims
    text = format_claims(evaluate_claims())
    print(text)
    if args.out:
        atomic_write_text(args.out, text + "\n")
    return EXIT_OK


def cmd_paper_manoeuvres(args) -> int:
    from ..studies.manoeuvres import run_all
    rows = run_all(args.fmus, args.out, args.jobs, progress=Progress("manoeuvres", 3, "case"))
    print((Path(args.out) / "verdicts.txt").read_text(), end="")
    return EXIT_OK if all(r["status"] == "ok" for r in rows) else EXIT_MODEL


def cmd_compare(args) -> int:
    from ..bus.system import bus_fmu_info
    from ..studies.compare import run_compare
    from ..studies.compare.cases import CompareStudy, make_joints
    from ..studies.kernel import outcome
    from ..studies.provenance import torque_warnings
    joints = make_joints(args.fmus, args.joint_map_for, args.param + args.param_for, args.label)
    study = CompareStudy(joints, tuple(x.strip() for x in args.loads.split(",") if x.strip()),
                         tuple(parse_floats(args.speeds_kmh, "km/h", "--speeds-kmh")),
                         args.vehicle, parse_quantity(args.stop_time, "s", "--stop-time"),
                         args.jobs, args.postcritical, args.scheduler, args.decimation,
                         args.step_check, *_tyre(args))
    study = dataclasses.replace(study, sandbox=sandbox_settings(args))
    if args.ref:
        from ..studies.compare.refs import parse_refs
        study = dataclasses.replace(study, refs=parse_refs(
            args.ref, [j.name for j in joints], study.loads, study.speeds_kmh))
    bus_fmu_info(study.vehicle_fmu, "--vehicle")      # every input and output checked first
    check_output_folder(args.out)
    reach_scheduler(args)
    counts: dict = {}
    bar = Progress("compare", study.n_cases, "case")
    try:                      # (a signal may arrive while the first line is being written)
        info(f"{study.n_cases} cases on " + (f"the Dask cluster at {args.scheduler}"
                                              if args.scheduler else
                                              f"{args.jobs or os.cpu_count()} local workers"))
        rows = run_compare(study, args.out, progress=bar, fresh=args.fresh, counts=counts)
    except KeyboardInterrupt:
        bar.close()
        return interrupted_study(args.out, study.n_cases)
    bar.close()
    if counts.get("skipped"):
        info(f"{counts['skipped']} of {counts['points']} cases done before (kept in "
             f"{Path(args.out) / 'points'}; --fresh recomputes them)")
    for found in torque_warnings(rows):
        info(("warning: " if found.warning else "note: ") + found.text)
    ended = [r for r in rows if r.get("status") in ("failed", "terminated") and outcome(r) == "unstable"]
    errors = [r for r in rows if outcome(r) == "failed" or r.get("kind") == "error"]
    for r in errors:
        info(f"FAILED: {r['design']}, load {r['load']}, {r['speed_kmh']:g} km/h: "
             f"{r.get('error') or r.get('id_error') or r.get('status')}")
    print(f"summary {Path(args.out) / 'summary.csv'}, report {Path(args.out) / 'report.md'}"
          + (f"; {len(ended)} unstable run(s) ended early at a model limit" if ended else "")
          + (f"; {len(errors)} case(s) FAILED (see the error column)" if errors else ""))
    return EXIT_OK if not errors else EXIT_MODEL


def cmd_sweep(args) -> int:
    from ..studies.sweep import Engine, run_sweep
    from ..studies.sweep.file import load_sweep
    spec = load_sweep(args.sweep_file)
    timeout = None if args.point_timeout is None else \
        parse_quantity(args.point_timeout, "s", "--point-timeout")
    engine = Engine(args.workers, args.scheduler, timeout, args.fresh,
                    sandbox=sandbox_settings(args))
    check_output_folder(args.out)
    reach_scheduler(args)
    bar = Progress("sweep", len(spec.points), "point")
    try:
        info(f"{len(spec.points)} points ({spec.analysis}) on "
             + (args.scheduler or f"{args.workers or os.cpu_count()} local workers"))
        counts = run_sweep(spec, args.out, engine, progress=bar)
    except KeyboardInterrupt:
        bar.close()
        return interrupted_study(args.out, len(spec.points), "points")
    bar.close()
    print(f"{counts['points']} points: {counts['computed']} computed, {counts['skipped']} "
          f"already done, {counts['failed']} failed, {counts['flagged']} flagged by the joint's "
          f"convention check -> {Path(args.out) / 'results.csv'}")
    if counts["flagged"]:
        info(f"warning: {counts['flagged']} point(s) ran with a joint whose convention looks "
             "wrong: see the joint_check column of results.csv")
    return EXIT_OK if not counts["failed"] else EXIT_MODEL


def cmd_tune(args) -> int:
    from ..studies.tune import load_tune, run_tune
    from ..studies.taskpool import Engine
    check_output_folder(args.out)
    spec = load_tune(args.tune_file, Path(args.out) / "fmu")
    reach_scheduler(args)
    engine = Engine(args.workers, args.scheduler, fresh=args.fresh,
                    sandbox=sandbox_settings(args))
    bar = Progress("tune", spec.trials, "trial")
    try:
        info(f"{len(spec.free)} free parameter(s), {len(spec.requirements)} requirement(s) on "
             f"{len(spec.loads)} load(s), a budget of {spec.trials} trials on "
             + (args.scheduler or f"{args.workers or os.cpu_count()} local workers"))
        result = run_tune(spec, args.out, engine, progress=lambda n, failed: bar(n, None, failed),
                          check=not args.no_check)
    except KeyboardInterrupt:
        bar.close()
        return interrupted_study(args.out, spec.trials, "trials")
    bar.close()
    out = Path(args.out)
    if result.trials - result.computed:
        info(f"{result.trials - result.computed} of {result.trials} trials done before (kept "
             f"in {out / 'points'}; --fresh recomputes them)")
    if not result.feasible:
        where = (f"the closest, trial {result.best.number}, misses: " + "; ".join(result.misses)
                 if result.best else "no trial ran to the end (see trials.csv)")
        info(f"no feasible design in the bounds: {where} -> {out / 'closest.json'}, "
             f"{out / 'report.md'}")
        return EXIT_MODEL
    best = result.best
    values = ", ".join(f"{k} = {v:.4g}" for k, v in best.values.items())
    print(f"best: trial {best.number}: {values} -> {out / 'best.json'}"
          + (f", {out / 'best_design.toml'}" if spec.design else "")
          + f"; report {out / 'report.md'}")
    if result.kept:
        info("no effect on the objective, so the tuned design keeps the start value: "
             + ", ".join(f"{k} = {v:.4g}" for k, v in result.kept.items()))
    return EXIT_OK


def _tyre(args) -> tuple[str, float]:
    """compare's --tyre/--mu: they shape only the post-critical section, so they need it."""
    from ..master import ConfigError
    problems = []
    if (args.tyre or args.mu) and not args.postcritical:
        problems.append("--tyre/--mu set the post-critical section's tyre: add --postcritical")
    if args.mu is not None and args.tyre != "magic":
        problems.append(f"--mu {args.mu}: the friction coefficient belongs to the magic tyre "
                        "(add --tyre magic)")
    if problems:
        raise ConfigError("; ".join(problems))
    return args.tyre or "linear", parse_quantity(args.mu or "0.8", "1", "--mu")


def add_parsers(sub) -> None:
    p = sub.add_parser("tune", help="find valve settings that meet stability requirements "
                       "with the least objective (Dask, resumable)")
    p.add_argument("tune_file", help="tune TOML (docs/tune.md)")
    p.add_argument("--out", required=True, help="output folder (best.json, trials.csv, "
                   "tune.png, report.md/html, check/, points/)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes "
                   "(default: the cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (instead of local)")
    add_scheduler_timeout(p)
    p.add_argument("--fresh", action="store_true", help="recompute every trial")
    p.add_argument("--no-check", action="store_true",
                   help="skip the check run (compare of the best against the start design)")
    add_sandbox_options(p)
    p.set_defaults(func=cmd_tune)

    p = sub.add_parser("sweep", help="run a sweep file on Dask (local workers or a cluster)")
    p.add_argument("sweep_file", help="sweep TOML (docs/sweeps.md)")
    p.add_argument("--out", required=True, help="output folder (points/, results.csv/json/png)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes "
                   "(default: the cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (instead of local)")
    add_scheduler_timeout(p)
    p.add_argument("--point-timeout", default=None, metavar="SECONDS",
                   help="each point in a child process, failed after this many seconds")
    p.add_argument("--fresh", action="store_true", help="recompute every point")
    add_sandbox_options(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("paper-manoeuvres", help="co-simulate the paper's Figs. 17-19 cases")
    p.add_argument("--fmus", default="fmus", help="folder with vehicle.fmu and joint_linear.fmu")
    p.add_argument("--out", default="out/paper-manoeuvres", help="output folder")
    p.add_argument("--jobs", type=int, default=None, help="parallel processes (default: cores)")
    p.set_defaults(func=cmd_paper_manoeuvres)

    p = sub.add_parser("compare", help="compare joint FMUs over loads and speeds (report)")
    p.add_argument("fmus", nargs="*", help="joint FMUs (or give them with --label only)")
    p.add_argument("--joint-map-for", action="append", default=[], metavar="LABEL=MAP",
                   help="joint map for the FMU labelled LABEL (its shortest unique path "
                        "suffix without .fmu, e.g. s3/joint, or --label); repeatable")
    p.add_argument("--param", action="append", default=[], metavar="LABEL.PARAM=VALUE",
                   help="FMU parameter for the FMU labelled LABEL, with optional unit, "
                        "e.g. s1/joint.temperature_c='80 degC'; repeatable")
    p.add_argument("--param-for", action="append", default=[], metavar="LABEL.PARAM=VALUE",
                   help="the same as --param (older name)")
    p.add_argument("--label", action="append", default=[], metavar="LABEL=PATH",
                   help="name an FMU in tables, plots and file names (default: the shortest "
                        "unique path suffix, e.g. s1/joint); repeatable; one FMU under two "
                        "labels is two designs, each with its --param LABEL.…, e.g. "
                        "--label cold=x.fmu --label hot=x.fmu")
    p.add_argument("--loads", default="empty,full,front_empty_trailer_full",
                   help="load cases, comma-separated")
    p.add_argument("--speeds-kmh", default="30,40,50,60,80", help="speeds [km/h], comma-separated")
    p.add_argument("--vehicle", default="fmus/vehicle.fmu", help="vehicle FMU")
    p.add_argument("--stop-time", default="30", help="co-simulated time per case [s]")
    p.add_argument("--decimation", type=int, default=TRACE_DECIMATION, metavar="N",
                   help="record every N-th 1 ms step of each gust run (and the last): its "
                        "trace, and the metrics judged from it; 1: every step (10 times the "
                        "bytes, about 1 GB for our six joint FMUs)")
    p.add_argument("--jobs", type=int, default=None, help="local worker processes, forked "
                   "from this one (default: the cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the cases on an existing Dask cluster, e.g. tcp://host:8786 "
                        "(FMUs and traces travel through Dask: no shared folder needed)")
    add_scheduler_timeout(p)
    p.add_argument("--postcritical", action="store_true", help="add the post-critical "
                   "section: Hopf kind, limit cycles and the safe gust per design, load and "
                   "speed (about 10 s per speed and core)")
    p.add_argument("--step-check", action=argparse.BooleanOptionalAction, default=True,
                   help="run every gust case again at 0.5 ms (default; --no-step-check: "
                        "not): the report's first lines name a case whose numbers change by "
                        "more than 1 %% or whose verdict flips (docs/step-check.md)")
    p.add_argument("--tyre", default=None, choices=("linear", "magic"),
                   help="tyre of the post-critical section (default linear; only with "
                        "--postcritical)")
    p.add_argument("--mu", default=None, help="friction coefficient of the magic tyre "
                   "(default 0.8; only with --postcritical --tyre magic)")
    p.add_argument("--fresh", action="store_true", help="recompute every case (default: a "
                   "rerun into the same --out computes only the cases not done before)")
    p.add_argument("--ref", action="append", default=[], metavar="LABEL:LOAD:SPEED=FILE",
                   help="a supplier's own trace of one case (CSV or Parquet, our column "
                        "names), put beside our run of their FMU with the verdict of "
                        "`buscosim diff` (1 %% of the range, 1 ms); repeatable")
    p.add_argument("--out", default="out/compare", help="output folder")
    add_sandbox_options(p)
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("paper-figures", help="regenerate every panel of the paper's Figs. 5-15")
    p.add_argument("--out", default="out/paper-figures", help="output folder")
    p.set_defaults(func=cmd_paper_figures)

    p = sub.add_parser("paper-claims", help="check the claims of section 3.2 against this model")
    p.add_argument("--out", help="also write the report to this file")
    p.set_defaults(func=cmd_paper_claims)
