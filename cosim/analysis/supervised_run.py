"""The Python API's bus run as ``buscosim run`` makes it: with ``isolate="auto"`` and an FMU
we did not build, the whole run goes to a supervised child process (the process is the
isolation; every FMU runs in it on the stepping core), never per call through a worker.

The child runs :func:`cosim.analysis.verdict_run.run_with_verdict` as the CLI's child does and
hands back the outcome (status, reason, verdict, joint check, notices, the recorded columns)
as a pickle; an exception of the child is raised again here, with its type. A child that
dies — an FMU's segfault — is a ``failed`` outcome naming the call it died in (its partial
trace finished when a CSV was asked for), never a dead interpreter; what the child extracted
is removed before this returns.
"""
from __future__ import annotations

import dataclasses
import os
import pickle
import tempfile
from pathlib import Path

from ..bus.run import RunOutcome, plan_bus, versions
from ..bus.system import RunOptions
from ..master import (RunResult, System, TraceTable, built_by_us, confinement_for,
                      finish_dead_pair, run_in_child, sandbox_mode_of as mode_of,
                      spec_as_dict, supervised)


def needs_supervision(opts: RunOptions, system: System) -> bool:
    """``isolate="auto"`` and an FMU that is not ours (the CLI's rule for a supervised run),
    or one that allows one instance per process (a PythonFMU joint: a notebook cell run
    again would fail in this process, and its binary would load into the caller's)."""
    if opts.isolate != "auto" or supervised():
        return False
    return mode_of(opts.sandbox) == "on" or \
        any(not built_by_us(info) or info.once_per_process for info in system.infos.values())


def run_bus_api(opts: RunOptions, outputs=None, progress: bool = False, step=None):
    """The API's bus run: supervised where ``buscosim run`` would supervise it
    (:func:`needs_supervision`), else in this process; a joint whose torque convention is in
    doubt, a step too coarse and each sandbox refusal also warn
    (:class:`~cosim.master.BuscosimWarning`). ``outputs``: a
    :class:`~cosim.analysis.verdict_run.RunOutputs`; ``progress``: a ``tqdm.auto`` bar
    (:mod:`.progress`); ``step``: a :class:`~cosim.analysis.step_check.StepChoice`.
    A :class:`~cosim.analysis.verdict_run.BusRun`."""
    from .verdict_run import RunOutputs
    outputs = outputs or RunOutputs()
    from ..master import ProgressObserver, n_steps
    plan = plan_bus(opts)              # bound, loaded and planned once, for either place
    observers, bar = [], None
    if progress:                       # the run's process reports, this one draws
        from .progress import FollowingBar, SharedFraction
        shared = SharedFraction()
        observers = [ProgressObserver(shared.report, n_steps(plan.system.spec.experiment),
                                      0.2)]
        bar = FollowingBar(shared, opts.stop_s)
    try:
        bus = _run_where_due(opts, plan, outputs, observers, step)
    finally:
        if bar is not None:
            bar.close()
    _warn(bus)
    return bus


def _run_where_due(opts, plan, outputs, observers, step):
    import warnings

    from ..master import BuscosimWarning
    from .verdict_run import run_with_verdict
    system = plan.system
    if needs_supervision(opts, system):
        return run_bus_supervised(opts, system, outputs, plan, observers, step)
    # in this process: a notice if the sandbox would have held it
    notice = None if supervised() else confinement_for(
        opts.sandbox, list(system.infos.values()),
        isolate="always" if opts.isolate == "always" else "never")[1]
    if opts.isolate == "never" and not supervised():
        bus = _guarded(system, outputs, lambda: run_with_verdict(opts, outputs, observers,
                                                                 plan, step))
    else:
        bus = run_with_verdict(opts, outputs, observers, plan, step)
    if notice is not None:
        bus.outcome.notices.insert(0, notice)
        warnings.warn(notice, BuscosimWarning, stacklevel=4)
    return bus


def _guarded(system: System, outputs, run):
    """``isolate="never"``: ``run()`` in this interpreter, its stepping on the compiled core
    under crash recovery (:func:`cosim.master.recover_crashes`): an FMU call that crashes
    there fails the run naming the call, the pair is written as for any failed run, and the
    interpreter goes on, told (a BuscosimWarning) that the FMU may have damaged its memory.
    A crash elsewhere (loading, initialization, the Python loop) is the crash guard's, as in
    ``buscosim run --isolate never``: it finishes the partial pair (``failed``, the call
    named), removes what the run extracted and ends this process. ``isolate="auto"`` keeps
    every crash out of the interpreter."""
    import warnings

    from ..master import BuscosimWarning, recover_crashes

    def unguarded(why: str) -> None:
        warnings.warn(f'isolate="never" without the crash guard ({why}): a crash of an FMU '
                      "ends this interpreter and leaves its partial trace", BuscosimWarning,
                      stacklevel=6)

    def recovering():
        with recover_crashes() as guard:
            bus = run()
        if guard.crashes:
            warnings.warn(bus.outcome.result.reason, BuscosimWarning, stacklevel=7)
        return bus
    return run_guarded(system, outputs.csv_path, outputs.plot_path, recovering, unguarded)


