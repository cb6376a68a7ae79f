"""``buscosim run``: the run and its report, in a supervised process with ``--isolate auto``
(cosim.master.supervision.supervisor), under the crash guard with ``--isolate never``
(cosim.master.supervision.crash_guard) — and what is said and written when the run's process
died."""
from __future__ import annotations

import dataclasses
from pathlib import Path

from ..master import ConfigError, Experiment, parse_quantity
from .common import EXIT_INTERRUPTED, EXIT_MODEL, EXIT_OK, Progress, check_distinct_outputs, \
    info, note, sandbox_settings


def _experiment_overrides(exp, args):
    """The experiment with what the command line says instead of the system file."""
    changes = {}
    if args.tolerance is not None:
        changes["tolerance"] = parse_quantity(args.tolerance, "", "--tolerance")
    if args.decimation is not None:
        changes["decimation"] = args.decimation
    if args.isolate is not None:
        changes["isolate"] = args.isolate
    if args.engine is not None:
        changes["engine"] = args.engine
    changes["sandbox"] = sandbox_settings(args, exp.sandbox)
    if args.step_timeout is not None:
        changes["step_timeout_s"] = parse_quantity(args.step_timeout, "s", "--step-timeout")
    if args.tell_stop_time is not None:
        changes["stop_time_defined"] = args.tell_stop_time == "yes"
    return dataclasses.replace(exp, **changes)


def _file_overrides(spec, args):
    """A system file's experiment with the --stop-time, --step, --algorithm and --extrapolate
    given on the command line instead, each said in a notice (never ignored)."""
    from .step_check_cli import given_step_s
    exp, notices, changes = spec.experiment, [], {}
    stop_s = None if args.stop_time is None else parse_quantity(args.stop_time, "s",
                                                                "--stop-time")
    for option, field, value in (("--stop-time", "stop_s", stop_s),
                                 ("--step", "step_s", given_step_s(args))):
        if value is None:
            continue
        if value != getattr(exp, field):
            changes[field] = value
            notices.append(f"{option} {value:g} s replaces the system file's {field} = "
                           f"{getattr(exp, field):g} s")
    if args.tolerance is not None and exp.tolerance is not None:
        value = parse_quantity(args.tolerance, "", "--tolerance")
        if value != exp.tolerance:
            notices.append(f"--tolerance {value:g} replaces the system file's tolerance = "
                           f"{exp.tolerance:g}")
    if args.algorithm is not None and args.algorithm != exp.algorithm:
        changes["algorithm"] = args.algorithm
        notices.append(f"--algorithm {args.algorithm} replaces the system file's "
                       f"algorithm = {exp.algorithm}")
    if args.extrapolate and not exp.extrapolate:
        changes["extrapolate"] = True
        notices.append("--extrapolate replaces the system file's extrapolate = false")
    return dataclasses.replace(spec, experiment=dataclasses.replace(exp, **changes)), notices


def _plot_title(args, opts) -> str:
    """The joint FMU, its map and parameters, the load case, speed and gust."""
    given = [f"map {opts.joint_map}"] if opts.joint_map else []
    given += list(opts.params)
    return (f"{Path(opts.joint_fmu).name}, load {opts.load}, {opts.speed_mps * 3.6:g} km/h, "
            f"gust {opts.gust_n:g} N at {opts.gust_at_s:g} s"
            + ("\n" + "; ".join(given) if given else ""))


#: vehicle start values that are also options of `run`: --param NAME -> (option, default)
_OPTION_PARAMS = {"vehicle.speed0_mps": ("--speed-kmh", "40"), "vehicle.load_case": ("--load",
                                                                                     "empty")}


def _vehicle_options(args) -> tuple[float, str, tuple]:
    """(speed [m/s], load case, the other --param texts): one value, one place. A --param of
    the speed or load is taken as that option (the title, sidecar and verdict then say it);
    given with the option as well, it is a conflict (exit 2), never silently one of them."""
    given = {"--speed-kmh": args.speed_kmh, "--load": args.load}
    rest, problems = [], []
    for text in args.param:
        ref, _, value = str(text).partition("=")
        option = _OPTION_PARAMS.get(ref.strip(), (None,))[0]
        if option is None:
            rest.append(text)
        elif given[option] is not None:
            problems.append(f"--param {text!r} and {option} {given[option]!r} both set "
                            f"{ref.strip()}: give one of them")
        else:
            given[option] = ("param", value.strip())
    if problems:
        raise ConfigError("; ".join(problems))
    speed, load = given["--speed-kmh"] or "40", given["--load"] or "empty"
    speed_mps = (parse_quantity(speed[1], "m/s", "--param vehicle.speed0_mps")
                 if isinstance(speed, tuple) else
                 parse_quantity(speed, "km/h", "--speed-kmh") / 3.6)
    return speed_mps, load[1] if isinstance(load, tuple) else load, tuple(rest)


