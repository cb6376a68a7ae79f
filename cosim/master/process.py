"""What a command's process needs of the master besides its public API (:mod:`cosim.master`):
the crash guard of a run in this process, the post-mortem of a dead child, and the state of
the whole process — a stop request from a signal handler, the FMU log sink of ``--verbose``,
the accept-problems switch its workers inherit. Only :mod:`cosim.cli` imports these
(``tests/test_layers.py``); a script or a notebook needs none of them. Loaded on first use.
"""
from __future__ import annotations

from .lazy import lazy_getattr

#: name -> (module below cosim.master, attribute there)
_EXPORTS = {
    "ACCEPT_ENV": ("model.info", "ACCEPT_ENV"),
    "send_fmu_log_to": ("slaves.base", "send_fmu_log_to"),
    "request_stop": ("execution.interrupt", "request_stop"),
    "stop_requested": ("execution.interrupt", "stop_requested"),
    "clear_stop_request": ("execution.interrupt", "clear_stop_request"),
    "abandoned_calls": ("execution.watchdog", "abandoned"),
    "ChildEnd": ("supervision.supervisor", "ChildEnd"),
    "call_in_arena": ("supervision.supervisor", "call_in_arena"),
    "crash_state": ("supervision.crash_guard", "crash_state"),
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_getattr(__name__, globals(), _EXPORTS)
