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


def parse_joint_map(text: str | None) -> dict:
    """``"theta_rad=phi,torque_nm=Mz*-1"`` → {standard: (variable, scale)}."""
    mapping = {}
    for item in filter(None, (x.strip() for x in (text or "").split(","))):
        std, sep, target = item.partition("=")
        std, target = std.strip(), target.strip()
        if not sep or not target:
            raise ConfigError(f"--joint-map item {item!r}: expected STANDARD=NAME or STANDARD=NAME*SCALE")
        if std not in STANDARD:
            raise ConfigError(f"--joint-map: unknown standard name {std!r}; valid: {', '.join(STANDARD)}")
        name, _, scale = target.partition("*")
        try:
            mapping[std] = (name.strip(), float(scale) if scale else 1.0)
        except ValueError:
            raise ConfigError(f"--joint-map item {item!r}: scale {scale!r} is not a number") from None
        if mapping[std][1] == 0:
            raise ConfigError(f"--joint-map item {item!r}: scale must not be 0")
    return mapping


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