def run_guarded(system: System, csv_path, plot_path, run, unguarded):
    """``run()`` in this process under the crash guard (``--isolate never`` and the API's
    ``isolate="never"``): a fatal signal makes the process the finisher
    (``cosim.cli.crash_finish``), which finishes the partial pair at ``csv_path`` (None:
    none), draws ``plot_path`` and says the call it died in. ``unguarded(why)``: said when
    the guard cannot be installed (no C compiler). What ``run()`` returns."""
    import sys

    from ..master import CRASH_SIGNAL_SLOT, crash_guarded
    finisher = [sys.executable, "-m", "cosim.cli.crash_finish", "{state}", CRASH_SIGNAL_SLOT]
    state = {"out": None if csv_path is None else str(csv_path),
             "plot": None if plot_path is None else str(plot_path), "system": system}
    for stream in (sys.stdout, sys.stderr):
        stream.flush()                     # what is said before the run outlives a crash
    with crash_guarded(list(system.infos), state, finisher) as why:
        if why is not None:
            unguarded(why)
        return run()


def _warn(bus) -> None:
    """What the caller must hear of as Python warnings: a joint whose convention is in
    doubt, each refusal of the sandbox."""
    import warnings

    from ..master import BuscosimWarning, is_sandbox_refusal
    if bus.joint_check is not None and bus.joint_check.warning:
        warnings.warn(bus.joint_check.text, BuscosimWarning, stacklevel=4)
    if bus.step_check is not None and not bus.step_check.fine:
        warnings.warn(f"step check: {bus.step_check.sentence()}", BuscosimWarning,
                      stacklevel=4)
    for text in bus.outcome.notices:
        if is_sandbox_refusal(text):
            warnings.warn(text, BuscosimWarning, stacklevel=4)


def run_bus_supervised(opts: RunOptions, system: System, outputs, plan=None, observers=(),
                       step=None):
    """:func:`~cosim.analysis.verdict_run.run_with_verdict` of ``opts`` in a supervised
    child (``system``: the run's, built from ``opts``; ``plan``: its plan, which the fork
    hands to the child; ``outputs``, ``step``: as there): a
    :class:`~cosim.analysis.verdict_run.BusRun`."""
    from .verdict_run import BusRun, run_with_verdict
    exp = system.spec.experiment
    confinement, _ = confinement_for(exp.sandbox, list(system.infos.values()),
                                     [opts.joint_map] if opts.joint_map else [],
                                     [p for p in (outputs.csv_path, outputs.plot_path) if p])
    end, bus = in_supervised_child(
        lambda: _portable(run_with_verdict(opts, outputs, observers, plan, step)),
        list(system.infos.items()), exp.start_s, exp.step_s, confinement)
    if bus is not None:
        return _rebuilt(bus, system)
    return _dead(end, system, outputs.csv_path, BusRun)


def in_supervised_child(compute, named_infos, t0: float, h: float, confinement=None):
    """``compute()`` in a supervised child (:func:`cosim.master.run_in_child`, the same
    arguments): (its ChildEnd, its picklable value; None when the child did not end by
    itself with one: it died, or was killed). An exception of ``compute`` is raised here
    again, as it was. The value comes back through a file without a name, open before the
    fork: no path to allow in the child's sandbox, nothing to remove afterwards."""
    with tempfile.TemporaryFile(prefix="buscosim_outcome_") as back:
        def child() -> int:
            try:
                payload = {"value": compute()}
            except BaseException as exc:          # raised again in the caller, as it was
                payload = {"error": exc}
            with os.fdopen(os.dup(back.fileno()), "wb") as fh:
                pickle.dump(payload, fh)
            return 0
        end = run_in_child(child, named_infos, t0, h, confinement)
        if end.exit_code == 0 and not end.killed_by_us and back.seek(0, os.SEEK_END) > 0:
            back.seek(0)
            payload = pickle.load(back)
            if "error" in payload:
                raise payload["error"]
            return end, payload["value"]
        return end, None


def _portable(bus):
    """The child's BusRun without what cannot cross a process (the recorder, the System)."""
    outcome = bus.outcome
    columns = {k: v for k, v in outcome.data().items()}
    table = outcome.table
    return {"result": dataclasses.replace(outcome.result, recorder=None),
            "sidecar_path": outcome.sidecar_path, "notices": list(outcome.notices),
            "table": dataclasses.replace(table, columns=columns) if table is not None
            else TraceTable(columns, {"time_s": "s"}, {}),
            "verdict": bus.verdict, "word": bus.word, "sentence": bus.sentence,
            "joint_check": bus.joint_check, "step_check": bus.step_check,
            "plot_path": outcome.plot_path}


def _rebuilt(p: dict, system: System):
    from .verdict_run import BusRun
    outcome = RunOutcome(p["result"], system, p["sidecar_path"], p["notices"], p["table"],
                         verdict=p["verdict"], word=p["word"], sentence=p["sentence"],
                         joint_check=p["joint_check"], step_check=p["step_check"],
                         plot_path=p["plot_path"])
    return BusRun(outcome, p["verdict"], p["word"], p["sentence"], p["joint_check"],
                  p["step_check"])


def _dead(end, system: System, csv_path, bus_run):
    """The child died (or was killed after a Ctrl-C): a failed/interrupted outcome."""
    status, reason = end.verdict(after="the run's process is gone (the caller's is not)")
    result = RunResult(status, None, reason=reason, engine="core")
    side, columns = None, {}
    if csv_path is not None:
        side, _ = finish_dead_pair(csv_path, end.pid, result, system, spec_as_dict(system.spec),
                                   versions(), end.arena)
        if side is not None and Path(csv_path).is_file():
            import pandas as pd
            frame = pd.read_csv(csv_path)
            columns = {k: frame[k].to_numpy() for k in frame.columns}
    outcome = RunOutcome(result, system, side, [reason, *end.refusals],
                         TraceTable(columns, {"time_s": "s"}, {}), word="failed",
                         sentence=f"{status}: {reason}")
    return bus_run(outcome, None, "failed", outcome.sentence, None)
