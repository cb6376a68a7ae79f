"""Checks of a system's connections: names, causality, types, units, fan-in (all at once).

Types (FMI 2.0.2 §2.2.7): a connection joins variables of one type family (Real;
Integer and Enumeration; Boolean; String); Real ↔ Integer only with ``convert = true``;
Boolean ↔ Real never. Units: connected Reals of the same quantity (the units' base
exponents agree, from the FMU's ``BaseUnit`` or the unit expression; names that declare
no unit use their ``_rad``, ``_deg``… suffix) are converted by factor and offset with a
notice; different quantities are an error unless the connection gives an explicit
``scale``/``offset`` or a named conversion ``unit = "deg->rad"``.
"""
from __future__ import annotations

import math

from .assignments import variable_unit
from cosim.master.model.types import FAMILY
from cosim.master.model.units import UnitDef, conversion, parse_unit


def unit_def(var) -> UnitDef | None:
    """The unit of a Real variable: the FMU's BaseUnit, else its parsed unit (or None)."""
    if var.unit_def is not None:
        return var.unit_def
    try:
        return parse_unit(variable_unit(var))
    except KeyError:
        return None


def _unit_text(name: str, d: UnitDef | None) -> str:
    return f"{name} ({d.describe()})" if d is not None else f"{name} (unknown unit)"


def unit_link(c, src, dst):
    """(scale, offset, notice) the units of a connection need, or None for none; a problem
    raises ValueError with the message."""
    if FAMILY[src.type] != "Real" or FAMILY[dst.type] != "Real" or c.explicit:
        return None
    u_src, u_dst = variable_unit(src), variable_unit(dst)
    if not u_src or not u_dst or u_src == u_dst:
        return None
    d_src, d_dst = unit_def(src), unit_def(dst)
    conv = conversion(d_src, d_dst) if d_src is not None and d_dst is not None else None
    if conv is None:
        why = ("different quantities" if d_src is not None and d_dst is not None else
               "a unit neither defined by a BaseUnit nor a Modelica unit expression")
        raise ValueError(f"connection {c.source} -> {c.target}: unit {_unit_text(u_src, d_src)}"
                         f" -> {_unit_text(u_dst, d_dst)}: {why}; connect a variable of the "
                         'same quantity, or give an explicit scale (and offset) or unit = '
                         '"FROM->TO" on the connection')
    scale, offset = conv
    if abs(scale - 1.0) <= 1e-12 and offset == 0.0:
        return None                          # spellings of one unit: N.m and N*m
    return scale, offset, (f"connection {c.source} -> {c.target}: {u_src} converted to "
                           f"{u_dst} (x {scale:.10g}" + (f" + {offset:.10g})" if offset else ")"))


def _type_problem(c, src, dst) -> str | None:
    a, b = FAMILY[src.type], FAMILY[dst.type]
    if a == b:
        return None
    if {a, b} == {"Real", "Integer"}:
        return None if c.convert else (
            f"connection {c.source} -> {c.target}: {src.type} -> {dst.type} needs an explicit "
            "conversion: add convert = true (Real values are rounded to the nearest integer)")
    return f"connection {c.source} -> {c.target}: a {src.type} cannot be connected to a {dst.type}"


def _unit_problem(c, src, dst) -> str | None:
    try:
        unit_link(c, src, dst)
    except ValueError as exc:
        return str(exc)
    return None


def connection_problems(system) -> list[str]:
    """Every problem of ``system.spec.connections`` (``system`` has ``_lookup`` and ``infos``)."""
    out, fan_in = [], {}
    for c in system.spec.connections:
        e1, src = system._lookup(c.source, "connection source")
        e2, dst = system._lookup(c.target, "connection target")
        out += [e for e in (e1, e2) if e]
        if src is None or dst is None:
            continue
        if src.causality != "output":
            out.append(f"connection {c.source} -> {c.target}: source is a {src.causality}, "
                       "must be an output")
        if dst.causality != "input":
            out.append(f"connection {c.source} -> {c.target}: target is a {dst.causality}, "
                       "must be an input")
        out += [p for p in (_type_problem(c, src, dst), _unit_problem(c, src, dst)) if p]
        if FAMILY[dst.type] in ("Boolean", "String", "Binary") and c.explicit:
            out.append(f"connection {c.source} -> {c.target}: scale/offset/unit apply to "
                       "numbers only")
        if c.extrapolate and FAMILY[dst.type] != "Real":
            out.append(f"connection {c.source} -> {c.target}: only Real values can be "
                       "extrapolated")
        if not (math.isfinite(c.scale) and math.isfinite(c.offset)):
            out.append(f"connection {c.source} -> {c.target}: scale/offset must be finite")
        fan_in.setdefault(c.target, []).append(c.source)
    out += [f"input {t} has {len(s)} sources ({', '.join(s)}); an input takes one"
            for t, s in fan_in.items() if len(s) > 1]
    return out