def _run_options(args):
    from ..bus.system import RunOptions
    from .step_check_cli import given_step_s
    speed_mps, load, params = _vehicle_options(args)
    return RunOptions(
        joint_fmu=args.joint, vehicle_fmu=args.vehicle, joint_map=args.joint_map, load=load,
        speed_mps=speed_mps,
        stop_s=parse_quantity(args.stop_time or "60", "s", "--stop-time"),
        step_s=1e-3 if given_step_s(args) is None else given_step_s(args),  # auto: 1 ms first
        gust_n=parse_quantity(args.gust_n, "N", "--gust-n"),
        gust_at_s=parse_quantity(args.gust_at, "s", "--gust-at"),
        params=params, algorithm=args.algorithm or "gauss-seidel",
        extrapolate=args.extrapolate, **_experiment_options(args))


def _experiment_options(args) -> dict:
    """The RunOptions fields of the experiment's options (as :func:`_experiment_overrides`
    gives a system file's experiment)."""
    exp = _experiment_overrides(Experiment(isolate="auto"), args)
    return {"decimation": exp.decimation, "isolate": exp.isolate, "engine": exp.engine,
            "step_timeout_s": exp.step_timeout_s, "tolerance": exp.tolerance,
            "stop_time_defined": exp.stop_time_defined, "sandbox": exp.sandbox}


def cmd_run(args) -> int:
    from ..bus.run import plan_bus, plan_system, system_from_file
    from ..master import EVENTS_ANNOTATION, System, check_outputs, export_ssp
    from .step_check_cli import step_choice
    step_choice(args)                        # its options checked before anything is read
    if args.system:                 # the system loaded and planned once, as the bus is
        spec = system_from_file(args.system)
        spec, notices = _file_overrides(spec, args)
        spec = dataclasses.replace(spec, experiment=_experiment_overrides(spec.experiment,
                                                                          args))
        plan = plan_system(System(spec), notices)
    else:                           # the joint bound, the system loaded and planned once
        plan = plan_bus(_run_options(args))
    spec, system = plan.system.spec, plan.system
    start_notices = plan.execution.start_notices()
    check_distinct_outputs({"--out": args.out, "--out's sidecar": Path(args.out).with_suffix(
        ".json"), "--plot": args.plot, "--export-ssp": args.export_ssp,
        "--system": args.system})
    if args.export_ssp:
        export_ssp(system, args.export_ssp)
        print(f"system written to {args.export_ssp}")
        if spec.events:
            note(f"{len(spec.events)} scenario event(s) ("
                 + ", ".join(sorted({e.kind for e in spec.events})) + f") written as the SSP "
                 f"annotation {EVENTS_ANNOTATION}: buscosim reads them back, other tools "
                 "(libcosim, OMSimulator, fmpy) skip them")
    if args.dry_run:
        for text in start_notices:           # what the run would say before its first step:
            note(text)                       # units, unconnected inputs, events
        kinds = ", ".join(f"{n}: {i.kind}" for n, i in system.infos.items())
        if not args.export_ssp:
            print(f"system valid: {len(system.infos)} instances ({kinds}), "
                  f"{len(spec.connections)} connections")
        return EXIT_OK
    check_outputs(system, args.out, args.plot, [args.system] if args.system else [])
    confinement = _confinement(args, system)
    run_here = lambda: _run(args, plan)          # noqa: E731
    if spec.experiment.isolate == "auto":        # the whole run in a supervised process
        return run_supervised(args.out, system, run_here, args.plot, confinement)
    if spec.experiment.isolate == "never":       # in this process, under the crash guard
        return run_guarded(args.out, system, run_here, args.plot)
    return run_here()


