"""``buscosim postcritical``: limit cycles, Hopf criticality and the safe gust of one joint."""
from __future__ import annotations

import os
from pathlib import Path


from ..master import ConfigError, CosimError, json_text, parse_quantity, parse_range
from .common import EXIT_MODEL, EXIT_OK, Progress, check_output_folder, info, \
    add_sandbox_options, add_scheduler_timeout, interrupted_study, parse_floats, \
    reach_scheduler, sandbox_settings


def _speeds(text: str) -> tuple:
    """``start:stop:count`` or ``v1,v2,...`` [km/h]."""
    import numpy as np
    if ":" in text:
        start, stop, count = parse_range(text, "km/h", "--speeds-kmh")
        return tuple(float(v) for v in np.linspace(start, stop, count))
    return tuple(parse_floats(text, "km/h", "--speeds-kmh"))


def cmd_postcritical(args) -> int:
    from ..studies.case import Joint
    from ..studies.taskpool import Engine
    from ..studies.postcritical import PostcriticalStudy, run_postcritical
    params = tuple(p[len("joint."):] if p.startswith("joint.") else p for p in args.param)
    joint = Joint(args.label or Path(args.joint).stem, args.joint, args.joint_map, params)
    try:                           # binds the joint map, types the parameters; nothing starts
        joint.spec.driver()
    except CosimError as exc:
        raise ConfigError(f"--joint {args.joint}: {exc}") from None
    if not Path(args.vehicle).is_file():
        raise ConfigError(f"--vehicle {args.vehicle}: no such FMU file (build ours with "
                          "`buscosim build`)")
    if args.mu is not None and args.tyre != "magic":
        raise ConfigError(f"--mu {args.mu}: the friction coefficient belongs to the magic "
                          f"tyre; with --tyre {args.tyre} it would change nothing (add --tyre "
                          "magic)")
    low, high, count = parse_range(args.gusts_n, "N", "--gusts-n")
    study = PostcriticalStudy(joint, args.load, _speeds(args.speeds_kmh), args.tyre,
                              parse_quantity(args.mu or "0.8", "1", "--mu"), args.vehicle,
                              (count, low, high), args.step_check)
    check_output_folder(args.out)
    reach_scheduler(args)
    bar = Progress("postcritical", len(study.speeds_kmh), "speed")
    try:
        info(f"{joint.name}, {study.load}, {study.tyre} tyres: Hopf point, then "
             f"{len(study.speeds_kmh)}+ speeds on " + (
                 f"the Dask cluster at {args.scheduler}" if args.scheduler else
                 f"{args.workers or os.cpu_count()} local workers"))
        s = run_postcritical(study, args.out, Engine(args.workers, args.scheduler,
                                                     fresh=args.fresh,
                                                     sandbox=sandbox_settings(args)),
                             progress=bar)
    except KeyboardInterrupt:
        bar.close()
        return interrupted_study(args.out, len(study.speeds_kmh), "speeds")
    bar.close()
    if s["counts"]["skipped"]:
        info(f"{s['counts']['skipped']} of {s['counts']['points']} speeds done before (kept in "
             f"{Path(args.out) / 'points'}; --fresh recomputes them)")
    out = Path(args.out)
    print(json_text({k: s.get(k) for k in ("v_crit_kmh", "frequency_hz", "lyapunov_1", "kind",
                                            "branch_side", "amplitude_exponent")}))
    for c in s.get("step_check") or []:
        print(f"step check: {c['sentence']}")
    if s.get("step_check_hopf"):
        hp = s["step_check_hopf"]
        print(f"step check: amplitude² fit over the step-checked speeds only (not the "
              f"tables' amplitude² fit {s.get('v_hopf_cosim_kmh') or float('nan'):.2f} km/h): "
              f"{hp['v_hopf_cosim_kmh']:.4f} km/h at 1 ms, "
              f"{hp['v_hopf_cosim_half_kmh']:.4f} at 0.5 ms, h -> 0: "
              f"{hp['extrapolated_kmh']:.4f} (V_crit {hp['v_crit_kmh']:.4f})")
    print(f"branches {out / 'branches.csv'}, safe gusts {out / 'safe_gust.csv'}, "
          f"diagram {out / 'bifurcation.png'}, report {out / 'report.md'}")
    if s["failed_speeds"]:
        info(f"{len(s['failed_speeds'])} speed(s) FAILED (see report.md)")
        return EXIT_MODEL
    return EXIT_OK


def add_parsers(sub) -> None:
    p = sub.add_parser("postcritical", help="limit cycles (shooting), Hopf kind (Lyapunov) and "
                       "the safe-gust basin of one joint FMU")
    p.add_argument("--joint", required=True, help="joint FMU (needs state get/set to be fast)")
    p.add_argument("--joint-map", default="", help="joint map of a third-party FMU")
    p.add_argument("--label", default="", help="design name in tables and plots; empty: the "
                   "file stem")
    p.add_argument("--load", default="empty", help="load case")
    p.add_argument("--tyre", default="linear", choices=("linear", "magic"), help="tyre model")
    p.add_argument("--step-check", action="store_true",
                   help="the speeds within 0.3 km/h of V_crit again at 0.5 ms: how much the "
                        "cycle amplitudes and safe gusts change (docs/step-check.md)")
    p.add_argument("--mu", default=None, help="friction coefficient of the magic tyre "
                   "(default 0.8; only with --tyre magic)")
    p.add_argument("--speeds-kmh", default="20:100:41", help="start:stop:count or v1,v2,... "
                   "(V_crit ± 0.1, 0.3, 1 km/h are added)")
    p.add_argument("--gusts-n", default="1e3:1.5e6:12", help="kicks of the return map and "
                   "the safe-gust search, low:high:count [N], log-spaced")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="joint FMU parameter with optional unit; repeatable")
    p.add_argument("--vehicle", default="fmus/vehicle.fmu", help="vehicle FMU")
    p.add_argument("--workers", type=int, default=None, help="local worker processes, forked "
                   "from this one; default: the cores")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the speeds on an existing Dask cluster, e.g. tcp://host:8786 "
                        "(FMUs travel through Dask: no shared folder needed)")
    add_scheduler_timeout(p)
    p.add_argument("--fresh", action="store_true", help="recompute every speed")
    p.add_argument("--out", required=True, help="output folder")
    add_sandbox_options(p)
    p.set_defaults(func=cmd_postcritical)
