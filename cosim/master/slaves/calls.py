"""Which FMU call each slave is in, in memory another process can read after this one died.

Every in-process slave keeps a :class:`CallRecord` (the call's code, and t, h of a step): set
before each FMU call and cleared after it (:meth:`cosim.master.slaves.base.SlaveBase.
call_in_progress` reads it for the watchdog). In a supervised run the records live in the post-mortem arena
(:mod:`cosim.master.arena`), one slot per instance name: when the run's process dies by a
signal, its parent reads there which FMU call it died in.
"""
from __future__ import annotations

import ctypes

from cosim.master.arena import call_slots, record_at

#: the calls a record names (index = code; 0: none); FMI 2.0 names, as call_name() takes them
CALLS = ("", "DoStep", "Instantiate", "SetReal", "GetReal", "Terminate", "FreeInstance",
         "GetBooleanStatus", "GetRealStatus", "SetupExperiment", "EnterInitializationMode",
         "ExitInitializationMode", "GetInteger", "SetInteger", "GetBoolean", "SetBoolean",
         "GetString", "SetString", "GetFMUState", "SetFMUState", "NewDiscreteStates",
         "EnterContinuousTimeMode", "EnterEventMode", "UpdateDiscreteStates", "an FMU call")
CODE = {name: i for i, name in enumerate(CALLS)}
STEP_CODE, OTHER_CODE = CODE["DoStep"], CODE["an FMU call"]


class CallRecord(ctypes.Structure):
    """``call``: a code of :data:`CALLS` (0: not in a call); ``t``, ``h``: of a step
    (24 bytes: a slot of the arena holds 32)."""
    _fields_ = [("call", ctypes.c_int), ("t", ctypes.c_double), ("h", ctypes.c_double)]



def signal_text(number: int) -> str:
    """``signal 11 (SIGSEGV)``."""
    import signal
    try:
        name = signal.Signals(number).name
    except ValueError:
        name = "unknown"
    return f"signal {number} ({name})"


def crash_words(call: str, number: int) -> str:
    """The crash of the FMU call ``call`` (:func:`~cosim.master.slaves.base.describe_call`'s
    ``joint (x.fmu): fmi2DoStep(…)``) by signal ``number``, in the words every caller says:
    ``joint (x.fmu): the FMU crashed with signal 11 (SIGSEGV) in fmi2DoStep(…)``."""
    return call.replace(": ", f": the FMU crashed with {signal_text(number)} in ", 1)


def code_of(call: str) -> int:
    return CODE.get(call, OTHER_CODE)


def new_record(name: str) -> CallRecord:
    """The record of the slave ``name``: its slot of the arena in a supervised run."""
    where = record_at(name)
    return CallRecord() if where is None else CallRecord.from_buffer(*where)


def records_of(buf, n: int) -> list[tuple[int, float, float]]:
    """(call code, t, h) of the first ``n`` instances' records in the arena ``buf``."""
    return [(r.call, r.t, r.h) for r in (CallRecord.from_buffer_copy(*slot)
                                         for slot in call_slots(buf, n))]
