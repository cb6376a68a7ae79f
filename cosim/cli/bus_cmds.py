"""Commands of the bus and the master: demo, build, run, inspect, characteristic."""
from __future__ import annotations

import math

from ..master import FmuFileError, json_text, parse_quantity
from .common import EXIT_CONFIG, EXIT_MODEL, EXIT_OK, Progress, check_distinct_outputs, info, \
    note, parse_floats, progress_bar, add_joint_option, add_sandbox_options
from .run_cmd import cmd_run

JOINT_MAP_HELP = "rename joint variables: theta_rad=phi,theta_dot_radps=phidot,torque_nm=Mz*-1"


def cmd_demo(args) -> int:
    """Main job: build the FMUs, co-simulate the default bus, write traces, plots, a map."""
    from ..studies.demo import run_demo
    res = run_demo(args.fmus, args.out, built=_built,
                   progress=progress_bar)
    print(f"{len(res.fmus)} FMUs in {args.fmus}")
    if res.status != "ok":
        info(f"co-simulation: {res.reason}")
    print(f"co-simulation {res.status}: {res.files['traces.csv']}, {res.files['traces.png']}")
    if res.verdict:
        print(f"verdict: {res.verdict}")
    print(f"stability map {res.files['stability_map.png']}, thresholds "
          f"{res.files['stability_thresholds.csv']}, claims {res.files['paper_claims.txt']}")
    return EXIT_OK if res.status == "ok" else EXIT_MODEL


def cmd_build(args) -> int:
    from ..bus.build import build_all
    paths = build_all(args.out, args.design or None, progress=_built,
                      backend=args.backend, fmi_version=args.fmi_version)
    print(f"{len(paths)} FMUs in {args.out}")
    return EXIT_OK


def _inspect_data(fmu) -> dict:
    return {"path": str(fmu.path), "model_name": fmu.model_name, "guid": fmu.guid,
            "generation_tool": fmu.generation_tool, "sha256": fmu.sha256,
            "fmi_version": fmu.fmi_version, "interface": fmu.interface,
            "interfaces": list(fmu.interfaces), "continuous_states": fmu.n_states,
            "event_indicators": fmu.n_event_indicators,
            "capabilities": fmu.capabilities, "default_step_s": fmu.default_step_s,
            "default_tolerance": fmu.default_tolerance,
            "variables": [{"name": v.name, "type": v.fmi_type or v.type, "causality": v.causality,
                           "variability": v.variability, "value_reference": v.value_reference,
                           "start": v.start, "unit": v.unit, "display_unit": v.display_unit,
                           "si_base": v.unit_def.describe() if v.unit_def else None,
                           "description": v.description}
                          for v in fmu.variables.values()]}


def cmd_inspect(args) -> int:
    """Everything the FMU's files say, and whether it runs here: its variables are listed
    whatever the problems; validation problems are warnings (exit 0), what ``run`` would
    refuse — no binary for this platform, a library that does not load or lacks functions
    of the standard — is an error (exit 2) after the listing."""
    from ..master import cannot_run_here, fmu_platforms, load_model_info
    try:
        fmu = load_model_info(args.fmu, accept_problems=True, require_binary=False)
    except FmuFileError as exc:
        print(json_text({"problems": [str(exc)]}) if args.json else f"cannot read: {exc}")
        return EXIT_CONFIG
    has = fmu_platforms(fmu.path)
    refusal = cannot_run_here(fmu)
    if args.json:
        print(json_text({**_inspect_data(fmu), "platforms": has, "runs_here": refusal is None,
                         "cannot_run": refusal, "problems": list(fmu.problems)}, indent=2))
        return EXIT_OK if refusal is None else EXIT_CONFIG
    _print_inspect(fmu, has)
    print(f"validation problems: {len(fmu.problems) or 'none'}"
          + (" (runs only with --accept-problems)" if fmu.problems else ""))
    for problem in fmu.problems:
        print(f"  - {problem}")
    print(f"runs here: {'yes' if refusal is None else 'no: ' + refusal}")
    return EXIT_OK if refusal is None else EXIT_CONFIG


def cmd_build_fmu(args) -> int:
    from ..master import compile_sources
    done = compile_sources(args.fmu, args.out)
    print(f"compiled {len(done.sources)} source file(s) ({done.command}) into {done.library} "
          f"of {done.fmu}")
    return EXIT_OK


