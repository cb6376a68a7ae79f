"""fmpy's FMU classes, their table of FMI functions read once per class.

fmpy (0.3.2x) builds the table of an instance's FMI functions — each function's name,
argument names and types, result type — from the signatures of its Python wrappers, with
``inspect``, for every instance it creates: 1.2 ms of the 1.3 ms an FMI 2.0 instance's
creation takes here, four instances per case of a comparison (the run and its step check).
The table is the same for every instance of a class: :func:`bound` gives the class whose
first instance reads it as fmpy does and whose later instances take the same entries for
the functions of their own library (each instance keeps its own ``ctypes`` function
objects, as with fmpy's own classes).
"""
from __future__ import annotations

_BOUND: dict = {}


def bound(fmpy_class):
    """``fmpy_class`` (FMU2Slave, FMU2Model, FMU3Slave …) with its function table read once;
    the class itself where fmpy reads no table in ``_loadFunctions`` (other fmpy versions)."""
    cls = _BOUND.get(fmpy_class)
    if cls is None:
        if "_loadFunctions" not in vars(_root(fmpy_class)):
            return fmpy_class
        # the same name: fmpy picks the FMI version's prefix from the class's name
        cls = type(fmpy_class.__name__, (fmpy_class,),
                   {"_loadFunctions": _load_functions, "_table": None,
                    "__module__": fmpy_class.__module__})
        _BOUND[fmpy_class] = cls
    return cls


def _root(fmpy_class):
    """fmpy's class that defines ``_loadFunctions`` (its ``_FMU``), or ``object``."""
    return next((c for c in fmpy_class.__mro__ if "_loadFunctions" in vars(c)), object)


def _load_functions(self) -> None:
    cls = type(self)
    if cls._table is None:                 # the first instance: fmpy's own reading
        super(cls, self)._loadFunctions()
        cls._table = tuple((name, f.__name__, f.argnames, f.argtypes, f.restype)
                           for name, f in self._functions.items())
        return
    for name, c_name, argnames, argtypes, restype in cls._table:
        c_fun = getattr(self.dll, c_name)   # a function missing here raises, as in fmpy
        c_fun.argnames, c_fun.argtypes, c_fun.restype = argnames, argtypes, restype
        self._functions[name] = c_fun