def _confinement(args, system):
    """The sandbox of the run's process (None: not confined; a notice then says why, where
    ``--sandbox auto`` would have confined it: said now, before the run; the sidecar's
    ``sandbox`` records it)."""
    from ..master import confinement_for
    exp = system.spec.experiment
    inputs = [p for p in (args.system, args.joint_map) if p]
    outputs = [p for p in (args.out, args.plot) if p]
    confinement, notice = confinement_for(exp.sandbox, list(system.infos.values()), inputs,
                                          outputs, exp.isolate)
    if notice is not None:
        note(notice)
    return confinement


def _run(args, plan) -> int:
    """The run of ``buscosim run`` and its report: the exit code."""
    from ..analysis.verdict_run import RunOutputs, run_system_with_verdict, run_with_verdict
    from ..master import ProgressObserver, n_steps
    exp = plan.system.spec.experiment    # the bar counts simulated seconds (× real time)
    bar = Progress("co-simulation", round(exp.stop_s - exp.start_s, 6), " s simulated")
    observers = [ProgressObserver(bar.fraction, n_steps(exp), 0.5)]
    words = step_line = None
    if plan.opts is None:                # a system file's run
        outputs = RunOutputs(args.out, args.plot, units_row=args.units_row)
        run, words = run_system_with_verdict(plan, outputs, observers)
    else:
        from ..analysis.step_check import StepChoice
        from .step_check_cli import step_choice
        auto, checking, tol = step_choice(args)
        outputs = RunOutputs(args.out, args.plot, _plot_title(args, plan.opts), args.units_row)
        bus = run_with_verdict(plan.opts, outputs, observers, plan,
                               StepChoice(checking, auto, tol) if checking else None)
        run, words = bus.outcome, bus.sentence
        if bus.step_check is not None:
            step_line = f"step check: {bus.step_check.sentence()}"
        if bus.joint_check:
            info(("warning: " if bus.joint_check.warning else "note: ") + bus.joint_check.text)
    bar.close()
    for text in run.notices:
        note(text)
    result = run.result
    print(f"{result.status}: {result.steps_done} steps, traces {args.out}, sidecar {run.sidecar_path}"
          + (f", plot {args.plot}" if args.plot else ""))
    if words:
        print(f"verdict: {words}")
    if step_line:
        print(step_line)
    if result.status == "interrupted":
        info("interrupted")
        return EXIT_INTERRUPTED
    if result.status == "terminated":
        info(f"terminated by the FMU at t = {result.failed_at_s:.6g} s: {result.reason}")
        return EXIT_OK
    if result.status != "ok":
        info(f"model error at t = {result.failed_at_s:.6g} s: {result.reason}")
        return EXIT_MODEL
    return EXIT_OK


def run_supervised(out, system, run_here, plot=None, confinement=None) -> int:
    """``run_here()`` (the run and its report: an exit code) in a child process; its exit
    code, or — when it died — the partial pair finished (and ``plot`` drawn from it), the
    reason said, exit 3 (130 if it was killed after a signal)."""
    from ..master import run_in_child
    exp = system.spec.experiment
    end = run_in_child(lambda: _child(run_here), list(system.infos.items()), exp.start_s,
                       exp.step_s, confinement)
    if end.exit_code is not None and not end.killed_by_us:
        return end.exit_code                 # the child said its notices, refusals too
    for text in end.refusals:
        note(text)
    from .dead_run import finish_dead_run
    return finish_dead_run(end, out, system, plot)


def run_guarded(out, system, run_here, plot=None) -> int:
    """``run_here()`` in this process under the crash guard: a fatal signal becomes the
    finisher (:mod:`.crash_finish`), which does what :func:`run_supervised`'s parent does."""
    from ..analysis.supervised_run import run_guarded as guarded
    return guarded(system, out, plot, run_here, lambda why: note(
        f"--isolate never without the crash guard ({why}): a crash of an FMU ends the "
        "master, its trace left as <out>.partial-<pid>.csv"))


def _child(run_here) -> int:
    from ..master.process import stop_requested
    from .common import exit_code_of
    rc = exit_code_of(run_here)
    if stop_requested() and rc != EXIT_INTERRUPTED:
        info("interrupted")
        return EXIT_INTERRUPTED
    return rc
