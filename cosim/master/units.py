"""Parsing of quantities with explicit units: ``"15000 N*m/deg"``, ``"152 kN/rad"``, ``"40 km/h"``.

A bare number is taken in SI (the expected unit). Angles are a dimension of
their own here so that ``N*m/deg`` and ``N*m/rad`` convert correctly and a
torque is never mistaken for a stiffness.
"""
from __future__ import annotations

import math
import re

from .errors import ConfigError

# symbol: (factor to SI, dimension exponents (kg, m, s, rad))
_UNITS = {
    "kg": (1.0, (1, 0, 0, 0)), "g": (1e-3, (1, 0, 0, 0)), "t": (1e3, (1, 0, 0, 0)),
    "m": (1.0, (0, 1, 0, 0)), "mm": (1e-3, (0, 1, 0, 0)), "cm": (1e-2, (0, 1, 0, 0)),
    "km": (1e3, (0, 1, 0, 0)), "L": (1e-3, (0, 3, 0, 0)),
    "s": (1.0, (0, 0, 1, 0)), "ms": (1e-3, (0, 0, 1, 0)), "min": (60.0, (0, 0, 1, 0)),
    "h": (3600.0, (0, 0, 1, 0)),
    "Hz": (1.0, (0, 0, -1, 0)),
    "rad": (1.0, (0, 0, 0, 1)), "deg": (math.pi / 180, (0, 0, 0, 1)),
    "N": (1.0, (1, 1, -2, 0)), "kN": (1e3, (1, 1, -2, 0)),
    "Pa": (1.0, (1, -1, -2, 0)), "kPa": (1e3, (1, -1, -2, 0)), "MPa": (1e6, (1, -1, -2, 0)),
    "bar": (1e5, (1, -1, -2, 0)), "W": (1.0, (1, 2, -3, 0)), "J": (1.0, (1, 2, -2, 0)),
}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def _parse_unit(expr: str) -> tuple[float, tuple]:
    factor, dims = 1.0, [0, 0, 0, 0]
    expr = expr.replace("·", "*").replace("°", "deg").strip()
    tokens = re.findall(r"[*/]|[^*/\s]+", expr)
    sign = 1
    for tok in tokens:
        if tok in "*/":
            sign = -1 if tok == "/" else 1
            continue
        name, _, power = tok.partition("^")
        if name not in _UNITS:
            raise KeyError(name)
        f, d = _UNITS[name]
        n = sign * (int(power) if power else 1)
        factor *= f ** n
        dims = [a + n * b for a, b in zip(dims, d)]
        sign = 1  # a space after '/' term multiplies again: "N m/rad" = N*m/rad
    return factor, tuple(dims)


def parse_quantity(text, unit: str, name: str = "value") -> float:
    """Return ``text`` converted to the SI unit ``unit``.

    Parameters
    ----------
    text : str or float
        ``"8.6e5"`` (already in ``unit``), ``"15000 N*m/deg"``, ``"-20%"`` is not
        accepted here (see :func:`parse_change`).
    unit : str
        The SI unit expected, e.g. ``"N*m/rad"``; also names the dimension.
    name : str
        Name used in error messages (an option or a parameter).
    """
    if isinstance(text, (int, float)):
        return float(text)
    m = _NUMBER.match(str(text))
    if not m:
        raise ConfigError(f"{name}: cannot read {text!r} as a number with an optional unit "
                          f"(e.g. '1.5e3' or '1.5 {unit}')")
    value, unit_text = float(m.group(1)), m.group(2)
    if not unit_text:
        return value
    try:
        f_given, d_given = _parse_unit(unit_text)
    except KeyError as exc:
        raise ConfigError(f"{name}: unknown unit {exc.args[0]!r} in {text!r}; "
                          f"known: {', '.join(sorted(_UNITS))}") from None
    f_want, d_want = _parse_unit(unit)
    if d_given != d_want:
        raise ConfigError(f"{name}: unit {unit_text!r} of {text!r} does not convert to {unit!r}")
    return value * f_given / f_want


def parse_change(text: str, base: float, unit: str, name: str) -> float:
    """``"-20%"`` → ``base * 0.8``; anything else → :func:`parse_quantity`."""
    t = str(text).strip()
    if t.endswith("%"):
        try:
            return base * (1 + float(t[:-1]) / 100)
        except ValueError:
            raise ConfigError(f"{name}: cannot read {text!r} as a percentage") from None
    return parse_quantity(t, unit, name)


def parse_range(text: str, unit: str, name: str) -> tuple[float, float, int]:
    """``"start:stop:count"`` (each bound may carry a unit) → (start, stop, count)."""
    parts = str(text).split(":")
    if len(parts) != 3:
        raise ConfigError(f"{name}: expected start:stop:count, got {text!r}")
    start, stop = (parse_quantity(x, unit, name) for x in parts[:2])
    try:
        count = int(parts[2])
    except ValueError:
        raise ConfigError(f"{name}: count {parts[2]!r} must be an integer") from None
    if count < 2 or not stop > start:
        raise ConfigError(f"{name}: need stop > start and count >= 2, got {text!r}")
    return start, stop, count


_TEMPERATURE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(degC|°C|C|K)?\s*$")


def parse_temperature(text, name: str = "temperature") -> float:
    """A temperature in °C from ``"80"``, ``"80 degC"``, ``"80 °C"`` or ``"353.15 K"``."""
    if isinstance(text, (int, float)):
        return float(text)
    m = _TEMPERATURE.match(str(text))
    if not m:
        raise ConfigError(f"{name}: cannot read {text!r} as a temperature "
                          "(e.g. '80', '80 degC' or '353.15 K')")
    value = float(m.group(1))
    return value - 273.15 if m.group(2) == "K" else value


def unit_definition(unit: str) -> tuple[float, float, dict]:
    """(factor, offset, SI base exponents) of ``unit`` for an FMI 2.0 ``BaseUnit``.

    ``value_SI = factor * value + offset``; exponents of kg, m, s, rad (and K for
    ``degC``).
    """
    if unit in ("degC", "°C"):
        return 1.0, 273.15, {"K": 1}
    factor, dims = _parse_unit(unit)
    return factor, 0.0, dict(zip(("kg", "m", "s", "rad"), dims))


def unit_conversion(text: str) -> tuple[float, float]:
    """``"deg->rad"`` → (scale, offset) with ``target = source × scale + offset``."""
    src, sep, dst = str(text).partition("->")
    if not sep:
        raise ConfigError(f"unit = {text!r}: expected 'FROM->TO', e.g. 'deg->rad'")
    try:
        f_src, off_src, d_src = unit_definition(src.strip())
        f_dst, off_dst, d_dst = unit_definition(dst.strip())
    except KeyError as exc:
        raise ConfigError(f"unit = {text!r}: unknown unit {exc.args[0]!r}; known: "
                          f"{', '.join(sorted(_UNITS))}, degC") from None
    if d_src != d_dst:
        raise ConfigError(f"unit = {text!r}: {src.strip()} does not convert to {dst.strip()}")
    return f_src / f_dst, (off_src - off_dst) / f_dst


def same_quantity_scale(src_unit: str, dst_unit: str):
    """Scale from ``src_unit`` to ``dst_unit`` if both parse and have one dimension, else None."""
    try:
        f_src, off_src, d_src = unit_definition(src_unit)
        f_dst, off_dst, d_dst = unit_definition(dst_unit)
    except KeyError:
        return None
    return f_src / f_dst if d_src == d_dst and off_src == off_dst else None
