"""Command-line interface ``buscosim``: the only module that prints or exits.

Exit codes: 0 ok, 2 configuration/FMU error, 3 model error, 4 output error,
130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from . import __version__
from .errors import ConfigError, CosimError, FmuFileError, ModelError, OutputError, \
    UnsupportedFmuError

EXIT_OK, EXIT_CONFIG, EXIT_MODEL, EXIT_OUTPUT, EXIT_INTERRUPTED = 0, 2, 3, 4, 130


def _add_case_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--load", default="empty",
                   help="load case: empty, full, front_empty_trailer_full, front_full_trailer_empty")
    p.add_argument("--c", default="0", help="joint damping, e.g. 1e4 or '1e4 N*m*s/rad' (SI default)")
    p.add_argument("--k", default="0", help="joint stiffness, e.g. 8.6e5 or '15000 N*m/deg'")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a parameter (Table 1 name or derived, e.g. C1=-20%%, "
                        "b_R_frac=6%%, mass_scale=1.1); repeatable")


def cmd_critical_speed(args) -> int:
    from .cases import build_case
    from .stability import critical_speed
    from .units import parse_quantity
    case = build_case(args.load, args.c, args.k, args.set)
    c3 = None if args.c3 is None else parse_quantity(args.c3, "N/rad", "--c3")
    v_max = parse_quantity(args.v_max, "km/h", "--v-max")
    res = critical_speed(case, c3, v_max_kmh=v_max)
    data = {"v_crit_kmh": res.v_crit_kmh, "kind": res.kind, "frequency_hz": res.frequency_hz,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in res.eigenvalues]}
    if args.json:
        print(json.dumps(data))
    elif res.v_crit_kmh is None:
        print(f"stable up to {v_max:g} km/h")
    else:
        print(f"critical speed {res.v_crit_kmh:.2f} km/h ({res.kind}, {res.frequency_hz:.3f} Hz)")
    return EXIT_OK


def _linearize_fmu(fmu, joint_map, load, speed_kmh, freqs, amps_deg, progress=None, params=()):
    """Linearize a joint FMU at the load's critical-mode frequency; returns (Linearization, f_crit)."""
    from .cases import build_case, parse_assignment
    from .jointdrive import JointDriver, parse_joint_map
    from .linearize import critical_mode_frequency, linearize
    from .runner import parse_value
    f_crit = critical_mode_frequency(build_case(load, 0, 0), speed_kmh)
    amps = [a * 3.141592653589793 / 180 for a in amps_deg] if amps_deg else None
    values = {n: parse_value(v) for n, v in (parse_assignment(p, "--param") for p in params)}
    with JointDriver(fmu, parse_joint_map(joint_map), values) as drv:
        for note in drv.notices:
            print(f"note: {note}", file=sys.stderr)
        lin = linearize(drv, speed_kmh / 3.6, freqs, amps, f_crit, progress)
    return lin, f_crit


def cmd_linearize(args) -> int:
    from .linearize import DEFAULT_FREQS_HZ, plot
    from .output import atomic_write_text
    from .units import parse_quantity
    speed = parse_quantity(args.speed_kmh, "km/h", "--speed-kmh")
    freqs = _parse_floats(args.freq, "Hz", "--freq") if args.freq else DEFAULT_FREQS_HZ
    amps = _parse_floats(args.amp_deg, "deg", "--amp-deg") if args.amp_deg else None
    lin, f_crit = _linearize_fmu(args.fmu, args.joint_map, args.load, speed, freqs, amps,
                                 lambda f, a: print(f"  {f:.3g} Hz, {a:.3g} rad", file=sys.stderr),
                                 args.param)
    data = lin.as_json(str(args.fmu))
    data.update(load=args.load, speed_kmh=speed, critical_mode_hz=f_crit)
    atomic_write_text(args.json, json.dumps(data, indent=2) + "\n")
    if args.plot:
        plot(lin, args.plot, f"{args.fmu} ({args.load}, {speed:g} km/h)")
    eq = lin.equivalent()
    print(f"equivalent at {eq.frequency_hz:.3g} Hz: c = {eq.c_nms_per_rad:.5g} N m s/rad, "
          f"k = {eq.k_nm_per_rad:.5g} N m/rad (trim settled: {lin.trim.settled}) -> {args.json}")
    return EXIT_OK


