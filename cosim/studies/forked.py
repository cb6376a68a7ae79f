"""A study's case of a supplier's FMU: in a forked child of the worker, every FMU in it on the
stepping core (the run-level isolation of :mod:`cosim.master.execution.supervisor`).

A Dask worker (or the local pool) that runs a case of a third-party FMU forks once for it: a
crash or a hang of that FMU fails the case — "joint (x.fmu): the FMU crashed with signal 11
(SIGSEGV) in fmi2DoStep(t = 2 s, h = 0.001 s)" — never the worker or the study, and costs a
fork instead of one pipe round trip per FMU call. Our own FMUs run in the worker itself.
"""
from __future__ import annotations

import os
import pickle
import tempfile
import time

from ..bus.interface import JOINT, VEHICLE
from ..master import extracted, load_model_info, run_in_child
from .point import evaluate, fmu_files, resolved

_INFOS: dict = {}


def _info(path):
    """The model info of ``path``, read once per worker (None if it cannot be read: the case
    itself then says what is wrong)."""
    if path not in _INFOS:
        try:
            _INFOS[path] = load_model_info(path, accept_problems=True)
        except Exception:
            _INFOS[path] = None
    return _INFOS[path]


def needs_fork(payload: dict) -> bool:
    """True if the case runs an FMU we did not build (``--isolate auto``'s rule)."""
    for path in fmu_files(resolved(payload)):
        info = _info(path)
        if info is not None and not (info.generation_tool.startswith("buscosim")
                                     or info.made_by_pythonfmu):
            return True
    return False


def run_forked(payload: dict) -> dict:
    """:func:`evaluate` of ``payload`` in a supervised child; its result, or the failure."""
    t0 = time.perf_counter()
    fd, out = tempfile.mkstemp(prefix="buscosim_case_", suffix=".pickle")
    os.close(fd)
    try:
        def child() -> int:
            result = evaluate(payload)
            with open(out, "wb") as fh:
                pickle.dump(result, fh)
            return 0
        named = _named_infos(payload)
        for _, info in named:                  # once in the worker, not in every child
            extracted(info)
        end = run_in_child(child, named, 0.0, _step_s(payload))
        if end.exit_code == 0:
            with open(out, "rb") as fh:
                return pickle.load(fh)
        if end.signal is not None:
            where = (end.call.replace(": ", f": the FMU crashed with {end.signal_text()} in ", 1)
                     if end.call else f"the case's process died by {end.signal_text()}")
            error = f"{where}; the case's process is gone"
        else:
            error = f"the case's process ended with exit code {end.exit_code}"
        return {"status": "failed", "error": error, "wall_s": time.perf_counter() - t0}
    finally:
        os.unlink(out)


def _named_infos(payload: dict) -> list:
    p = resolved(payload)
    joint = p.get("joint")
    files = {VEHICLE: p.get("vehicle_fmu"),
             JOINT: joint.get("fmu") if isinstance(joint, dict) else p.get("joint_fmu")}
    return [(name, _info(path)) for name, path in files.items() if path and _info(path)]


def _step_s(payload: dict) -> float:
    options = payload.get("options") or {}
    return float(options.get("step_s") or 1e-3)
