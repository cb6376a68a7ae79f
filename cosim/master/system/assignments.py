"""The one syntax of parameter assignments: ``INSTANCE.NAME=VALUE``.

Used by every command that sets FMU parameters or start values (``run``,
``linearize``, ``compare``). A command with a single FMU may omit the instance.
The value is converted for the variable it names: a Real takes a number with
an optional unit (``"15000 N*m/deg"``, ``"80 degC"``), converted to the unit the
variable declares (or that its name's suffix says, ``_nm_per_rad`` → N m/rad);
Integer, Enumeration and Boolean take whole numbers (``true``/``false`` too);
String takes the text.
"""
from __future__ import annotations

from dataclasses import dataclass

from cosim.master.errors import ConfigError
from cosim.master.model.units import parse_quantity, parse_temperature

# name suffix -> unit (Modelica unit expressions, the spelling FMI tools write), for FMUs
# that declare no unit and for the units our FMUs declare (longest suffixes first)
_SUFFIX_UNITS = (
    ("_m3_per_s_pa", "m3/(s.Pa)"), ("_n_per_pa", "N/Pa"), ("_ns_per_m", "N.s/m"),
    ("_nms_per_rad", "N.m.s/rad"), ("_nm_per_rad", "N.m/rad"), ("_n_per_rad", "N/rad"),
    ("_mm2", "mm2"), ("_m3", "m3"), ("_kmh", "km/h"), ("_l", "l"),
    ("_nm_per_deg", "N.m/deg"), ("_radps", "rad/s"), ("_mps2", "m/s2"), ("_mps", "m/s"),
    ("_kgpm3", "kg/m3"), ("_kgm2", "kg.m2"), ("_m2", "m2"), ("_rad", "rad"), ("_deg", "deg"),
    ("_nm", "N.m"), ("_kg", "kg"), ("_pa", "Pa"), ("_bar", "bar"), ("_hz", "Hz"), ("_w", "W"),
    ("_j", "J"), ("_n", "N"), ("_m", "m"), ("_s", "s"), ("_c", "degC"),
)
_TRUE, _FALSE = ("true", "1", "yes", "on"), ("false", "0", "no", "off")


@dataclass(frozen=True)
class Assignment:
    """``instance.name = text`` as given; ``option`` names where it came from (messages)."""

    instance: str
    name: str
    text: str
    option: str = "--param"

    @property
    def ref(self) -> str:
        return f"{self.instance}.{self.name}"


def split_assignment(text, option: str = "--set") -> tuple[str, str]:
    """``"NAME=VALUE"`` → (NAME, VALUE), both stripped and non-empty."""
    name, sep, value = str(text).partition("=")
    if not sep or not name.strip() or not value.strip():
        raise ConfigError(f"{option}: expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def parse_assignment(text, option: str = "--param", default_instance: str | None = None,
                     instances=None) -> Assignment:
    """Read ``INSTANCE.NAME=VALUE`` (or ``NAME=VALUE`` when ``default_instance`` is given).

    ``instances``, if given, are the valid instance names.
    """
    try:
        ref, value = split_assignment(text, option)
    except ConfigError:
        raise ConfigError(f"{option} {text!r}: expected INSTANCE.NAME=VALUE") from None
    inst, dot, name = ref.partition(".")
    if not dot:
        if default_instance is None:
            raise ConfigError(f"{option} {text!r}: expected INSTANCE.NAME=VALUE "
                              "(the instance is required here)")
        inst, name = default_instance, ref
    if not inst or not name:
        raise ConfigError(f"{option} {text!r}: expected INSTANCE.NAME=VALUE")
    if instances is not None and inst not in instances:
        raise ConfigError(f"{option} {text!r}: no instance {inst!r}; instances are "
                          f"{', '.join(instances)}")
    return Assignment(inst, name, value, option)


def variable_unit(var) -> str:
    """The unit of a Real variable: declared, else from its name's suffix, else ''."""
    if var.unit:
        return var.unit
    return next((unit for suffix, unit in _SUFFIX_UNITS if var.name.endswith(suffix)), "")


