"""Checks of a system's connections: names, causality, types, units, fan-in (all at once).

Types (FMI 2.0.2 §2.2.7): a connection joins variables of one type family (Real;
Integer and Enumeration; Boolean; String); Real ↔ Integer only with ``convert = true``;
Boolean ↔ Real never. Units: the declared units of connected Reals (or the ``_rad``,
``_deg``… suffix of names that declare none) must match, unless the connection gives
an explicit ``scale``/``offset`` or a named conversion ``unit = "deg->rad"``.
"""
from __future__ import annotations

import math

from .assign import variable_unit
from .instance import FAMILY
from .units import same_quantity_scale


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
    if FAMILY[src.type] != "Real" or FAMILY[dst.type] != "Real" or c.explicit:
        return None
    u_src, u_dst = variable_unit(src), variable_unit(dst)
    if not u_src or not u_dst or u_src == u_dst:
        return None
    scale = same_quantity_scale(u_src, u_dst)
    hint = (f'give unit = "{u_src}->{u_dst}" (scale {scale:.10g})' if scale is not None
            else "give an explicit scale (the units are of different quantities)")
    return f"connection {c.source} -> {c.target}: unit {u_src} -> {u_dst}: {hint}"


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
        if FAMILY[dst.type] in ("Boolean", "String") and c.explicit:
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
