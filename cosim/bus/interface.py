"""The standard joint interface and joint maps (the one place of the bus's variable names).

The standard joint interface is ``theta_rad``, ``theta_dot_radps``, ``speed_mps``
(inputs) and ``torque_nm`` (output, resisting: M ≈ c s + k θ). A *joint map*
renames it for FMUs from other tools: ``theta_rad=phi,torque_nm=Mz*-1`` means the
FMU's ``phi`` carries θ and θ_std = phi × 1, and torque_nm = Mz × (−1). Only
``theta_rad``, ``theta_dot_radps`` and ``torque_nm`` are required; ``speed_mps``
and the extra outputs are used when present. The vehicle's names come from
:mod:`vehicle_model.interface`.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

from vehicle_model import interface as vehicle

from ..master import ConfigError, ModelInfo, SystemStructureError

VEHICLE = "vehicle"        # instance names of the bus system
JOINT = "joint"
VEHICLE_GUST_INPUT = f"{VEHICLE}.{vehicle.GUST_INPUT}"
VEHICLE_STEER_INPUT = f"{VEHICLE}.{vehicle.STEER_INPUT}"
VEHICLE_THETA = f"{VEHICLE}.{vehicle.THETA_OUTPUT}"
VEHICLE_THETA_DOT = f"{VEHICLE}.{vehicle.THETA_DOT_OUTPUT}"
JOINT_TORQUE = f"{JOINT}.torque_nm"     # the recorded torque after the joint map
#: what a bus run records of the vehicle: every output, then the gust input
VEHICLE_RECORD = tuple(name for name, _ in vehicle.OUTPUTS) + (vehicle.GUST_INPUT,)

REQUIRED_INPUTS = ("theta_rad", "theta_dot_radps")
OPTIONAL_INPUTS = ("speed_mps",)
REQUIRED_OUTPUTS = ("torque_nm",)
OPTIONAL_OUTPUTS = ("p_x_pa", "p_y_pa", "power_dissipated_w", "energy_dissipated_j")
STANDARD = REQUIRED_INPUTS + OPTIONAL_INPUTS + REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS


@dataclass(frozen=True)
class Port:
    """A standard quantity bound to an FMU variable: standard = variable × scale."""

    standard: str
    variable: str
    value_reference: int
    scale: float = 1.0


#: the joint map's syntax, as every message about it shows it
JOINT_MAP_SYNTAX = ("STANDARD=NAME or STANDARD=NAME*SCALE (standard = NAME × SCALE), items "
                    "separated by commas, e.g. theta_rad=phi*0.0174533,torque_nm=Mz*-1")


def parse_joint_map(text: str | None) -> dict:
    """``"theta_rad=phi,torque_nm=Mz*-1"`` → {standard: (variable, scale)}; every problem of
    the text at once, each with the fix (:data:`JOINT_MAP_SYNTAX`)."""
    mapping, problems = {}, []
    if ";" in (text or ""):
        problems.append("items are separated by ',' (not ';')")
    for item in filter(None, (x.strip() for x in (text or "").replace(";", ",").split(","))):
        std, sep, target = (x.strip() for x in item.partition("="))
        if std in mapping:
            problems.append(f"{std} is mapped twice")
        try:
            mapping[std] = _map_target(std, sep, target)
        except ValueError as exc:
            problems.append(f"item {item!r}: {exc}")
    if problems:
        raise ConfigError("--joint-map: " + "; ".join(problems) + f" (syntax: {JOINT_MAP_SYNTAX})")
    return mapping


def _map_target(std: str, sep: str, target: str) -> tuple[str, float]:
    """(variable, scale) of one ``STANDARD=NAME*SCALE`` item; ValueError says the fix."""
    if not sep or not target:
        raise ValueError("expected STANDARD=NAME or STANDARD=NAME*SCALE")
    if std not in STANDARD:
        raise ValueError(f"unknown standard name {std!r}; valid: {', '.join(STANDARD)}")
    if "/" in target:
        name, _, div = target.partition("/")
        try:
            hint = f": write {std}={name.strip()}*{1 / float(div):.6g}"
        except (ValueError, ZeroDivisionError):
            hint = ""
        raise ValueError(f"a scale multiplies, it does not divide{hint}")
    if target.startswith("-"):
        raise ValueError(f"a sign is a scale: write {std}={target[1:].strip()}*-1")
    name, _, scale = (x.strip() for x in target.partition("*"))
    try:
        value = float(scale) if scale else 1.0
    except ValueError:
        raise ValueError(f"scale {scale!r} is not a number") from None
    if value == 0 or not math.isfinite(value):
        raise ValueError("the scale must be a finite number other than 0")
    return name, value


def bind_joint(info: ModelInfo, joint_map: dict | None = None) -> tuple[dict, list[str]]:
    """Bind the standard names to variables of ``info``; return (ports, notices).

    Raises :class:`SystemStructureError` listing every missing or mis-typed
    required variable, with close-match suggestions.
    """
    joint_map = joint_map or {}
    ports, problems, notices = {}, [], []
    want = {n: "input" for n in REQUIRED_INPUTS + OPTIONAL_INPUTS}
    want.update({n: "output" for n in REQUIRED_OUTPUTS + OPTIONAL_OUTPUTS})
    for std, causality in want.items():
        name, scale = joint_map.get(std, (std, 1.0))
        var = info.variables.get(name)
        required = std in REQUIRED_INPUTS + REQUIRED_OUTPUTS
        if var is None:
            if required or std in joint_map:
                close = difflib.get_close_matches(name, list(info.variables), n=3)
                problems.append(f"{info.path.name} has no variable {name!r} for {std}"
                                + (f" (close: {', '.join(close)})" if close else "")
                                + f"; map it with --joint-map {std}=NAME")
            else:
                notices.append(f"{info.path.name}: no {std}; skipped")
            continue
        if var.causality != causality or var.type != "Real":
            problems.append(f"{info.path.name}: {name} is a {var.type} {var.causality}, "
                            f"{std} needs a Real {causality}")
            continue
        ports[std] = Port(std, name, var.value_reference, scale)
    if problems:
        raise SystemStructureError("; ".join(problems))
    return ports, notices


#: the standard columns of every bus CSV, in our units and sign, and their units
STANDARD_COLUMNS = {"theta_rad": "rad", "theta_dot_radps": "rad/s", "torque_nm": "N.m"}


def standard_columns(labels, ports: dict) -> tuple[dict, dict]:
    """``joint.theta_rad``, ``joint.theta_dot_radps`` and ``joint.torque_nm`` (after the joint
    map: resisting positive) where the FMU's own names or signs differ from the recorded
    ``labels``; returns ({label: (recorded label, scale)}, {label: source text})."""
    derived, sources = {}, {}
    for std in STANDARD_COLUMNS:
        port = ports[std]
        raw = f"{JOINT}.{port.variable}"
        label = f"{JOINT}.{std}"
        if raw not in labels:
            continue
        if raw != label or port.scale != 1.0:
            derived[label] = (raw, port.scale)
        sources[label] = raw + (f" x {port.scale:g} (joint map)" if port.scale != 1.0 else "")
    return derived, sources