def convert(assignment: Assignment, var):
    """The value of ``assignment`` for the variable ``var`` (a master ``Variable``)."""
    what = f"{assignment.option} {assignment.ref}"
    text = assignment.text
    if var.type in ("String", "Binary"):
        return text
    if var.type == "Boolean":
        if text.lower() in _TRUE + _FALSE:
            return text.lower() in _TRUE
        raise ConfigError(f"{what}: {text!r} is not a Boolean (true/false, 1/0)")
    if var.type in ("Integer", "Enumeration"):
        value = parse_quantity(text, "", what)
        if value != int(value):
            raise ConfigError(f"{what}: {text!r} is not a whole number ({var.type})")
        return int(_in_range(value, assignment, var, ""))
    unit = variable_unit(var)
    if unit == "degC" and var.unit_def is None:
        return _in_range(parse_temperature(text, what), assignment, var, unit)
    try:
        # the FMU's own BaseUnit definition of its unit, when it gives one
        value = parse_quantity(text, var.unit_def or unit, what, unit_name=unit)
    except ConfigError:
        raise
    except KeyError:        # the variable's own unit is one our parser does not know
        value = parse_quantity(text, "", what)
    return _in_range(value, assignment, var, unit)


def _in_range(value: float, assignment: Assignment, var, unit: str) -> float:
    """``value`` if it lies in the variable's declared [min, max] (a value outside is an error
    of the caller: FMI 2.0.2 §2.2.7, FMI 3.0 §2.4.7.1), else ConfigError naming the range."""
    low, high = var.minimum, var.maximum
    if (low is None or value >= low) and (high is None or value <= high):
        return value
    u = f" {unit}" if unit else ""
    span = f"[{'-inf' if low is None else f'{low:g}'}, {'inf' if high is None else f'{high:g}'}]"
    hint = ""
    if unit == "degC" and (low is None or value - 273.15 >= low) and \
            (high is None or value - 273.15 <= high):
        hint = (f"; a temperature in kelvin? write {assignment.ref}='{value:g} K' "
                f"(= {value - 273.15:g} degC)")
    elif unit == "degC" and assignment.text.strip().endswith("K"):
        hint = f"; did you mean '{assignment.text.strip()[:-1].strip()} degC'?"
    raise ConfigError(f"{assignment.option} {assignment.ref}={assignment.text!r}: {value:g}{u} "
                      f"is outside the FMU's range {span}{u} (its modelDescription's "
                      f"min/max){hint}")


def name_problems(info, names) -> list[str]:
    """Problems of setting ``names`` on the FMU of ``info``: unknown (with close matches) or fixed."""
    import difflib
    out = []
    for name in names:
        var = info.variables.get(name)
        if var is None:
            close = difflib.get_close_matches(name, list(info.variables), n=3)
            settable = [v.name for v in info.variables.values()
                        if v.causality in ("parameter", "input") and v.variability != "constant"]
            out.append(f"{info.path.name}: unknown parameter {name!r}"
                       + (f" (did you mean {', '.join(close)}?)" if close else "")
                       + f"; settable: {', '.join(settable)}")
        elif var.causality not in ("parameter", "input") or var.variability == "constant":
            out.append(f"{info.path.name}: {name} is a {var.variability} {var.causality} "
                       "and cannot be set")
    return out


def typed_values(infos: dict, texts, option: str = "--param", default_instance=None) -> dict:
    """``INSTANCE.NAME=VALUE`` texts → {instance: {name: typed value}}; all problems at once.

    ``infos`` maps instance names to model infos.
    """
    out = {name: {} for name in infos}
    problems = []
    for text in texts:
        try:
            a = parse_assignment(text, option, default_instance, list(infos))
            found = name_problems(infos[a.instance], [a.name])
            if not found:
                out[a.instance][a.name] = convert(a, infos[a.instance].variables[a.name])
        except ConfigError as exc:
            found = [str(exc)]
        problems += found
    if problems:
        raise ConfigError("; ".join(problems))
    return out
