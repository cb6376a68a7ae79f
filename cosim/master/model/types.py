"""FMI type families and typed start values: facts of a model description, before any instance."""
from __future__ import annotations

#: type families: which FMI types may be connected to each other
FAMILY = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean",
          "String": "String", "Binary": "Binary"}
#: families recorded as text (quoted CSV fields), never by default
TEXT = ("String", "Binary")
#: FMI 3.0 integers a float64 row cannot hold exactly: recorded as Python ints
WIDE_INTEGERS = ("Int64", "UInt64")


def typed_start(var):
    """The start value of ``var`` as a Python value of its type (0 of the type if none)."""
    s = var.start
    if var.type in TEXT:
        return "" if s is None else str(s)
    if var.type == "Boolean":
        return s if isinstance(s, bool) else str(s).lower() in ("true", "1")
    if var.type in ("Integer", "Enumeration"):
        return 0 if s is None else int(float(s))
    return 0.0 if s is None else float(s)