def cmd_map(args) -> int:
    from .cases import build_case, family
    from .maps import Family, MapGrid, compute, plot, write_csv
    from .units import parse_range
    c, k = args.c, args.k
    if args.from_json or args.fmu:
        if args.from_json:
            try:
                lin = json.loads(Path(args.from_json).read_text())
                c, k = lin["c_nms_per_rad"], lin["k_nm_per_rad"]
            except (OSError, ValueError, KeyError) as exc:
                raise ConfigError(f"--from {args.from_json}: not a linearize JSON ({exc})") from None
            args.source = f"c, k from {args.from_json} ({lin.get('source', '?')})"
        else:
            lin, _ = _linearize_fmu(args.fmu, args.joint_map, args.load, 40.0, (0.05, 0.5, 2.0),
                                    [0.1])
            eq = lin.equivalent()
            c, k = eq.c_nms_per_rad, eq.k_nm_per_rad
            args.source = f"c, k identified from {args.fmu} at {eq.frequency_hz:.3g} Hz, 40 km/h"
        print(f"{args.source}: c = {float(c):.5g}, k = {float(k):.5g}", file=sys.stderr)
    base = build_case(args.load, c, k, args.set)
    grid = MapGrid.from_ranges(parse_range(args.v0, "km/h", "--v0"),
                               parse_range(args.c3, "N/rad", "--c3"))
    families = [Family(*family(base, spec)) for spec in args.vary] or \
        [Family("base", (("base", base),))]
    results = [compute(f, grid, base) for f in families]
    if args.csv:
        write_csv(results, args.csv)
    if args.plot:
        title = f"load {args.load}, c = {base.c:g} N m s/rad, k = {base.k:g} N m/rad"
        plot(results[0], args.plot, title + (f"\n{args.source}" if args.source else ""))
    n = sum(len(th.v_kmh) for r in results for th in r.curves.values())
    print(f"{n} threshold points" + (f" -> {args.csv}" if args.csv else "")
          + (f", plot {args.plot}" if args.plot else ""))
    return EXIT_OK


def cmd_paper_figures(args) -> int:
    from .paper import make_figures
    paths = make_figures(args.out, progress=lambda name: print(f"  {name}", file=sys.stderr))
    print(f"{len(paths)} panels written to {args.out}")
    return EXIT_OK


def cmd_paper_claims(args) -> int:
    from .claims import evaluate_claims, format_claims
    claims = evaluate_claims()
    text = format_claims(claims)
    print(text)
    if args.out:
        from .output import atomic_write_text
        atomic_write_text(args.out, text + "\n")
    return EXIT_OK


def cmd_demo(args) -> int:
    """Main job: build the FMUs, co-simulate the default bus, write traces, plots, a map."""
    from .build import build_all
    from .cases import build_case, family
    from .claims import evaluate_claims, format_claims
    from .isolation import run_cases
    from .maps import Family, MapGrid, compute, plot, write_csv
    from .output import atomic_write_text, ensure_dir
    out = ensure_dir(args.out)
    paths = build_all(args.fmus, progress=lambda p: print(f"  built {p}", file=sys.stderr))
    print(f"{len(paths)} FMUs in {args.fmus}")
    # the co-simulation runs in a fresh process (PythonFMU binaries corrupt their host)
    (status,) = run_cases(_demo_cosimulation, [(args.fmus, str(out))], jobs=1)
    if isinstance(status, Exception):
        print(f"co-simulation failed: {status}", file=sys.stderr)
        status = "failed"
    print(f"co-simulation {status}: {out / 'traces.csv'}, {out / 'traces.png'}")
    base = build_case("empty", "1e4", "0")
    fam = Family(*family(base, "k=0,1e4,2e4,3e4,4e4"), highlight="0")
    res = compute(fam, MapGrid.from_ranges(), base)
    write_csv([res], out / "stability_thresholds.csv")
    plot(res, out / "stability_map.png", "empty bus, c = 1e4 N m s/rad, k varied (Fig. 15a)")
    atomic_write_text(out / "paper_claims.txt", format_claims(evaluate_claims()) + "\n")
    print(f"stability map {out / 'stability_map.png'}, thresholds "
          f"{out / 'stability_thresholds.csv'}, claims {out / 'paper_claims.txt'}")
    return EXIT_OK if status == "ok" else EXIT_MODEL