def _print_inspect(fmu, has) -> None:
    print(f"{fmu.path}: model {fmu.model_name} ({fmu.generation_tool}), sha256 {fmu.sha256[:16]}")
    other = [i for i in fmu.interfaces if i != fmu.interface]
    why = (f"; `interface = \"{other[0]}\"` in a system file selects the other" if other else
           "" if not fmu.model_exchange else
           f" ({fmu.n_states} continuous states, {fmu.n_event_indicators} event indicators;"
           " integrated by CVODE, the FMU offers no co-simulation)")
    print(f"  FMI {fmu.fmi_version}, offers {' and '.join(fmu.interfaces)}; runs as "
          f"{fmu.interface}{why}")
    print(f"  platforms: {', '.join(has) or 'none'}")
    flags = ", ".join(f"{k}={v}" for k, v in fmu.capabilities.items() if v)
    print(f"  capabilities: {flags or 'none'}; default experiment: step "
          f"{fmu.default_step_s} s, tolerance {fmu.default_tolerance}")
    for v in fmu.variables.values():
        start = "" if v.start is None else f" start={v.start}"
        unit = f" [{v.unit}" + (f", display {v.display_unit}" if v.display_unit else "") + \
            (f" = {v.unit_def.describe()}" if v.unit_def else "") + "]" if v.unit else ""
        print(f"  {v.name:28s} {v.causality:12s} {v.variability:10s} {v.fmi_type or v.type:8s} "
              f"vr={v.value_reference}{start}{unit}  {v.description}")


def cmd_characteristic(args) -> int:
    from .sandboxed import in_sandbox
    return in_sandbox(args, args.fmu, lambda: _characteristic(args), [args.csv, args.plot],
                      [args.joint_map])


def _characteristic(args) -> int:
    from ..analysis.characteristic import characteristic, plot as plot_characteristic, write_csv
    from ..bus.jointdrive import JointSpec
    check_distinct_outputs({"--csv": args.csv, "--plot": args.plot})
    rates = parse_floats(args.s, "rad/s", "--s")
    theta_max = math.radians(parse_quantity(args.theta_max_deg, "deg", "--theta-max-deg"))
    speed = parse_quantity(args.speed_kmh, "km/h", "--speed-kmh") / 3.6
    step = parse_quantity(args.step, "s", "--step")
    bar = Progress("characteristic", 1, "run")
    rows, notices = characteristic(JointSpec(args.fmu, args.joint_map), args.protocol, rates,
                                   theta_max, step, speed)
    bar(1, 1)
    for text in notices:
        note(text)
    if args.csv:
        write_csv(rows, args.csv)
    if args.plot:
        how = (f"from trim to +-{args.theta_max_deg} deg" if args.protocol == "ramp" else
               f"settled cycle of a +-{args.theta_max_deg} deg triangle")
        plot_characteristic(rows, args.plot, f"{args.fmu}: M(theta) at constant rate ({how}), "
                            f"v = {args.speed_kmh} km/h")
    print(f"{len(rows)} points" + (f" -> {args.csv}" if args.csv else "")
          + (f", plot {args.plot}" if args.plot else ""))
    return EXIT_OK


def _built(path, kept: bool) -> None:
    info(f"  {'up to date' if kept else 'built'} {path}")


