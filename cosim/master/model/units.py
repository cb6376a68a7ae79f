"""Units: Modelica unit expressions, FMI ``BaseUnit`` definitions and quantities with units.

Two units are the same quantity when their exponents of the FMI base units agree
(kg, m, s, A, K, mol, cd, rad; FMI 2.0 §2.2.2, FMI 3.0 §2.4.3); ``factor`` and
``offset`` convert between them, ``value_SI = factor * value + offset``. A unit an
FMU defines with a ``BaseUnit`` is taken from that definition; any other unit is
parsed as a Modelica unit expression (``N.m``, ``m/s2``, ``kg.m2``, ``1/s``,
``N.m/rad``, ``degC``, ``bar``, ``%``, ``rpm``, ``l/min``), which also accepts our
command-line spellings (``N*m/deg``, ``m/s^2``, ``N m``, ``kN/rad``).

Our own parser rather than pint: pint reads neither Modelica's ``.`` product nor its
trailing exponents (``m/s2``), and the comparison the standard prescribes is on the
eight exponents, which is all this module computes.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

from cosim.master.errors import ConfigError

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class UnitDef:
    """``value_SI = factor * value + offset``; ``exps`` of :data:`BASE`."""

    factor: float = 1.0
    offset: float = 0.0
    exps: tuple = (0,) * 8

    def describe(self) -> str:
        """The SI base form with factor and offset, e.g. ``kg.m2.s-2``, ``1e+05 kg.m-1.s-2``,
        ``K + 273.15``; ``1`` for a number."""
        parts = [f"{b}{'' if e == 1 else e}" for b, e in zip(BASE, self.exps) if e]
        text = ".".join(parts) or "1"
        if self.factor != 1.0:
            text = f"{self.factor:.10g} {text}"
        return text + (f" + {self.offset:.10g}" if self.offset else "")


def _d(**exps) -> tuple:
    return tuple(exps.get(b, 0) for b in BASE)


# symbol: (factor to SI, exponents); SI prefixes are added by the parser
_UNITS = {
    "kg": (1.0, _d(kg=1)), "g": (1e-3, _d(kg=1)), "t": (1e3, _d(kg=1)),
    "m": (1.0, _d(m=1)), "s": (1.0, _d(s=1)), "A": (1.0, _d(A=1)), "K": (1.0, _d(K=1)),
    "mol": (1.0, _d(mol=1)), "cd": (1.0, _d(cd=1)), "rad": (1.0, _d(rad=1)),
    "deg": (math.pi / 180, _d(rad=1)), "rev": (2 * math.pi, _d(rad=1)),
    "min": (60.0, _d(s=1)), "h": (3600.0, _d(s=1)), "d": (86400.0, _d(s=1)),
    "Hz": (1.0, _d(s=-1)), "rpm": (2 * math.pi / 60, _d(rad=1, s=-1)),
    "N": (1.0, _d(kg=1, m=1, s=-2)), "Pa": (1.0, _d(kg=1, m=-1, s=-2)),
    "bar": (1e5, _d(kg=1, m=-1, s=-2)), "J": (1.0, _d(kg=1, m=2, s=-2)),
    "W": (1.0, _d(kg=1, m=2, s=-3)), "V": (1.0, _d(kg=1, m=2, s=-3, A=-1)),
    "Ohm": (1.0, _d(kg=1, m=2, s=-3, A=-2)), "C": (1.0, _d(s=1, A=1)),
    "l": (1e-3, _d(m=3)), "L": (1e-3, _d(m=3)), "%": (0.01, _d()), "1": (1.0, _d()),
}
_PREFIXES = {"G": 1e9, "M": 1e6, "k": 1e3, "h": 1e2, "d": 1e-1, "c": 1e-2, "m": 1e-3,
             "u": 1e-6, "µ": 1e-6, "n": 1e-9}
_PREFIXABLE = {"g", "m", "s", "A", "K", "mol", "N", "Pa", "J", "W", "V", "Hz", "l", "L",
               "bar", "rad", "Ohm", "C"}
#: units with an offset, valid only alone (value_SI = value + offset)
_AFFINE = {"degC": UnitDef(1.0, 273.15, _d(K=1)), "°C": UnitDef(1.0, 273.15, _d(K=1)),
           "degF": UnitDef(5 / 9, 273.15 - 32 * 5 / 9, _d(K=1))}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
_FACTOR = re.compile(r"^(.*?)(?:\^?([-+]?\d+))?$")


def _symbol(name: str) -> tuple[float, tuple]:
    if name in _UNITS:
        return _UNITS[name]
    if len(name) > 1 and name[0] in _PREFIXES and name[1:] in _PREFIXABLE:
        f, d = _UNITS[name[1:]]
        return _PREFIXES[name[0]] * f, d
    if len(name) > 2 and name[:2] == "da" and name[2:] in _PREFIXABLE:
        f, d = _UNITS[name[2:]]
        return 10 * f, d
    raise KeyError(name)


def _factor(token: str) -> tuple[float, tuple]:
    """One factor: a symbol with an optional integer exponent (``m2``, ``s-1``, ``m^2``)."""
    m = _FACTOR.match(token)
    name, power = m.group(1), m.group(2)
    if not name:                         # a bare number: only "1" (as in "1/s")
        if power in ("1", "+1"):
            return 1.0, _d()
        raise KeyError(token)
    f, d = _symbol(name)
    n = int(power) if power else 1
    return f ** n, tuple(n * e for e in d)


def _product(text: str, groups: list) -> tuple[float, list]:
    """Factors joined by ``.``, ``*`` or spaces; ``@N`` is the N-th parenthesised group."""
    factor, dims = 1.0, [0] * 8
    for tok in re.split(r"[.*\s·]+", text.strip()):
        if not tok:
            continue
        f, d = groups[int(tok[1:])] if tok.startswith("@") else _factor(tok)
        factor *= f
        dims = [a + b for a, b in zip(dims, d)]
    return factor, dims


def _expression(text: str, groups: list) -> tuple[float, list]:
    """``a/b/c`` = a / (b c); parenthesised groups are evaluated first."""
    while "(" in text:
        inner = re.search(r"\(([^()]*)\)", text)
        if not inner:
            raise KeyError(text)
        groups.append(_expression(inner.group(1), groups))
        text = f"{text[:inner.start()]} @{len(groups) - 1} {text[inner.end():]}"
    if ")" in text:
        raise KeyError(text)
    parts = text.split("/")
    factor, dims = _product(parts[0], groups) if parts[0].strip() else (1.0, [0] * 8)
    for part in parts[1:]:
        f, d = _product(part, groups)
        factor /= f
        dims = [a - b for a, b in zip(dims, d)]
    return factor, dims


def parse_unit(expr: str) -> UnitDef:
    """A unit expression as a :class:`UnitDef`; KeyError naming an unknown symbol."""
    text = str(expr).replace("°C", "degC").replace("°", "deg").strip()
    if text in _AFFINE:
        return _AFFINE[text]
    if not text:
        return UnitDef()
    factor, dims = _expression(text, [])
    return UnitDef(factor, 0.0, tuple(dims))


def conversion(src: UnitDef, dst: UnitDef) -> tuple[float, float] | None:
    """(scale, offset) with ``dst_value = src_value * scale + offset``; None if the
    units are of different quantities."""
    if src.exps != dst.exps:
        return None
    return src.factor / dst.factor, (src.offset - dst.offset) / dst.factor


def parse_quantity(text, unit: str | UnitDef, name: str = "value",
                   unit_name: str | None = None) -> float:
    """Return ``text`` converted to ``unit`` (a unit expression or a :class:`UnitDef`).

    Parameters
    ----------
    text : str or float
        ``"8.6e5"`` (already in ``unit``), ``"15000 N*m/deg"``, ``"80 degC"``; a
        percentage is not accepted here (see :func:`parse_change`).
    unit : str or UnitDef
        The unit expected, e.g. ``"N.m/rad"``; also names the quantity.
    name : str
        Name used in error messages (an option or a parameter).
    unit_name : str, optional
        How messages name ``unit`` when it is a :class:`UnitDef` (the FMU's unit name).
    """
    if isinstance(text, (int, float)):
        return float(text)
    m = _NUMBER.match(str(text))
    if not m:
        shown = unit_name or (unit.describe() if isinstance(unit, UnitDef) else unit)
        raise ConfigError(f"{name}: cannot read {text!r} as a number with an optional unit "
                          f"(e.g. '1.5e3' or '1.5 {shown}')")
    value, unit_text = float(m.group(1)), m.group(2)
    if not unit_text:
        return value
    try:
        given = parse_unit(unit_text)
    except KeyError as exc:
        raise ConfigError(f"{name}: unknown unit {exc.args[0]!r} in {text!r}; use a Modelica "
                          f"unit expression (e.g. N.m/rad, m/s2, kg.m2, degC, bar) of "
                          f"{', '.join(sorted(_UNITS))} with SI prefixes") from None
    want = unit if isinstance(unit, UnitDef) else parse_unit(unit)
    conv = conversion(given, want)
    if conv is None:
        shown = unit_name or (unit.describe() if isinstance(unit, UnitDef) else unit)
        raise ConfigError(f"{name}: unit {unit_text!r} of {text!r} does not convert to "
                          f"{shown!r} ({given.describe()} is not {want.describe()})")
    return value * conv[0] + conv[1]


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


def parse_temperature(text, name: str = "temperature") -> float:
    """A temperature in °C from ``"80"``, ``"80 degC"``, ``"80 °C"`` or ``"353.15 K"``."""
    if isinstance(text, str) and re.fullmatch(r"\s*\S+\s*C\s*", text):
        text = text.strip()[:-1] + " degC"          # "80 C": Celsius, not coulomb
    if not isinstance(text, (int, float)) and not _NUMBER.match(str(text)):
        raise ConfigError(f"{name}: cannot read {text!r} as a temperature "
                          "(e.g. '80', '80 degC' or '353.15 K')")
    value = parse_quantity(text, "degC", name)
    if value < -273.15:       # below absolute zero: a unit slip, whatever the FMU declares
        raise ConfigError(f"{name}: {text!r} is {value:g} degC, below absolute zero "
                          "(-273.15 degC); give the unit it is in, e.g. '80 degC' or '353.15 K'")
    return value


def unit_definition(unit: str) -> tuple[float, float, dict]:
    """(factor, offset, exponents) of ``unit`` for an FMI ``BaseUnit`` element."""
    u = parse_unit(unit)
    return u.factor, u.offset, {b: e for b, e in zip(BASE, u.exps) if e}


def unit_conversion(text: str) -> tuple[float, float]:
    """``"deg->rad"`` → (scale, offset) with ``target = source × scale + offset``."""
    src, sep, dst = str(text).partition("->")
    if not sep:
        raise ConfigError(f"unit = {text!r}: expected 'FROM->TO', e.g. 'deg->rad'")
    try:
        a, b = parse_unit(src.strip()), parse_unit(dst.strip())
    except KeyError as exc:
        raise ConfigError(f"unit = {text!r}: unknown unit {exc.args[0]!r}; use Modelica "
                          f"unit expressions of {', '.join(sorted(_UNITS))}, degC") from None
    conv = conversion(a, b)
    if conv is None:
        raise ConfigError(f"unit = {text!r}: {src.strip()} ({a.describe()}) does not convert "
                          f"to {dst.strip()} ({b.describe()})")
    return conv