def _demo_cosimulation(job) -> str:
    """The demo's default run (in a child process): traces, sidecar and plot; its status."""
    from .execution import Execution
    from .observers import ProgressObserver
    from .runner import RunOptions, TracePlot, default_system, spec_as_dict, write_results
    from .system import System, n_steps
    fmus, out = job
    opts = RunOptions(joint_fmu=f"{fmus}/joint_A.fmu", vehicle_fmu=f"{fmus}/vehicle.fmu",
                      stop_s=30.0)
    spec, _ = default_system(opts)
    system = System(spec)
    progress = ProgressObserver(_progress, n_steps(spec.experiment), 2.0)
    result = Execution(system, observers=[progress]).run()
    write_results(result, system, Path(out) / "traces.csv", spec_as_dict(spec))
    TracePlot({"joint A": result.recorder.as_dict()}).save(
        Path(out) / "traces.png", "empty bus, 40 km/h, joint design A, 1000 N gust at 5 s")
    if result.status != "ok":
        print(f"co-simulation: {result.reason}", file=sys.stderr)
    return result.status


def cmd_build(args) -> int:
    from .build import build_all
    paths = build_all(args.out, args.design or None,
                      progress=lambda p: print(f"  built {p}", file=sys.stderr))
    print(f"{len(paths)} FMUs in {args.out}")
    return EXIT_OK


def _parse_floats(text: str, unit: str, name: str) -> list[float]:
    from .units import parse_quantity
    return [parse_quantity(x, unit, name) for x in str(text).split(",") if x.strip()]


def cmd_characteristic(args) -> int:
    from .characteristic import plot, ramps, sweep, write_csv
    from .jointdrive import JointDriver, parse_joint_map
    from .units import parse_quantity
    rates = _parse_floats(args.s, "rad/s", "--s")
    theta_max = parse_quantity(args.theta_max_deg, "deg", "--theta-max-deg") * 3.141592653589793 / 180
    speed = parse_quantity(args.speed_kmh, "km/h", "--speed-kmh") / 3.6
    step = parse_quantity(args.step, "s", "--step")
    if args.protocol == "ramp":
        rows = ramps(args.fmu, args.joint_map, rates, theta_max, step, speed)
    else:
        with JointDriver(args.fmu, parse_joint_map(args.joint_map)) as drv:
            for note in drv.notices:
                print(f"note: {note}", file=sys.stderr)
            rows = sweep(drv, rates, theta_max, step, speed)
    if args.csv:
        write_csv(rows, args.csv)
    if args.plot:
        how = (f"from trim to +-{args.theta_max_deg} deg" if args.protocol == "ramp" else
               f"settled cycle of a +-{args.theta_max_deg} deg triangle")
        plot(rows, args.plot, f"{args.fmu}: M(theta) at constant rate ({how}), "
             f"v = {args.speed_kmh} km/h")
    print(f"{len(rows)} points" + (f" -> {args.csv}" if args.csv else "")
          + (f", plot {args.plot}" if args.plot else ""))
    return EXIT_OK


def cmd_inspect(args) -> int:
    from .fmu import load_model_info
    from .errors import FmuFileError
    try:
        info = load_model_info(args.fmu)
    except FmuFileError as exc:
        print(f"validation problems: {exc}")
        return EXIT_CONFIG
    print(f"{info.path}: model {info.model_name} ({info.generation_tool}), "
          f"get/set state: {'yes' if info.can_get_set_state else 'no'}, sha256 {info.sha256[:16]}")
    for v in info.variables.values():
        start = "" if v.start is None else f" start={v.start}"
        print(f"  {v.name:28s} {v.causality:12s} {v.variability:10s} {v.type:8s}{start}  {v.description}")
    print("validation problems: none")
    return EXIT_OK


def _progress(fraction: float, elapsed: float) -> None:
    eta = elapsed / fraction - elapsed if fraction > 0 else float("nan")
    bar = "#" * int(30 * fraction)
    print(f"\r  [{bar:30s}] {100 * fraction:5.1f} %  {elapsed:6.1f} s, eta {eta:5.1f} s",
          end="" if fraction < 1 else "\n", file=sys.stderr, flush=True)


