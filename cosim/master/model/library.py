"""Does an FMU's library load here, and does it export the functions its interface needs?

``inspect`` must tell what ``run`` would find: a library that cannot be loaded (a missing
``liblapack.so.3``) or that lacks a function of the standard (``fmi2DeSerializeFMUstate``).
The library is loaded (``dlopen``) in a child process, because loading runs the FMU's own
code (its constructors), which may crash; the child reports which names are missing.

The function names come from the standard's own headers (fmpy ships them): every function
of the common part and of the interface used, as FMI 2.0.2 §2.1.1 and FMI 3.0 §2.2 require
an FMU to export them all (a function it does not support still exists and returns an
error). FMI 3.0's functions of the other interfaces' instantiation and of Scheduled
Execution are not required of a Co-Simulation or Model Exchange FMU.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

_SECTIONS = {"model-exchange": "Model Exchange", "co-simulation": "Co-Simulation"}
_OTHER_FMI3 = {"model-exchange": ("fmi3InstantiateCoSimulation",),
               "co-simulation": ("fmi3InstantiateModelExchange",)}
_CHILD = """
import ctypes, json, sys
lib = ctypes.CDLL(sys.argv[1])
print(json.dumps([n for n in sys.argv[2:] if not hasattr(lib, n)]))
"""


@lru_cache(maxsize=None)
def required_functions(fmi_version: str, interface: str) -> tuple:
    """The names an FMU of ``fmi_version`` ("2.0", "3.0") must export for ``interface``."""
    import fmpy
    major = fmi_version[0]
    header = Path(fmpy.__file__).parent / "c-code" / f"fmi{major}Functions.h"
    text = header.read_text(encoding="utf-8", errors="replace")
    define = re.compile(rf"#define (fmi{major}\w+)\s+fmi{major}FullName")
    parts = re.split(r"Functions for (?:FMI2 for )?(Model Exchange|Co-Simulation|Scheduled "
                     r"Execution)", text)
    names = define.findall(parts[0])
    for title, body in zip(parts[1::2], parts[2::2]):
        if title == _SECTIONS[interface]:
            names += define.findall(body)
    skip = set(_OTHER_FMI3.get(interface, ())) if major == "3" else set()
    skip |= {"fmi3InstantiateScheduledExecution", "fmi3ActivateModelPartition"}
    return tuple(n for n in names if n not in skip)


def library_problem(library: Path, fmi_version: str, interface: str,
                    timeout_s: float = 60.0) -> str | None:
    """Why ``library`` cannot serve as the FMU's binary here (None: it loads and exports
    every function of the standard for ``interface``)."""
    names = required_functions(fmi_version, interface)
    try:
        res = subprocess.run([sys.executable, "-c", _CHILD, str(library), *names],
                             capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return f"loading the library did not finish within {timeout_s:g} s"
    if res.returncode < 0:
        return f"the library crashed while loading (signal {-res.returncode})"
    if res.returncode != 0:
        last = (res.stderr.strip().splitlines() or ["unknown error"])[-1]
        return f"the library cannot be loaded: {last.split('OSError: ', 1)[-1]}"
    missing = json.loads(res.stdout.strip().splitlines()[-1])
    if missing:
        return (f"the library lacks {len(missing)} function(s) FMI {fmi_version} "
                f"{interface} requires: {', '.join(missing)}")
    return None


def cannot_run_here(info) -> str | None:
    """Why ``run`` could not run the FMU of ``info`` on this machine (None: it could): no
    binary for this platform (what it has instead), or a library that does not load or
    lacks functions of the standard (:func:`library_problem`)."""
    import zipfile

    from .archive import extracted
    from .info import PLATFORM_DIRS, platforms
    lib = f"binaries/{PLATFORM_DIRS[info.fmi_version]}/{info.model_identifier}.so"
    with zipfile.ZipFile(info.path) as zf:
        names = zf.namelist()
    if lib not in names:
        return (f"no binary for {PLATFORM_DIRS[info.fmi_version]} (has: "
                f"{', '.join(platforms(names)) or 'nothing'})")
    return library_problem(Path(extracted(info)) / lib, info.fmi_version, info.interface)


def fmu_platforms(path) -> list[str]:
    """The platforms the FMU at ``path`` has binaries for, and ``sources`` if it has them."""
    import zipfile

    from .info import platforms
    with zipfile.ZipFile(path) as zf:
        return platforms(zf.namelist())
