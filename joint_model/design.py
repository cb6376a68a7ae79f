"""Valve designs as data: TOML files validated on load.

A design file names the line charge pressure, the temperature and the
circuit's components between the nodes ``X``, ``Y`` (the two cross-connected
lines) and the accumulator nodes it declares. Every problem of a file is
collected and reported at once, naming the file, the key and the allowed range.
See ``designs/*.toml`` for the shipped designs and the README for the format.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .geometry import Geometry

DESIGN_DIR = Path(__file__).parent / "designs"
BAR = 1e5


class DesignError(ValueError):
    """A design file is missing, unreadable or invalid (message lists every problem)."""


# key: (required, low, high); bounds inclusive, None = unbounded
_TOP = {"name": (True, None, None), "description": (False, None, None),
        "charge_pressure_bar": (True, 0.5, 300.0), "temperature_c": (False, -40.0, 120.0),
        "k_mech_nm_per_rad": (False, 0.0, 1e8), "geometry": (False, None, None), "friction": (False, None, None),
        "end_stop": (False, None, None), "fluid": (False, None, None), "accumulator": (False, None, None),
        "laminar": (False, None, None), "relief": (False, None, None), "check": (False, None, None),
        "shuttle": (False, None, None), "proportional_valve": (False, None, None)}
_GEOMETRY = {f.name: (False, 0.0, 10.0) for f in dataclasses.fields(Geometry)}
_FRICTION = {"preload_n": (False, 0.0, 1e5), "pressure_coeff_n_per_pa": (False, 0.0, 1e-2),
             "viscous_ns_per_m": (False, 0.0, 1e6), "coulomb_velocity_mps": (False, 1e-6, 1.0)}
_END_STOP = {"stiffness_nm_per_rad": (False, 0.0, 1e10), "damping_nms_per_rad": (False, 0.0, 1e8)}
_FLUID = {"air_fraction": (False, 0.0, 0.2), "air_polytropic_index": (False, 1.0, 1.4),
          "hose_bulk_modulus_pa": (False, 1e7, 1e11)}
_ACCUMULATOR = {"node": (True, None, None), "precharge_volume_l": (True, 1e-3, 100.0),
                "precharge_pressure_bar": (True, 0.0, 300.0),
                "charge_pressure_bar": (False, 0.0, 300.0), "polytropic_index": (False, 1.0, 1.67)}
_LAMINAR = {"a": (True, None, None), "b": (True, None, None),
            "conductance_m3_per_s_pa": (False, 0.0, 1e-5),
            "damping_nms_per_rad": (False, 1.0, 1e8), "angle_gain_max": (False, 1.0, 100.0),
            "angle_gain_from_deg": (False, 0.0, 90.0), "angle_gain_to_deg": (False, 0.0, 90.0)}
_RELIEF = {"a": (True, None, None), "b": (True, None, None), "two_way": (False, None, None),
           "crack_bar": (True, 0.0, 1000.0), "full_bar": (True, 0.0, 1000.0),
           "area_mm2": (True, 0.0, 1e4)}
_CHECK = {"a": (True, None, None), "b": (True, None, None), "crack_bar": (True, 0.0, 100.0),
          "full_bar": (True, 0.0, 100.0), "area_mm2": (True, 0.0, 1e4)}
_SHUTTLE = {"supply": (True, None, None), "conductance_m3_per_s_pa": (True, 0.0, 1e-5),
            "override_bar": (False, 0.0, 100.0), "full_bar": (False, 0.0, 100.0)}
_PROP = {"a": (True, None, None), "b": (True, None, None),
         "c_low_nms_per_rad": (True, 1.0, 1e8), "c_high_nms_per_rad": (True, 1.0, 1e8),
         "v_low_kmh": (True, 0.0, 300.0), "v_high_kmh": (True, 0.0, 300.0),
         "angle_gain_max": (False, 1.0, 100.0), "angle_gain_from_deg": (False, 0.0, 90.0),
         "angle_gain_to_deg": (False, 0.0, 90.0), "time_constant_s": (True, 1e-4, 10.0)}


#: values of the optional keys when a design file leaves them out (the one place of them)
DEFAULTS = {
    "fluid": {"air_fraction": 0.002, "air_polytropic_index": 1.0, "hose_bulk_modulus_pa": 0.5e9},
    "accumulator": {"polytropic_index": 1.4},
    "friction": {"preload_n": 150.0, "pressure_coeff_n_per_pa": 5e-6, "viscous_ns_per_m": 1000.0,
                 "coulomb_velocity_mps": 5e-3},
    "end_stop": {"stiffness_nm_per_rad": 2e6, "damping_nms_per_rad": 2e4},
    "laminar": {"angle_gain_max": 1.0, "angle_gain_from_deg": 0.0, "angle_gain_to_deg": 90.0},
    "relief": {"two_way": True},
    "shuttle": {"override_bar": 2.0, "full_bar": 3.0},
    "proportional_valve": {"angle_gain_max": 1.0, "angle_gain_from_deg": 0.0,
                           "angle_gain_to_deg": 90.0},
}


def value(kind: str, table: dict, key: str):
    """``table[key]``, or the default of an optional key of a ``kind`` table."""
    return table[key] if key in table else DEFAULTS[kind][key]


@dataclass(frozen=True)
class Design:
    """A validated valve design; tables are plain dicts with SI-unit keys as in the file."""

    name: str
    description: str
    charge_pressure_bar: float
    temperature_c: float
    k_mech_nm_per_rad: float
    geometry: Geometry
    friction: dict
    end_stop: dict
    fluid: dict
    accumulators: tuple
    laminar: tuple
    relief: tuple
    check: tuple
    shuttle: dict | None
    proportional_valve: dict | None
    source: str = field(default="", compare=False)

    @property
    def nodes(self) -> tuple:
        """Node names: the lines X, Y, then the accumulators in file order."""
        return ("X", "Y") + tuple(a["node"] for a in self.accumulators)


def _check_table(where: str, table, schema: dict, problems: list) -> dict:
    if not isinstance(table, dict):
        problems.append(f"{where}: expected a table, got {type(table).__name__}")
        return {}
    for key in table:
        if key not in schema:
            problems.append(f"{where}: unknown key {key!r}; allowed: {', '.join(sorted(schema))}")
    for key, (required, lo, hi) in schema.items():
        if key not in table:
            if required:
                problems.append(f"{where}: missing key {key!r}")
            continue
        value = table[key]
        if lo is None and hi is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            problems.append(f"{where}.{key} = {value!r}: expected a number in [{lo}, {hi}]")
        elif not lo <= value <= hi:
            problems.append(f"{where}.{key} = {value!r} is outside the allowed range [{lo}, {hi}]")
    return table


def _check_list(data: dict, key: str, schema: dict, problems: list) -> tuple:
    items = data.get(key, [])
    if not isinstance(items, list):
        problems.append(f"{key}: expected an array of tables ([[{key}]])")
        return ()
    return tuple(dict(_check_table(f"{key}[{i}]", t, schema, problems)) for i, t in enumerate(items))


def _consistency(d: dict, problems: list) -> None:
    nodes = {"X", "Y"} | {a.get("node") for a in d["accumulator"]}
    for key in ("laminar", "relief", "check", "proportional_valve"):
        items = d[key] if isinstance(d[key], tuple) else ((d[key],) if d[key] else ())
        for i, item in enumerate(items):
            for port in ("a", "b"):
                if port in item and item[port] not in nodes:
                    problems.append(f"{key}[{i}].{port} = {item[port]!r}: unknown node; "
                                    f"nodes are {sorted(n for n in nodes if n)}")
    for i, lam in enumerate(d["laminar"]):
        given = [k for k in ("conductance_m3_per_s_pa", "damping_nms_per_rad") if k in lam]
        if len(given) != 1:
            problems.append(f"laminar[{i}]: give exactly one of conductance_m3_per_s_pa, "
                            "damping_nms_per_rad")
        elif "damping_nms_per_rad" in lam and {lam["a"], lam["b"]} != {"X", "Y"}:
            problems.append(f"laminar[{i}]: damping_nms_per_rad is only defined between X and Y")
    charge = d.get("charge_pressure_bar", 0)
    for i, r in enumerate(d["relief"]):
        if r.get("full_bar", 0) <= r.get("crack_bar", 0):
            problems.append(f"relief[{i}]: full_bar must be > crack_bar")
        if r.get("crack_bar", math.inf) <= charge:
            problems.append(f"relief[{i}].crack_bar = {r.get('crack_bar')} bar must be above "
                            f"charge_pressure_bar = {charge} bar (the valve would be open at rest)")
    for i, c in enumerate(d["check"]):
        if c.get("full_bar", 0) <= c.get("crack_bar", 0):
            problems.append(f"check[{i}]: full_bar must be > crack_bar")
    for i, a in enumerate(d["accumulator"]):
        p_ch = a.get("charge_pressure_bar", charge)
        if a.get("precharge_pressure_bar", 0) > p_ch:
            problems.append(f"accumulator[{i}]: precharge_pressure_bar must be <= its charge "
                            f"pressure ({p_ch} bar)")
    geo = Geometry(**{k: float(v) for k, v in d["geometry"].items()}) if not problems else None
    if geo is not None:
        problems.extend(f"geometry: {p}" for p in geo.problems())


def design_from_dict(data: dict, source: str = "<dict>") -> Design:
    """Validate ``data`` (the parsed TOML) and build a :class:`Design`."""
    problems: list[str] = []
    _check_table("(top level)", data, _TOP, problems)
    d = {
        "geometry": _check_table("geometry", data.get("geometry", {}), _GEOMETRY, problems),
        "friction": _check_table("friction", data.get("friction", {}), _FRICTION, problems),
        "end_stop": _check_table("end_stop", data.get("end_stop", {}), _END_STOP, problems),
        "fluid": _check_table("fluid", data.get("fluid", {}), _FLUID, problems),
        "accumulator": _check_list(data, "accumulator", _ACCUMULATOR, problems),
        "laminar": _check_list(data, "laminar", _LAMINAR, problems),
        "relief": _check_list(data, "relief", _RELIEF, problems),
        "check": _check_list(data, "check", _CHECK, problems),
        "shuttle": _check_table("shuttle", data["shuttle"], _SHUTTLE, problems)
        if "shuttle" in data else None,
        "proportional_valve": _check_table("proportional_valve", data["proportional_valve"],
                                           _PROP, problems) if "proportional_valve" in data else None,
        "charge_pressure_bar": data.get("charge_pressure_bar"),
    }
    if not problems:
        _consistency(d, problems)
    if problems:
        raise DesignError(f"{source}: " + "; ".join(problems))
    return Design(
        name=str(data["name"]), description=str(data.get("description", "")),
        charge_pressure_bar=float(data["charge_pressure_bar"]),
        temperature_c=float(data.get("temperature_c", 40.0)),
        k_mech_nm_per_rad=float(data.get("k_mech_nm_per_rad", 0.0)),
        geometry=Geometry(**{k: float(v) for k, v in d["geometry"].items()}),
        friction=dict(d["friction"]), end_stop=dict(d["end_stop"]), fluid=dict(d["fluid"]),
        accumulators=d["accumulator"], laminar=d["laminar"], relief=d["relief"], check=d["check"],
        shuttle=d["shuttle"], proportional_valve=d["proportional_valve"], source=source)


def load_design(path_or_name) -> Design:
    """Load a design from a TOML path, or by name from the shipped ``designs/`` folder."""
    path = Path(path_or_name)
    if not path.suffix:
        path = DESIGN_DIR / f"{path_or_name}.toml"
        if not path.exists():
            raise DesignError(f"unknown design {path_or_name!r}; shipped: {', '.join(shipped_designs())}")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise DesignError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise DesignError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); design "
                          "files are TOML in UTF-8 -- save it as UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{path}: not valid TOML ({exc})") from None
    return design_from_dict(data, str(path))


def shipped_designs() -> list[str]:
    """Names of the designs in ``designs/``."""
    return sorted(p.stem for p in DESIGN_DIR.glob("*.toml"))


def design_with(data: dict, values: dict) -> dict:
    """A copy of the parsed design ``data`` with ``values`` ({path: value}) put in place.

    A path is a tuple of keys and list indices into the file's tables, e.g.
    ``("laminar", 0, "damping_nms_per_rad")`` or ``("temperature_c",)``; a table the file
    left out (``[friction]``) is created.
    """
    import copy
    out = copy.deepcopy(data)
    for path, val in values.items():
        node = out
        for key in path[:-1]:
            node = node[key] if isinstance(key, int) else node.setdefault(key, {})
        node[path[-1]] = val
    return out


def _toml_value(v) -> str:
    import json
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    return json.dumps(str(v), ensure_ascii=False)     # a TOML basic string


def design_to_toml(data: dict) -> str:
    """A design (the parsed dict) as TOML text that :func:`load_design` reads back."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items()
             if not isinstance(v, (dict, list))]
    for key, v in data.items():
        tables = [v] if isinstance(v, dict) else v if isinstance(v, list) else []
        for table in tables:
            lines += ["", f"[{key}]" if isinstance(v, dict) else f"[[{key}]]"]
            lines += [f"{k} = {_toml_value(x)}" for k, x in table.items()]
    return "\n".join(lines) + "\n"
