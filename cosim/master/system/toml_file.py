"""System TOML files (docs/system-files.md): parsed into a :class:`~.spec.SystemSpec`, every
problem of the file collected before one ConfigError names them all."""
from __future__ import annotations

import dataclasses

import tomllib
from pathlib import Path

from cosim.master.errors import ConfigError
from cosim.master.model.info import INTERFACES
from cosim.master.model.units import unit_conversion
from cosim.master.sandbox.policy import SandboxSettings
from .spec import Connection, Event, Experiment, SystemSpec


def _parse_connection(item, i: int, problems: list):
    if isinstance(item, str):
        src, sep, dst = item.partition("->")
        if not sep:
            problems.append(f"connections[{i}] {item!r}: expected 'a.x -> b.y'")
            return None
        return Connection(src.strip().strip('"'), dst.strip().strip('"'))
    if isinstance(item, dict):
        keys = {"from", "to", "scale", "offset", "extrapolate", "unit", "convert"}
        unknown = set(item) - keys
        if unknown or "from" not in item or "to" not in item:
            problems.append(f"connections[{i}]: needs 'from' and 'to' (optional scale, offset, "
                            f"unit, convert, extrapolate); unknown keys {sorted(unknown)}")
            return None
        try:
            extra = item.get("extrapolate")
            scale, offset = float(item.get("scale", 1.0)), float(item.get("offset", 0.0))
            if "unit" in item:
                scale, offset = unit_conversion(str(item["unit"]))
            return Connection(item["from"], item["to"], scale, offset,
                              None if extra is None else bool(extra), item.get("unit"),
                              bool(item.get("convert", False)),
                              bool({"scale", "offset", "unit"} & set(item)))
        except ConfigError as exc:
            problems.append(f"connections[{i}]: {exc}")
            return None
        except (TypeError, ValueError):
            problems.append(f"connections[{i}]: scale and offset must be numbers")
            return None
    problems.append(f"connections[{i}]: expected a string or a table")
    return None


def read_toml(path) -> dict:
    """A TOML file as a dict; ConfigError naming the file if it cannot be read or parsed."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); TOML files "
                          "are UTF-8 -- save it as UTF-8") from None


def load_system(path) -> SystemSpec:
    """Read a system TOML file (syntax checks; :class:`System` does the semantic ones)."""
    path = Path(path)
    data = read_toml(path)
    problems = []
    unknown = set(data) - {"experiment", "components", "connections", "events", "record",
                           "sandbox"}
    if unknown:
        problems.append(f"unknown top-level keys {sorted(unknown)}; allowed: experiment, "
                        "components, connections, events, record, sandbox")
    comps, interfaces, accepted, told = {}, {}, set(), {}
    for name, comp in (data.get("components") or {}).items():
        if not isinstance(comp, dict) or "fmu" not in comp:
            problems.append(f"components.{name}: needs fmu = \"path.fmu\"")
            continue
        extra = set(comp) - {"fmu", "start", "interface", "accept_problems", "stop_time_defined"}
        if extra:
            problems.append(f"components.{name}: unknown keys {sorted(extra)}; allowed: fmu, "
                            "start, interface, accept_problems, stop_time_defined")
        if "stop_time_defined" in comp:
            if isinstance(comp["stop_time_defined"], bool):
                told[name] = comp["stop_time_defined"]
            else:
                problems.append(f"components.{name}.stop_time_defined: true or false")
        if not isinstance(comp.get("accept_problems", False), bool):
            problems.append(f"components.{name}.accept_problems: true or false")
        elif comp.get("accept_problems"):
            accepted.add(name)
        if "interface" in comp:
            if comp["interface"] not in INTERFACES:
                problems.append(f"components.{name}.interface = {comp['interface']!r}; use "
                                f"{' or '.join(INTERFACES)}")
            else:
                interfaces[name] = comp["interface"]
        comps[name] = (comp["fmu"], dict(comp.get("start", {})))
    if not comps:
        problems.append("no [components.NAME] with an fmu")
    conns = tuple(c for i, item in enumerate(data.get("connections", []))
                  if (c := _parse_connection(item, i, problems)) is not None)
    exp = _experiment(data.get("experiment", {}), problems)
    exp = dataclasses.replace(exp, sandbox=_sandbox(data.get("sandbox", {}), path.parent,
                                                    problems))
    events = tuple(Event(str(e.get("type", "")), {k: v for k, v in e.items() if k != "type"})
                   for e in data.get("events", []) if isinstance(e, dict))
    if problems:
        raise ConfigError(f"{path}: " + "; ".join(problems))
    return SystemSpec(comps, conns, exp, tuple(data.get("record", ())), events, path.parent,
                      interfaces, frozenset(accepted), told)


def _sandbox(table, base: Path, problems: list) -> SandboxSettings:
    """The ``[sandbox]`` table: mode, allow_read, allow_write (paths relative to the file's
    folder), allow_connect ("HOST:PORT"), allow_exec."""
    keys = {"mode", "allow_read", "allow_write", "allow_connect", "allow_exec", "memory_mb"}
    if not isinstance(table, dict):
        problems.append(f"sandbox: a table of {', '.join(sorted(keys))}")
        return SandboxSettings()
    if set(table) - keys:
        problems.append(f"sandbox: unknown keys {sorted(set(table) - keys)}; allowed: "
                        f"{', '.join(sorted(keys))}")
    lists = {}
    for key in ("allow_read", "allow_write", "allow_connect"):
        value = table.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            problems.append(f"sandbox.{key}: a list of strings")
            value = []
        lists[key] = tuple(str(base / v) if key != "allow_connect" else v for v in value)
    if not isinstance(table.get("allow_exec", False), bool):
        problems.append("sandbox.allow_exec: true or false")
    settings = SandboxSettings(str(table.get("mode", "auto")), lists["allow_read"],
                               lists["allow_write"], lists["allow_connect"],
                               table.get("allow_exec") is True, table.get("memory_mb"))
    problems += [p.replace("--sandbox-allow-connect", "sandbox.allow_connect")
                  .replace("--sandbox-memory-mb", "sandbox.memory_mb")
                  .replace("--sandbox ", "sandbox.mode = ") for p in settings.problems()]
    return settings


def _experiment(table: dict, problems: list) -> Experiment:
    allowed = {"start_s", "stop_s", "step_s", "algorithm", "extrapolate", "decimation", "order",
               "tolerance", "isolate", "step_timeout_s", "engine", "stop_time_defined"}
    unknown = set(table) - allowed
    if unknown:
        problems.append(f"experiment: unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    try:
        return Experiment(float(table.get("start_s", 0.0)), float(table.get("stop_s", 10.0)),
                          float(table.get("step_s", 1e-3)), str(table.get("algorithm", "gauss-seidel")),
                          bool(table.get("extrapolate", False)), int(table.get("decimation", 1)),
                          tuple(table.get("order", ())),
                          None if table.get("tolerance") is None else float(table["tolerance"]),
                          str(table.get("isolate", "auto")),
                          None if table.get("step_timeout_s") is None
                          else float(table["step_timeout_s"]), str(table.get("engine", "auto")),
                          _flag(table, "stop_time_defined", problems))
    except (TypeError, ValueError) as exc:
        problems.append(f"experiment: {exc}")
        return Experiment()


def _flag(table: dict, key: str, problems: list) -> bool:
    value = table.get(key, False)
    if not isinstance(value, bool):
        problems.append(f"experiment.{key} = {value!r}: true or false")
        return False
    return value
