"""Sweep files: the analysis, its options, the axes whose product gives the points, extra points.

```toml
[sweep]
analysis = "gust"        # "gust" (run + verdict), "linearize" (c, k), "critical-speed"
stop_s = 30.0            # analysis options
gust_n = 1000.0
joint_map = ""           # optional: a joint map for every joint FMU
[axes]
joint = ["fmus/joint_A.fmu", "fmus/joint_B.fmu"]     # relative to the sweep file
load = ["empty", "full"]
speed_kmh = [40, 60]
"joint.temperature_c" = [-20, 20, 80]                 # any joint parameter, units allowed
[[points]]
joint = "fmus/joint_D.fmu"
load = "full"
speed_kmh = 80
```
Every problem of a file is reported at once (ConfigError), before anything runs.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

from vehicle_model.params import LOAD_CASES

from ...bus.jointdrive import JointSpec
from ...bus.system import DEFAULT_VEHICLE_FMU
from ...master import ConfigError, CosimError, load_model_info, read_toml
from ..taskpool import task_key

ANALYSES = {"gust": {"stop_s": 30.0, "gust_n": 1000.0, "gust_at_s": 5.0, "step_s": 1e-3},
            "linearize": {"amp_deg": 0.1},
            "critical-speed": {"amp_deg": 0.1, "v_max_kmh": 300.0},
            "noop": {}}                       # the engine alone (benchmarks/sweep_scaling.py)
BASE_AXES = ("joint", "load", "speed_kmh")
DEFAULTS = {"load": "empty", "speed_kmh": 40.0}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: analysis, options, the points, where the FMUs are."""

    analysis: str
    options: dict
    points: tuple                 # of dicts: joint (path), load, speed_kmh, params {NAME: text}
    vehicle_fmu: str
    joint_map: str = ""
    source: str = ""
    axes: tuple = field(default=())   # axis names in file order (for the results table)


def _values(name, value, problems) -> list:
    if not isinstance(value, list) or not value:
        problems.append(f"axes.{name}: give a non-empty list of values")
        return []
    return value


def _point(raw: dict, base: Path, where: str, problems: list) -> dict:
    p = {"joint": None, "load": DEFAULTS["load"], "speed_kmh": DEFAULTS["speed_kmh"], "params": {}}
    for key, value in raw.items():
        if key == "joint":
            path = Path(str(value))
            p["joint"] = str(path if path.is_absolute() else base / path)
        elif key == "load":
            p["load"] = str(value)
        elif key == "speed_kmh":
            try:
                p["speed_kmh"] = float(value)
            except (TypeError, ValueError):
                problems.append(f"{where}: speed_kmh = {value!r} is not a number")
        elif key.startswith("joint."):
            p["params"][key.removeprefix("joint.")] = str(value)
        else:
            problems.append(f"{where}: unknown key {key!r}; use joint, load, speed_kmh or "
                            "joint.PARAMETER")
    if p["joint"] is None:
        problems.append(f"{where}: no joint FMU")
    if p["load"] not in LOAD_CASES:
        problems.append(f"{where}: unknown load {p['load']!r}; valid: {sorted(LOAD_CASES)}")
    return p


def _check_fmus(points, joint_map: str, problems: list) -> None:
    """Every joint FMU loads and binds, every parameter name and value is valid (once each)."""
    checked = set()
    for p in points:
        key = (p["joint"], tuple(sorted(p["params"].items())))
        if p["joint"] is None or key in checked:
            continue
        checked.add(key)
        try:
            JointSpec(p["joint"], joint_map, tuple(f"{k}={v}" for k, v in p["params"].items()),
                      "axes").driver()
        except Exception as exc:            # a CosimError subclass: named by path and key
            text = str(exc).replace("map it with --joint-map ", "map it with sweep.joint_map = ")
            text += (" (set FMU parameters as axes.\"joint.NAME\" = [...])"
                     if "unknown parameter" in text else "")
            problems.append(f"joint {p['joint']}: {text}")


def load_sweep(path) -> SweepSpec:
    """Read and validate a sweep file."""
    path = Path(path)
    data = read_toml(path)
    problems = [f"unknown top-level key {k!r}; use sweep, axes, points"
                for k in data if k not in ("sweep", "axes", "points")]
    sweep = dict(data.get("sweep", {}))
    analysis = str(sweep.pop("analysis", "gust"))
    if analysis not in ANALYSES:
        problems.append(f"sweep.analysis = {analysis!r}; use one of {', '.join(ANALYSES)}")
        analysis = "gust"
    vehicle = str(sweep.pop("vehicle_fmu", ""))
    joint_map = str(sweep.pop("joint_map", ""))
    options = dict(ANALYSES[analysis])
    check = sweep.pop("step_check", False)      # only when asked: earlier points keep their keys
    if not isinstance(check, bool) or (check and analysis != "gust"):
        problems.append(f"sweep.step_check = {check!r}: true or false, for the gust analysis "
                        "(each point again at half the step: docs/step-check.md)")
    elif check:
        options["step_check"] = 1.0
    for key, value in sweep.items():
        if key not in options:
            problems.append(f"sweep.{key}: unknown option for {analysis}; "
                            f"options: {', '.join(options) or 'none'}")
        elif not isinstance(value, (int, float)) or isinstance(value, bool):
            problems.append(f"sweep.{key} = {value!r} must be a number")
        else:
            options[key] = float(value)
    axes = data.get("axes", {})
    names = list(axes)
    lists = [_values(n, axes[n], problems) for n in names]
    points = [_point(dict(zip(names, combo)), path.parent, f"axes point {i}", problems)
              for i, combo in enumerate(itertools.product(*lists))] if names else []
    points += [_point(raw, path.parent, f"points[{i}]", problems)
               for i, raw in enumerate(data.get("points", []))]
    if not points:
        problems.append("no points: give [axes] (with joint) or [[points]]")
    # the FMUs and parameters are checked even where an empty axis leaves no points
    full = [(n, v) for n, v in zip(names, lists) if v]
    check = [_point(dict(zip([n for n, _ in full], combo)), path.parent, "", [])
             for combo in itertools.product(*[v for _, v in full])] if full else []
    _check_fmus(points + check, joint_map, problems)
    veh = Path(vehicle) if vehicle else Path(DEFAULT_VEHICLE_FMU)
    veh = veh if veh.is_absolute() or not vehicle else path.parent / veh
    if analysis == "gust":                 # checked with the rest, before any worker starts
        try:
            load_model_info(veh)
        except CosimError as exc:
            problems.append(f"sweep.vehicle_fmu: {exc}")
    if problems:
        raise ConfigError(f"{path}: " + "; ".join(dict.fromkeys(problems)))
    return SweepSpec(analysis, options, tuple(points), str(veh), joint_map, str(path),
                     tuple(names))


def sha256_of(path) -> str:
    return load_model_info(path).sha256


def point_key(spec: SweepSpec, point: dict, shas: dict) -> str:
    """The identity of a point's result: point, FMU contents, analysis and buscosim version."""
    return task_key({"analysis": spec.analysis, "options": spec.options,
                     "joint_map": spec.joint_map, "joint": shas[point["joint"]],
                     "vehicle": shas.get(spec.vehicle_fmu), "load": point["load"],
                     "speed_kmh": point["speed_kmh"], "params": point["params"]})