def cmd_run(args) -> int:
    from .execution import Execution
    from .observers import ProgressObserver
    from .runner import RunOptions, TracePlot, default_system, spec_as_dict, write_results
    from .system import System, load_system, n_steps
    from .units import parse_quantity
    if args.system and Path(args.system).suffix.lower() == ".ssp":
        from .ssp import import_ssp
        spec, notices = import_ssp(args.system, parse_quantity(args.step, "s", "--step")), []
    elif args.system:
        spec, notices = load_system(args.system), []
    else:
        opts = RunOptions(
            joint_fmu=args.joint, vehicle_fmu=args.vehicle, joint_map=args.joint_map,
            load=args.load, speed_mps=parse_quantity(args.speed_kmh, "km/h", "--speed-kmh") / 3.6,
            stop_s=parse_quantity(args.stop_time, "s", "--stop-time"),
            step_s=parse_quantity(args.step, "s", "--step"),
            gust_n=parse_quantity(args.gust_n, "N", "--gust-n"),
            gust_at_s=parse_quantity(args.gust_at, "s", "--gust-at"),
            params=tuple(args.param), algorithm=args.algorithm, extrapolate=args.extrapolate)
        spec, notices = default_system(opts)
    system = System(spec)
    if args.export_ssp:
        from .ssp import export_ssp
        export_ssp(system, args.export_ssp)
        print(f"system written to {args.export_ssp}")
        if args.dry_run:
            return EXIT_OK
    elif args.dry_run:
        print(f"system valid: {len(system.infos)} instances, {len(spec.connections)} connections")
        return EXIT_OK
    observers = []
    if not args.quiet:
        observers.append(ProgressObserver(_progress, n_steps(spec.experiment), 2.0))
    result = Execution(system, observers=observers).run()
    for note in notices + result.notices:
        print(f"note: {note}", file=sys.stderr)
    side = write_results(result, system, args.out, spec_as_dict(spec))
    if args.plot:
        TracePlot({"run": result.recorder.as_dict()}).save(
            args.plot, f"{Path(args.out).name}: status {result.status}")
    print(f"{result.status}: {result.steps_done} steps, traces {args.out}, sidecar {side}"
          + (f", plot {args.plot}" if args.plot else ""))
    if result.status == "interrupted":
        return EXIT_INTERRUPTED
    if result.status != "ok":
        print(f"model error at t = {result.failed_at_s:.6g} s: {result.reason}", file=sys.stderr)
        return EXIT_MODEL
    return EXIT_OK


def cmd_paper_manoeuvres(args) -> int:
    from .manoeuvres import run_all
    rows = run_all(args.fmus, args.out, args.jobs,
                   progress=lambda d, n: print(f"  {d}/{n} cases done", file=sys.stderr))
    print((Path(args.out) / "verdicts.txt").read_text(), end="")
    return EXIT_OK if all(r["status"] == "ok" for r in rows) else EXIT_MODEL


