"""Commands of the analyses: critical-speed, map, linearize."""
from __future__ import annotations

import argparse

from ..master import json_text, parse_quantity
from .common import EXIT_OK, Progress, add_joint_option, add_sandbox_options, check_distinct_outputs, info, note, \
    parse_floats


def cmd_critical_speed(args) -> int:
    from ..analysis.cases import build_case
    from ..analysis.stability import critical_speed
    case = build_case(args.load, args.c, args.k, args.set)
    c3 = None if args.c3 is None else parse_quantity(args.c3, "N/rad", "--c3")
    v_max = parse_quantity(args.v_max, "km/h", "--v-max")
    res = critical_speed(case, c3, v_max_kmh=v_max)
    data = {"v_crit_kmh": res.v_crit_kmh, "kind": res.kind, "frequency_hz": res.frequency_hz,
            "eigenvalues": [[float(e.real), float(e.imag)] for e in res.eigenvalues]}
    if args.json:
        print(json_text(data))
    elif res.v_crit_kmh is None:
        print(f"stable up to {v_max:g} km/h")
    else:
        print(f"critical speed {res.v_crit_kmh:.2f} km/h ({res.kind}, {res.frequency_hz:.3f} Hz)")
    return EXIT_OK


def cmd_linearize(args) -> int:
    from .sandboxed import in_sandbox
    return in_sandbox(args, args.fmu, lambda: _linearize(args), [args.json, args.plot],
                      [args.joint_map])


def _linearize(args) -> int:
    from ..analysis.linearize import DEFAULT_AMPS_DEG, DEFAULT_FREQS_HZ, linearize_fmu, plot as plot_linearization
    from ..bus.jointdrive import JointSpec
    from ..master import atomic_write_text
    check_distinct_outputs({"--json": args.json, "--plot": args.plot})
    speed = parse_quantity(args.speed_kmh, "km/h", "--speed-kmh")
    freqs = parse_floats(args.freq, "Hz", "--freq") if args.freq else DEFAULT_FREQS_HZ
    amps = parse_floats(args.amp_deg, "deg", "--amp-deg") if args.amp_deg else None
    joint = JointSpec(args.fmu, args.joint_map, tuple(args.param))
    bar = Progress("linearize", len(freqs) * len(amps or DEFAULT_AMPS_DEG), "experiment")
    res = linearize_fmu(joint, args.load, speed, freqs, amps,
                        progress=lambda f, a: bar(bar.bar.n + 1))
    bar.close()
    for text in res.notices:
        note(text)
    lin = res.linearization
    data = lin.as_json(str(args.fmu))
    data.update(load=args.load, speed_kmh=speed, critical_mode_hz=res.critical_mode_hz)
    eq = lin.equivalent()
    check = _warn_convention(args.fmu, eq.c_nms_per_rad, eq.k_nm_per_rad, args.joint_map)
    data["joint_check"] = check.text if check and check.warning else None
    atomic_write_text(args.json, json_text(data, indent=2) + "\n")
    if args.plot:
        plot_linearization(lin, args.plot, f"{args.fmu} ({args.load}, {speed:g} km/h)")
    print(f"equivalent at {eq.frequency_hz:.3g} Hz: c = {eq.c_nms_per_rad:.5g} N m s/rad, "
          f"k = {eq.k_nm_per_rad:.5g} N m/rad (trim settled: {lin.trim.settled}) -> {args.json}")
    return EXIT_OK


def cmd_map(args) -> int:
    if not args.fmu or args.from_json:
        return _map(args)
    from .sandboxed import in_sandbox
    return in_sandbox(args, args.fmu, lambda: _map(args), [args.csv, args.plot],
                      [args.joint_map])


def _map(args) -> int:
    from ..analysis.mapjob import MapRequest, ck_from_fmu, ck_from_json, stability_map
    from ..bus.jointdrive import JointSpec
    check_distinct_outputs({"--csv": args.csv, "--plot": args.plot})
    c, k, source = args.c, args.k, ""
    if args.from_json:
        c, k, source = ck_from_json(args.from_json)
    elif args.fmu:
        bar = Progress("linearize --fmu", 1, "joint")
        c, k, source = ck_from_fmu(JointSpec(args.fmu, args.joint_map), args.load,
                                   parse_quantity(args.speed_kmh, "km/h", "--speed-kmh"))
        bar(1, 1)
    if source:
        info(f"{source}: c = {float(c):.5g}, k = {float(k):.5g}")
        _warn_convention(args.fmu or args.from_json, c, k, args.joint_map if args.fmu else "")
    req = MapRequest(args.load, c, k, tuple(args.set), tuple(args.vary), args.v0, args.c3,
                     identified=bool(source))
    res = stability_map(req, args.csv, args.plot, source)
    print(f"{res.n_points} threshold points" + (f" -> {args.csv}" if args.csv else "")
          + (f", plot {args.plot}" if args.plot else ""))
    return EXIT_OK


def _warn_convention(label, c, k, joint_map: str):
    """Say a joint's convention problem (:mod:`cosim.bus.conventions`) on stderr; return it."""
    from ..bus.conventions import joint_problem
    found = joint_problem(str(label), c, k, joint_map, "--joint-map")
    if found:
        info(("warning: " if found.warning else "note: ") + found.text)
    return found


def _add_case_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--load", default="empty",
                   help="load case: empty, full, front_empty_trailer_full, front_full_trailer_empty")
    p.add_argument("--c", default="0", help="joint damping, e.g. 1e4 or '1e4 N*m*s/rad' (SI default)")
    p.add_argument("--k", default="0", help="joint stiffness, e.g. 8.6e5 or '15000 N*m/deg'")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a parameter (Table 1 name or derived, e.g. C1=-20%%, "
                        "b_R_frac=6%%, mass_scale=1.1); repeatable")


def add_parsers(sub) -> None:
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
    p.add_argument("--from", dest="from_json", help="take c, k from a `buscosim linearize` JSON")
    add_joint_option(p, False, "linearize this joint FMU first and use its c, k")
    p.add_argument("--joint-map", default="", help="variable map for --fmu")
    p.add_argument("--speed-kmh", default="40", help="identification speed for --fmu [km/h]")
    add_sandbox_options(p)
    p.set_defaults(func=cmd_map)

    p = sub.add_parser("linearize", help="equivalent c, k of a joint FMU (trim + identification)")
    add_joint_option(p, True, "joint FMU")
    p.add_argument("--joint-map", default="", help="rename variables (see run --joint-map)")
    p.add_argument("--load", default="empty", help="load case (sets the critical-mode frequency)")
    p.add_argument("--speed-kmh", default="40", help="speed [km/h]")
    p.add_argument("--freq", default="", help="frequencies [Hz] (default 0.05..10 log-spaced)")
    p.add_argument("--amp-deg", default="", help="amplitudes [deg] (default 0.1,0.5,1,2,5)")
    p.add_argument("--param", action="append", default=[], metavar="[joint.]NAME=VALUE",
                   help="FMU parameter/start value with optional unit, e.g. c_nms_per_rad=5e3 or "
                        "joint.c_nms_per_rad=5e3; repeatable")
    p.add_argument("--json", required=True, help="output JSON (c, k, table, trim report)")
    p.add_argument("--plot", help="Bode-like c(f), k(f) per amplitude (PNG)")
    add_sandbox_options(p)
    p.set_defaults(func=cmd_linearize)
