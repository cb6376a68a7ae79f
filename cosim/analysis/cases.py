"""Building map cases from user text: ``--set NAME=VALUE`` and ``--vary NAME=v1,v2,…``.

Names are the Table 1 fields of :class:`vehicle_model.params.VehicleParams`,
the joint's ``c`` and ``k`` and derived overrides:

- ``b_R_frac``: b_R as a fraction of l_R, l_R kept (``3%`` means 0.03 l_R);
- ``l_R_keep_b0``: trailer length with b_R = 0;
- ``mass_scale``, ``trailer_mass_scale``, ``front_mass_scale``: factors on
  masses and inertias (``-10%`` means 0.9).

Values carry optional units (``15000 N*m/deg``); ``-20%`` is relative to the
current value.
"""
from __future__ import annotations

import dataclasses
import difflib

from vehicle_model import params as vp

from ..master import ConfigError, split_assignment
from .stability import MapCase
from ..master import parse_change, parse_quantity

_FIELD_UNITS = {
    "m_F": "kg", "m_R": "kg", "J_F": "kg*m^2", "J_R": "kg*m^2",
    "a_F": "m", "b_F": "m", "d": "m", "l_R": "m", "a_R": "m",
    "C1": "N/rad", "C2": "N/rad", "C3": "N/rad", "S": "m^2", "Cx": "", "rho_air": "kg/m^3",
}
_DERIVED = {"b_R_frac": "", "l_R_keep_b0": "m", "mass_scale": "",
            "trailer_mass_scale": "", "front_mass_scale": ""}
_JOINT = {"c": "N*m*s/rad", "k": "N*m/rad"}


def valid_names() -> list[str]:
    """All names accepted by :func:`apply_value`."""
    return sorted(_FIELD_UNITS) + sorted(_DERIVED) + sorted(_JOINT)


def unit_of(name: str) -> str:
    """SI unit of a settable name ('' for dimensionless)."""
    _check_name(name)
    return {**_FIELD_UNITS, **_DERIVED, **_JOINT}[name]


def _check_name(name: str) -> None:
    if name not in _FIELD_UNITS and name not in _DERIVED and name not in _JOINT:
        close = difflib.get_close_matches(name, valid_names(), n=3)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise ConfigError(f"unknown parameter {name!r}{hint}; valid names: {', '.join(valid_names())}")


def current_value(case: MapCase, name: str) -> float:
    """Value of ``name`` in ``case`` (1.0 for the scale factors, the fraction for b_R_frac)."""
    _check_name(name)
    if name in _JOINT:
        return getattr(case, name)
    if name == "b_R_frac":
        return case.params.b_R / case.params.l_R
    if name == "l_R_keep_b0":
        return case.params.l_R
    if name.endswith("mass_scale"):
        return 1.0
    return getattr(case.params, name)


def apply_value(case: MapCase, name: str, text) -> MapCase:
    """Return ``case`` with ``name`` set from ``text`` (number, unit or percentage)."""
    _check_name(name)
    base = current_value(case, name)
    if name == "b_R_frac" and str(text).strip().endswith("%"):
        value = parse_quantity(str(text).strip()[:-1], "", name) / 100
    else:
        value = parse_change(text, base, unit_of(name) or "", name)
    try:
        if name in _JOINT:
            if value < 0:
                raise ValueError(f"{name} = {value} must be >= 0")
            return dataclasses.replace(case, **{name: value})
        p = case.params
        if name == "b_R_frac":
            p = vp.with_b_R_fraction(p, value)
        elif name == "l_R_keep_b0":
            p = vp.with_l_R(p, value)
        elif name.endswith("mass_scale"):
            part = {"mass_scale": "all", "trailer_mass_scale": "trailer",
                    "front_mass_scale": "front"}[name]
            p = vp.scale_inertia(p, value, part)
        else:
            p = p.replace(**{name: value})
    except ValueError as exc:
        raise ConfigError(f"{name}={text}: {exc}") from None
    return dataclasses.replace(case, params=p)


def build_case(load: str, c, k, sets=()) -> MapCase:
    """Map case from a load-case name, joint c and k (text with units allowed) and ``--set`` items."""
    try:
        params = vp.load_case(load)
    except ValueError as exc:
        raise ConfigError(f"--load: {exc}") from None
    case = MapCase(params, parse_quantity(c, "N*m*s/rad", "c"), parse_quantity(k, "N*m/rad", "k"))
    case = apply_value(case, "c", case.c)
    for item in sets:
        case = apply_value(case, *split_assignment(item))
    return case


def identified_case(load: str, c_nms_per_rad: float, k_nm_per_rad: float) -> MapCase:
    """Map case of a load with a joint's identified c, k, taken as they are: a negative c or k
    (a joint that drives, e.g. a torque of the wrong sign) is a well-defined linear system
    whose map shows what that joint does; :mod:`cosim.bus.conventions` says what it means.
    Only user input (:func:`build_case`) is held to c >= 0."""
    try:
        params = vp.load_case(load)
    except ValueError as exc:
        raise ConfigError(f"--load: {exc}") from None
    return MapCase(params, float(c_nms_per_rad), float(k_nm_per_rad))


def family(case: MapCase, spec: str) -> tuple[str, list[tuple[str, MapCase]]]:
    """``"C1=-20%,0%,20%"`` → (``"C1"``, [(``"-20%"``, case), …])."""
    name, values = split_assignment(spec, "--vary")
    items = [v.strip() for v in values.split(",") if v.strip()]
    if not items:
        raise ConfigError(f"--vary {spec!r}: no values")
    return name, [(v, apply_value(case, name, v)) for v in items]