def add_parsers(sub) -> None:
    from .step_check_cli import add_step_check_options
    from ..bus.defaults import BACKENDS, DEFAULT_JOINT_FMU, DEFAULT_VEHICLE_FMU
    p = sub.add_parser("demo", help="main job: FMUs, default co-simulation, CSV, plots, stability map")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--fmus", default="fmus", help="where to build the FMUs (default fmus/)")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("build", help="build the FMUs (joint designs, linear joint, vehicle)")
    p.add_argument("--out", default="fmus", help="output folder (default fmus/)")
    p.add_argument("--design", action="append", default=[],
                   help="design name or TOML file (default: all shipped designs); repeatable")
    p.add_argument("--backend", choices=BACKENDS, default="native",
                   help="native: C FMUs compiled with $CC or cc (default); pythonfmu: Python "
                        "FMUs (one instance per process, needs Python where they run)")
    p.add_argument("--fmi-version", choices=("2", "3"), default="2",
                   help="FMI 2.0 or 3.0 co-simulation FMUs (the same C model files; native "
                        "only)")
    p.set_defaults(func=cmd_build)

    p = sub.add_parser("characteristic", help="M(theta) curves of any joint FMU at constant rates")
    add_joint_option(p, True, "joint FMU")
    p.add_argument("--joint-map", default="", help=JOINT_MAP_HELP)
    p.add_argument("--s", default="0.05,0.1,0.3", help="rates [rad/s], comma-separated")
    p.add_argument("--theta-max-deg", default="50", help="amplitude of the triangle [deg]")
    p.add_argument("--speed-kmh", default="50", help="vehicle speed input [km/h]")
    p.add_argument("--step", default="1e-3", help="communication step [s]")
    p.add_argument("--protocol", choices=("cycle", "ramp"), default="cycle",
                   help="cycle: settled +-theta_max triangle (history, relief); ramp: from trim "
                        "up to +-theta_max, each ramp in a fresh process (small-angle slope); "
                        "default cycle")
    p.add_argument("--csv", help="CSV s_radps,theta_rad,torque_nm")
    p.add_argument("--plot", help="PNG")
    add_sandbox_options(p)
    p.set_defaults(func=cmd_characteristic)

    p = sub.add_parser("run", help="co-simulate the bus (vehicle FMU + joint FMU) or a system file")
    p.add_argument("--system", help="system TOML or SSP file (instead of the default bus system)")
    p.add_argument("--joint", default=DEFAULT_JOINT_FMU, help="joint FMU (FMI 2.0 or 3.0, "
                   "Co-Simulation or Model Exchange)")
    p.add_argument("--vehicle", default=DEFAULT_VEHICLE_FMU, help="vehicle FMU")
    p.add_argument("--joint-map", default="", help=JOINT_MAP_HELP)
    p.add_argument("--load", default=None, help="load case of the vehicle (default: empty; "
                   "or --param vehicle.load_case=…, not both)")
    p.add_argument("--speed-kmh", default=None, help="speed [km/h] (default: 40; or --param "
                   "vehicle.speed0_mps=…, not both)")
    p.add_argument("--stop-time", default=None, help="stop time [s] (default: 60; with "
                   "--system: the file's, which this replaces with a notice)")
    p.add_argument("--step", default=None, help="communication step [s] (default: 1e-3; with "
                   "--system: the file's, which this replaces with a notice); auto: the "
                   "largest 1 ms x 2^-k that passes a step check")
    add_step_check_options(p)
    p.add_argument("--gust-n", default="1000", help="lateral gust force on the trailer [N] (0: none)")
    p.add_argument("--gust-at", default="5", help="gust start [s] (lasts 0.2 s)")
    p.add_argument("--param", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                   help="start value/parameter with optional unit, e.g. joint.c_nms_per_rad=5e3 "
                        "or 'joint.temperature_c=80 degC'; repeatable")
    p.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default=None,
                   help="master algorithm (default: gauss-seidel; with --system: the file's; "
                        "docs/system-files.md: Time, samples and coupling delay)")
    p.add_argument("--extrapolate", action="store_true", help="first-order input extrapolation")
    p.add_argument("--out", default="traces.csv", help="CSV traces (sidecar: same name "
                   ".json); a .parquet name writes Parquet (needs pyarrow)")
    p.add_argument("--plot", help="PNG of the main traces")
    p.add_argument("--isolate", choices=("auto", "always", "never"), default=None,
                   help="auto (default, or the system file's): the whole run in a supervised "
                        "process, every FMU in it on the core; always: each FMU in a worker "
                        "process of its own; never: in this process, unsupervised")
    add_sandbox_options(p)
    p.add_argument("--engine", choices=("auto", "core", "python"), default=None, help="stepping "
                   "loop: the compiled core where it can run the system (auto, default; core: "
                   "a notice says why not), or the Python loop")
    p.add_argument("--step-timeout", default=None, metavar="SECONDS", help="deadline of "
                   "every FMU call, 60 s if not given (an isolated FMU's worker is killed; an "
                   "FMU in this process is left stuck and the run ends with its trace)")
    p.add_argument("--decimation", type=int, default=None,
                   help="record every N-th step (and the last); default: every step")
    p.add_argument("--units-row", action="store_true",
                   help="write the units as the CSV's second row (for spreadsheets)")
    p.add_argument("--export-ssp", metavar="FILE.ssp", help="also write the system as SSP 1.0")
    p.add_argument("--dry-run", action="store_true", help="validate (and export) without running")
    p.add_argument("--tolerance", default=None,
                   help="relative tolerance given to every FMU (fmi2SetupExperiment); default: "
                        "the system file's [experiment] tolerance, else each FMU's default")
    p.add_argument("--tell-stop-time", choices=("yes", "no"), default=None,
                   help="tell the FMUs the stop time (stopTimeDefined; default no, or the "
                        "system file's stop_time_defined): some tools' FMUs told it integrate "
                        "straight to it in the first step; a component's own stop_time_defined "
                        "wins)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("inspect", help="variables, causality and validation problems of an "
                       "FMU, and whether it runs here")
    p.add_argument("fmu")
    p.add_argument("--json", action="store_true", help="print JSON (for scripts)")
    p.set_defaults(func=cmd_inspect)

    p = sub.add_parser("build-fmu", help="compile the C sources an FMU carries into a copy "
                       "with a binary for this machine")
    p.add_argument("fmu", help="FMU with sources/ (FMI 2.0 SourceFiles or FMI 3.0 "
                   "buildDescription.xml)")
    p.add_argument("--out", required=True, help="the compiled copy (.fmu); the original "
                   "stays as it is")
    p.set_defaults(func=cmd_build_fmu)
