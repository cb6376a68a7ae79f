"""The commands that drive a joint FMU alone (``linearize``, ``map --joint``,
``characteristic``): in a supervised, confined child process where the sandbox says so (a
supplier's FMU under ``--sandbox auto``, every FMU under ``on``), as ``buscosim run`` does."""
from __future__ import annotations

import os

from .common import EXIT_INTERRUPTED, EXIT_MODEL, exit_code_of, info, note, sandbox_settings


def in_sandbox(args, fmu, work, outputs=(), inputs=()) -> int:
    """``work()`` (the command: an exit code) confined in a child, or here when the run is
    not to be confined. ``outputs``: the files it writes; ``inputs``: other files it reads.
    The child prints and writes as the command would; the refusals are said here, and a
    child that died is exit 3 with the FMU call it died in."""
    from ..master import (SANDBOX_POSSIBLE_CAUSE, confinement_for, load_model_info,
                          run_in_child)
    try:
        fmu_info = load_model_info(fmu, accept_problems=True)
    except Exception:                       # the command itself says what is wrong
        return work()
    confinement, notice = confinement_for(
        sandbox_settings(args), [fmu_info], [p for p in inputs if p and os.path.exists(p)],
        [p for p in outputs if p])
    if notice is not None:
        note(notice)
    if confinement is None:
        return work()
    end = run_in_child(lambda: exit_code_of(work), [("joint", fmu_info)], 0.0, 1e-3,
                       confinement)
    for text in end.refusals:
        note(text)
    if end.killed_by_us:
        info("interrupted")
        return EXIT_INTERRUPTED
    if end.signal is not None:
        info("model error: " + end.verdict("the command's process")[1])
        return EXIT_MODEL
    if end.exit_code == EXIT_MODEL:
        note(SANDBOX_POSSIBLE_CAUSE)
    return end.exit_code