def cmd_compare(args) -> int:
    from .compare import Joint, outcome, run_compare
    from .units import parse_quantity
    maps = {}
    for item in args.joint_map_for:
        name, sep, mapping = item.partition("=")
        if not sep:
            raise ConfigError(f"--joint-map-for {item!r}: expected NAME=MAP (NAME = FMU file stem)")
        maps[name.strip()] = mapping
    from .cases import parse_assignment
    from .runner import parse_value
    params: dict = {}
    for item in args.param_for:
        ref, value = parse_assignment(item, "--param-for")
        name, dot, var = ref.partition(".")
        if not dot or not var:
            raise ConfigError(f"--param-for {item!r}: expected NAME.PARAMETER=VALUE")
        params.setdefault(name, []).append((var, parse_value(value)))
    joints = [Joint(Path(f).stem, str(f), maps.get(Path(f).stem, ""),
                    tuple(params.get(Path(f).stem, ()))) for f in args.fmus]
    unknown = (set(maps) | set(params)) - {j.name for j in joints}
    if unknown:
        raise ConfigError(f"--joint-map-for/--param-for names {sorted(unknown)} match no FMU; "
                          f"names are {[j.name for j in joints]}")
    from .jointdrive import JointDriver, parse_joint_map
    for j in joints:
        if not Path(j.fmu).is_file():
            raise ConfigError(f"{j.fmu}: no such FMU")
        # binds the joint map and checks the parameter names before any case starts
        JointDriver(j.fmu, parse_joint_map(j.joint_map), dict(j.params))
    loads = [x.strip() for x in args.loads.split(",") if x.strip()]
    from vehicle_model.params import LOAD_CASES
    bad = [x for x in loads if x not in LOAD_CASES]
    if bad:
        raise ConfigError(f"--loads: unknown {bad}; valid: {sorted(LOAD_CASES)}")
    speeds = _parse_floats(args.speeds_kmh, "km/h", "--speeds-kmh")
    stop = parse_quantity(args.stop_time, "s", "--stop-time")
    n = len(joints) * (1 + len(loads) * len(speeds))
    print(f"{n} cases on {args.jobs or os.cpu_count()} processes", file=sys.stderr)
    rows = run_compare(joints, loads, speeds, args.vehicle, args.out, stop, args.jobs,
                       progress=lambda d, t: print(f"\r  {d}/{t} cases", end="" if d < t else "\n",
                                                   file=sys.stderr, flush=True))
    ended = [r for r in rows if r.get("status") == "failed" and outcome(r) == "unstable"]
    errors = [r for r in rows if outcome(r) == "failed" or r.get("kind") == "error"]
    print(f"summary {Path(args.out) / 'summary.csv'}, report {Path(args.out) / 'report.md'}"
          + (f"; {len(ended)} unstable run(s) ended early at a model limit" if ended else "")
          + (f"; {len(errors)} case(s) FAILED (see the error column)" if errors else ""))
    return EXIT_OK if not errors else EXIT_MODEL


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="buscosim", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"buscosim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="main job: FMUs, default co-simulation, CSV, plots, stability map")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--fmus", default="fmus", help="where to build the FMUs (default fmus/)")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("build", help="build the FMUs (joint designs, linear joint, vehicle)")
    p.add_argument("--out", default="fmus", help="output folder (default fmus/)")
    p.add_argument("--design", action="append", default=[],
                   help="design name or TOML file (default: all shipped designs); repeatable")
    p.set_defaults(func=cmd_build)

    p = sub.add_parser("characteristic", help="M(theta) curves of any joint FMU at constant rates")
    p.add_argument("--fmu", required=True, help="joint FMU")
    p.add_argument("--joint-map", default="", help="rename variables, e.g. theta_rad=phi,torque_nm=Mz*-1")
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
    p.set_defaults(func=cmd_characteristic)

    p = sub.add_parser("run", help="co-simulate the bus (vehicle FMU + joint FMU) or a system file")
    p.add_argument("--system", help="system TOML or SSP file (instead of the default bus system)")
    p.add_argument("--joint", default="fmus/joint_A.fmu", help="joint FMU (any FMI 2.0 CS)")
    p.add_argument("--vehicle", default="fmus/vehicle.fmu", help="vehicle FMU")
    p.add_argument("--joint-map", default="",
                   help="rename joint variables: theta_rad=phi,theta_dot_radps=phidot,torque_nm=Mz*-1")
    p.add_argument("--load", default="empty", help="load case of the vehicle")
    p.add_argument("--speed-kmh", default="40", help="speed [km/h]")
    p.add_argument("--stop-time", default="60", help="stop time [s]")
    p.add_argument("--step", default="1e-3", help="communication step [s]")
    p.add_argument("--gust-n", default="1000", help="lateral gust force on the trailer [N] (0: none)")
    p.add_argument("--gust-at", default="5", help="gust start [s] (lasts 0.2 s)")
    p.add_argument("--param", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                   help="start value/parameter, e.g. joint.c_nms_per_rad=5e3; repeatable")
    p.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    p.add_argument("--extrapolate", action="store_true", help="first-order input extrapolation")
    p.add_argument("--out", default="traces.csv", help="CSV traces (sidecar: same name .json)")
    p.add_argument("--plot", help="PNG of the main traces")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--export-ssp", metavar="FILE.ssp", help="also write the system as SSP 1.0")
    p.add_argument("--dry-run", action="store_true", help="validate (and export) without running")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("paper-manoeuvres", help="co-simulate the paper's Figs. 17-19 cases")
    p.add_argument("--fmus", default="fmus", help="folder with vehicle.fmu and joint_linear.fmu")
    p.add_argument("--out", default="out/paper-manoeuvres", help="output folder")
    p.add_argument("--jobs", type=int, default=None, help="parallel processes (default: cores)")
    p.set_defaults(func=cmd_paper_manoeuvres)

    p = sub.add_parser("compare", help="compare joint FMUs over loads and speeds (report)")
    p.add_argument("fmus", nargs="+", help="joint FMUs")
    p.add_argument("--joint-map-for", action="append", default=[], metavar="NAME=MAP",
                   help="joint map for the FMU whose file stem is NAME; repeatable")
    p.add_argument("--param-for", action="append", default=[], metavar="NAME.PARAM=VALUE",
                   help="FMU parameter for one of them, e.g. joint_linear.c_nms_per_rad=1e4")
    p.add_argument("--loads", default="empty,full,front_empty_trailer_full")
    p.add_argument("--speeds-kmh", default="30,40,50,60,80")
    p.add_argument("--vehicle", default="fmus/vehicle.fmu")
    p.add_argument("--stop-time", default="30", help="co-simulated time per case [s]")
    p.add_argument("--jobs", type=int, default=None, help="parallel processes (default: cores)")
    p.add_argument("--out", default="out/compare")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("inspect", help="variables, causality and validation problems of an FMU")
    p.add_argument("fmu")
    p.set_defaults(func=cmd_inspect)

    p = sub.add_parser("critical-speed", help="lowest speed where straight running loses stability")
    _add_case_options(p)
    p.add_argument("--c3", default=None, help="trailer cornering stiffness (default Table 1, 152e3 N/rad)")
    p.add_argument("--v-max", default="300", help="upper end of the speed scan [km/h] (default 300)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_critical_speed)

    p = sub.add_parser("map", help="stability map V0 x C3 with threshold families")
    _add_case_options(p)
    p.add_argument("--vary", action="append", default=[], metavar="NAME=v1,v2,...",
                   help="family of thresholds, e.g. C1=-20%%,0%%,20%% or c=0,2e3,4e3; repeatable")
    p.add_argument("--v0", default="0:150:301", help="speed grid start:stop:count [km/h]")
    p.add_argument("--c3", default="50e3:300e3:251", help="C3 grid start:stop:count [N/rad]")
    p.add_argument("--plot", help="PNG of the (first) family")
    p.add_argument("--csv", help="thresholds CSV (family,value,c3_n_per_rad,v_crit_kmh,kind)")
    p.add_argument("--source", default="", help=argparse.SUPPRESS)
    p.add_argument("--from", dest="from_json", help="take c, k from a `buscosim linearize` JSON")
    p.add_argument("--fmu", help="linearize this joint FMU first and use its c, k")
    p.add_argument("--joint-map", default="", help="variable map for --fmu")
    p.set_defaults(func=cmd_map)

    p = sub.add_parser("linearize", help="equivalent c, k of a joint FMU (trim + identification)")
    p.add_argument("--fmu", required=True, help="joint FMU")
    p.add_argument("--joint-map", default="", help="rename variables (see run --joint-map)")
    p.add_argument("--load", default="empty", help="load case (sets the critical-mode frequency)")
    p.add_argument("--speed-kmh", default="40", help="speed [km/h]")
    p.add_argument("--freq", default="", help="frequencies [Hz] (default 0.05..10 log-spaced)")
    p.add_argument("--amp-deg", default="", help="amplitudes [deg] (default 0.1,0.5,1,2,5)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="FMU parameter/start value, e.g. c=5e3; repeatable")
    p.add_argument("--json", required=True, help="output JSON (c, k, table, trim report)")
    p.add_argument("--plot", help="Bode-like c(f), k(f) per amplitude (PNG)")
    p.set_defaults(func=cmd_linearize)

    p = sub.add_parser("paper-figures", help="regenerate every panel of the paper's Figs. 5-15")
    p.add_argument("--out", default="out/paper-figures", help="output folder")
    p.set_defaults(func=cmd_paper_figures)

    p = sub.add_parser("paper-claims", help="check the claims of section 3.2 against this model")
    p.add_argument("--out", help="also write the report to this file")
    p.set_defaults(func=cmd_paper_claims)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ConfigError, FmuFileError, UnsupportedFmuError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    except ModelError as exc:
        print(f"model error: {exc}", file=sys.stderr)
        return EXIT_MODEL
    except OutputError as exc:
        print(f"output error: {exc}", file=sys.stderr)
        return EXIT_OUTPUT
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    except Exception:                 # a bug of ours: say so, with the traceback to report
        import traceback
        traceback.print_exc()
        print("internal error: this is a bug in buscosim; please report it with the traceback "
              "above (files already written are complete)", file=sys.stderr)
        return 1


def entry() -> None:
    """Console entry point: like ``main`` but ends a process that loaded PythonFMU FMUs hard.

    PythonFMU 0.7.0 binaries can crash the interpreter's final garbage collection;
    every output has been written (atomically) and flushed at this point.
    """
    rc = main()
    from .fmu import pythonfmu_loaded
    if pythonfmu_loaded():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)
    sys.exit(rc)


if __name__ == "__main__":
    entry()
