"""Tune files: the joint, the free and fixed parameters, the requirements and the objective.

```toml
[tune]
joint = "fmus/joint_A.fmu"     # or design = "my_valve.toml" (its FMU is built once)
loads = ["empty", "full"]
trials = 60
[free]                          # [low, high] or [low, high, "log"]; units allowed
"laminar1_damping_nms_per_rad" = ["2e3 N*m*s/rad", "8e4 N*m*s/rad", "log"]
[fixed]
"temperature_c" = "20 degC"
[require]
v_crit_kmh = ">= 80"
safe_gust_n = { at_kmh = 60, min = "20 kN" }
[minimize]
objective = "c_eq_nms_per_rad"
```
Every problem of a file is reported at once (ConfigError), before any trial runs.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from vehicle_model.params import LOAD_CASES

from ...bus.jointdrive import JointSpec
from ...bus.scenario import GUST_FORCE_N
from ...bus.system import DEFAULT_VEHICLE_FMU, bus_fmu_info
from ...master import (
    Assignment, ConfigError, CosimError, convert, load_model_info, name_problems, parse_quantity,
    read_toml, variable_unit)
from .design import design_fmu, keep_built
from .trial import PRESSURE_OUTPUTS, metric_key
from ...bus.metrics import (C_EQ, ENERGY, GROWTH_RATE, K_EQ, PEAK_PRESSURE, PEAK_THETA,
                           PEAK_TORQUE, SAFE_GUST, STEP_CHANGE, V_CRIT)
from ...bus.metrics import Metric as Reported


@dataclass(frozen=True)
class Metric:
    """A quantity a trial computes: the reported number (:mod:`cosim.bus.metrics`: name,
    unit, description) and what computes it; whether it needs a speed."""

    metric: Reported
    source: str               # "id" (identification + map), "gust" (run), "safe_gust"

    @property
    def unit(self) -> str:
        return self.metric.unit

    @property
    def description(self) -> str:
        return self.metric.description

    @property
    def needs_speed(self) -> bool:
        return self.source != "id"


#: every metric a requirement or the objective may name: the reported numbers' table, each
#: with what computes it
METRICS = {m.name: Metric(m, source) for m, source in (
    (V_CRIT, "id"), (C_EQ, "id"), (K_EQ, "id"), (PEAK_PRESSURE, "gust"), (ENERGY, "gust"),
    (PEAK_TORQUE, "gust"), (PEAK_THETA, "gust"), (GROWTH_RATE, "gust"),
    (SAFE_GUST, "safe_gust"), (STEP_CHANGE, "gust"))}
V_MAX_KMH = 300.0            # the map's search limit: "stable up to" counts as this speed
TUNE_KEYS = {"joint", "design", "vehicle_fmu", "joint_map", "loads", "trials", "seed",
             "gust_n", "stop_s"}


@dataclass(frozen=True)
class Free:
    """A free parameter: bounds in the FMU's unit ``unit``, log scale or not, start value."""

    name: str
    low: float
    high: float
    log: bool
    unit: str
    start: float | None

    def value(self, u: float) -> float:
        """The value at ``u`` in [0, 1] of the bounds (log-spaced when ``log``)."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return self.low * (self.high / self.low) ** u
        return self.low + u * (self.high - self.low)

    def position(self, value: float) -> float:
        """The inverse of :meth:`value` (outside [0, 1] for a value out of bounds)."""
        if self.log:
            return math.log(value / self.low) / math.log(self.high / self.low) if value > 0 \
                else -math.inf
        return (value - self.low) / (self.high - self.low)


@dataclass(frozen=True)
class Requirement:
    """``metric`` (at ``at_kmh`` for run metrics) ``op`` ``limit`` on every load."""

    metric: str
    op: str                   # ">=" or "<="
    limit: float              # in the metric's unit
    at_kmh: float | None = None

    @property
    def key(self) -> str:
        return metric_key(self.metric, self.at_kmh)

    def describe(self) -> str:
        at = f" at {self.at_kmh:g} km/h" if self.at_kmh is not None else ""
        return f"{self.metric}{at} {self.op} {self.limit:g} {METRICS[self.metric].unit}"

    def margin(self, value) -> float:
        """Relative shortfall: <= 0 when met; 1.0 for a missing value."""
        if value is None:
            return 1.0
        scale = max(abs(self.limit), 1e-9)
        return (self.limit - value) / scale if self.op == ">=" else (value - self.limit) / scale


@dataclass(frozen=True)
class TuneSpec:
    """A validated tune file."""

    source: str
    joint_fmu: str
    vehicle_fmu: str
    loads: tuple
    free: tuple               # of Free
    requirements: tuple       # of Requirement
    objective: str
    objective_at_kmh: float | None = None
    fixed: tuple = ()         # "NAME=VALUE" texts
    joint_map: str = ""
    trials: int = 60
    seed: int = 1
    gust_n: float = GUST_FORCE_N
    stop_s: float = 30.0
    design: str = ""          # the design file tuned ("" for an FMU)

    @property
    def objective_key(self) -> str:
        return metric_key(self.objective, self.objective_at_kmh)

    def speeds(self, source: str) -> tuple:
        """The speeds at which metrics of ``source`` are needed."""
        wanted = [(r.metric, r.at_kmh) for r in self.requirements] + \
            [(self.objective, self.objective_at_kmh)]
        return tuple(sorted({v for m, v in wanted if METRICS[m].source == source}))


_CONDITION = re.compile(r"^\s*(>=|<=)\s*(.+)$")


def _requirement(name: str, raw, problems: list) -> list:
    where = f"require.{name}"
    if name not in METRICS:
        problems.append(f"{where}: unknown requirement; known: {', '.join(METRICS)}")
        return []
    metric = METRICS[name]
    conds, at = [], None
    if isinstance(raw, str):
        m = _CONDITION.match(raw)
        if not m:
            problems.append(f"{where} = {raw!r}: write '>= VALUE' or '<= VALUE' (units allowed)")
            return []
        conds = [(m.group(1), m.group(2))]
    elif isinstance(raw, dict):
        bad = [k for k in raw if k not in ("at_kmh", "min", "max")]
        if bad:
            problems.append(f"{where}: unknown key(s) {bad}; use at_kmh, min, max")
        conds = [(op, raw[k]) for k, op in (("min", ">="), ("max", "<=")) if k in raw]
        if "at_kmh" in raw:
            at = _number(raw["at_kmh"], "km/h", f"{where}.at_kmh", problems)
    else:
        problems.append(f"{where} = {raw!r}: give '>= VALUE' or a table {{min = …, max = …}}")
    if not conds:
        problems.append(f"{where}: give a bound ('>= VALUE', or min/max in a table)")
    if metric.needs_speed and at is None:
        problems.append(f"{where}: this metric comes from a run; say at which speed, e.g. "
                        f"{name} = {{ at_kmh = 60, min = … }}")
    if not metric.needs_speed and at is not None:
        problems.append(f"{where}.at_kmh: {name} does not depend on a speed; leave it out")
        at = None
    out = []
    for op, text in conds:
        limit = _number(text, metric.unit, where, problems)
        if limit is not None:
            out.append(Requirement(name, op, limit, at))
    return out


def _number(text, unit: str, where: str, problems: list) -> float | None:
    try:
        value = parse_quantity(text, unit, where)
    except ConfigError as exc:
        problems.append(str(exc))
        return None
    if not math.isfinite(value):
        problems.append(f"{where} = {text!r}: not a finite number")
        return None
    return value


def _free(name: str, raw, var, problems: list) -> Free | None:
    where = f"free.{name}"
    if not isinstance(raw, list) or len(raw) not in (2, 3) or (len(raw) == 3 and raw[2] != "log"):
        problems.append(f"{where} = {raw!r}: give [low, high] or [low, high, \"log\"]")
        return None
    if var.causality != "parameter":
        problems.append(f"{where}: {var.name} is an {var.causality} (driven by the vehicle); "
                        "only parameters can be tuned")
        return None
    if var.type != "Real":
        problems.append(f"{where}: {var.name} is {var.type}; only Real parameters can be free")
        return None
    try:
        low, high = (float(convert(Assignment("joint", name, str(x), "free"), var)) for x in raw[:2])
    except ConfigError as exc:
        problems.append(f"{where}: {str(exc).replace(f'free joint.{name}: ', '')}")
        return None
    log = len(raw) == 3
    if not low < high:
        problems.append(f"{where}: bounds reversed or equal ({low:g} >= {high:g}); give [low, high]")
        return None
    if log and low <= 0:
        problems.append(f"{where}: a log scale needs low > 0 (got {low:g})")
        return None
    start = float(var.start) if var.start is not None else None
    return Free(name, low, high, log, variable_unit(var), start)


def _tune_table(data: dict, base: Path, problems: list) -> dict:
    t = dict(data.get("tune", {}))
    problems += [f"tune.{k}: unknown key; keys: {', '.join(sorted(TUNE_KEYS))}"
                 for k in t if k not in TUNE_KEYS]
    if ("joint" in t) == ("design" in t):
        problems.append("tune: give exactly one of joint = \"F.fmu\" or design = \"valve.toml\"")
    loads = t.get("loads", ["empty"])
    if not isinstance(loads, list) or not loads or any(x not in LOAD_CASES for x in loads):
        problems.append(f"tune.loads = {loads!r}: give a list of {', '.join(sorted(LOAD_CASES))}")
        loads = ["empty"]
    trials = t.get("trials", 60)
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 8:
        problems.append(f"tune.trials = {trials!r}: give a whole number >= 8 (the budget)")
        trials = 60
    seed = t.get("seed", 1)
    if isinstance(seed, bool) or not isinstance(seed, int):
        problems.append(f"tune.seed = {seed!r}: give a whole number")
        seed = 1
    gust_n = _number(t.get("gust_n", GUST_FORCE_N), "N", "tune.gust_n", problems)
    stop_s = _number(t.get("stop_s", 30.0), "s", "tune.stop_s", problems)
    from ..kernel import MIN_STOP_S
    if stop_s is not None and stop_s < MIN_STOP_S:
        problems.append(f"tune.stop_s = {stop_s:g} s: gust runs need >= {MIN_STOP_S:g} s")
    vehicle = Path(str(t.get("vehicle_fmu", DEFAULT_VEHICLE_FMU)))
    if "vehicle_fmu" in t and not vehicle.is_absolute():
        vehicle = base / vehicle
    paths = {k: (Path(str(t[k])) if Path(str(t[k])).is_absolute() else base / str(t[k]))
             for k in ("joint", "design") if k in t}
    return {"loads": tuple(dict.fromkeys(loads)), "trials": trials, "seed": seed,
            "gust_n": gust_n or GUST_FORCE_N, "stop_s": stop_s or 30.0,
            "vehicle": str(vehicle), "joint_map": str(t.get("joint_map", "")),
            "joint": str(paths.get("joint", "")), "design": str(paths.get("design", ""))}


def _parameters(data: dict, info, paths: dict | None, problems: list) -> tuple:
    free_raw, fixed_raw = dict(data.get("free", {})), dict(data.get("fixed", {}))
    if not free_raw:
        problems.append("free: give at least one parameter, e.g. \"NAME\" = [low, high]")
    names = list(free_raw) + list(fixed_raw)
    problems += [f"free/fixed: {p}" for p in name_problems(info, names)]
    problems += [f"fixed.{n}: also in [free]; a parameter is free or fixed, not both"
                 for n in fixed_raw if n in free_raw]
    if paths is not None:
        problems += [f"free/fixed.{n}: not a value of the design file, so best_design.toml "
                     "could not hold it; tune an FMU (joint = ...) to change it"
                     for n in names if n in info.variables and n not in paths]
    free = []
    for name, raw in free_raw.items():
        var = info.variables.get(name)
        if var is not None and var.causality in ("parameter", "input"):
            f = _free(name, raw, var, problems)
            free += [f] if f else []
    fixed = tuple(f"{n}={v}" for n, v in fixed_raw.items())
    return tuple(free), fixed


#: what a run metric needs of the joint FMU: an output whose name ends so
NEEDS_OUTPUT = {"peak_pressure_bar": PRESSURE_OUTPUTS,
                "energy_dissipated_j": ("energy_dissipated_j",)}


def _check_outputs(info, metrics, problems: list) -> None:
    outs = [n for n, v in info.variables.items() if v.causality == "output"]
    for metric in sorted(metrics & set(NEEDS_OUTPUT)):
        if not any(n.endswith(NEEDS_OUTPUT[metric]) for n in outs):
            problems.append(f"{metric}: {info.path.name} has no output named *"
                            + " or *".join(NEEDS_OUTPUT[metric])
                            + f"; its outputs: {', '.join(outs)}")


def _objective(data: dict, problems: list) -> tuple[str, float | None]:
    raw = dict(data.get("minimize", {}))
    problems += [f"minimize.{k}: unknown key; use objective, at_kmh" for k in raw
                 if k not in ("objective", "at_kmh")]
    name = str(raw.get("objective", ""))
    if name not in METRICS:
        problems.append(f"minimize.objective = {name!r}: known: {', '.join(METRICS)}")
        return "c_eq_nms_per_rad", None
    at = _number(raw["at_kmh"], "km/h", "minimize.at_kmh", problems) if "at_kmh" in raw else None
    if METRICS[name].needs_speed and at is None:
        problems.append(f"minimize: {name} comes from a run; add at_kmh = SPEED")
    return name, at if METRICS[name].needs_speed else None


def load_tune(path, fmu_dir) -> TuneSpec:
    """Read and validate a tune file; a design file's FMU is built into ``fmu_dir``."""
    path = Path(path)
    data = read_toml(path)
    problems = [f"unknown top-level table {k!r}; use tune, free, fixed, require, minimize"
                for k in data if k not in ("tune", "free", "fixed", "require", "minimize")]
    t = _tune_table(data, path.parent, problems)
    joint, paths = t["joint"], None
    if t["design"]:
        joint, paths = design_fmu(t["design"], fmu_dir, problems)
    info = None
    if joint:
        try:
            info = load_model_info(joint)
        except CosimError as exc:
            problems.append(f"tune.joint: {exc}")
    free, fixed = _parameters(data, info, paths, problems) if info else ((), ())
    if info is not None and not [p for p in problems if p.startswith("free/fixed")]:
        try:                 # the map binds, the fixed values convert
            JointSpec(joint, t["joint_map"], fixed, "fixed").driver().close()
        except CosimError as exc:
            problems.append(f"tune.joint {joint}: {exc}".replace("--joint-map", "tune.joint_map"))
    requirements = [r for name, raw in dict(data.get("require", {})).items()
                    for r in _requirement(name, raw, problems)]
    if info is not None:
        _check_outputs(info, {r.metric for r in requirements}
                       | {str(dict(data.get("minimize", {})).get("objective", ""))}, problems)
    if not requirements:
        problems.append("require: give at least one requirement, e.g. v_crit_kmh = \">= 80\"")
    objective, at = _objective(data, problems)
    try:
        bus_fmu_info(t["vehicle"], "tune.vehicle_fmu")
    except CosimError as exc:
        problems.append(f"tune.vehicle_fmu: {exc}")
    if problems:
        keep_built(joint, None)               # a design's FMU built for nothing: removed
        raise ConfigError(f"{path}: " + "; ".join(dict.fromkeys(problems)))
    joint = keep_built(joint, fmu_dir)
    return TuneSpec(str(path), joint, t["vehicle"], t["loads"], free, tuple(requirements),
                    objective, at, fixed, t["joint_map"], t["trials"], t["seed"], t["gust_n"],
                    t["stop_s"], t["design"])
