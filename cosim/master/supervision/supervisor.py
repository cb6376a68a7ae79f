"""A whole run in a supervised child process: every FMU in that process, on the stepping core.

Isolation at the level of a run, not of an FMU call. The parent forks once after it has
validated the system; the child makes the FMUs, steps them (on the compiled core where it can
run the system) and writes every output itself, with the in-process watchdog for hangs and
signals as any in-process run. The parent only waits:

- the child ends with an exit code: that is the command's;
- the child dies by a signal (an FMU's segfault, an abort): the parent reads in the shared
  *arena* (:mod:`cosim.master.slaves.calls`) which FMU call it died in — the core's run record
  or the slaves' call records — for :class:`ChildEnd`; the caller turns the child's partial
  pair into a finished one (:func:`cosim.master.results.csv_stream.finish_dead_pair`);
- a signal to the parent (Ctrl-C, SIGTERM) is passed on to the child, which stops at its next
  step boundary and writes its outputs; a child that has not ended :data:`KILL_GRACE_S` after
  that is killed (its partial pair is then finished as ``interrupted``).

Whatever way the child ends, its extracted FMUs are removed at once. The cost is one fork
(a few ms): every run of ``--isolate auto`` goes this way, our own FMUs too.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from dataclasses import dataclass
from typing import Callable

#: after passing a signal on, how long the child may take to write its outputs and end
KILL_GRACE_S = 30.0


@dataclass(frozen=True)
class ChildEnd:
    """How a supervised child ended: ``exit_code`` (it exited) or ``signal`` (it was killed),
    ``call``: the FMU call it died in (None: in none, or not known), ``killed_by_us``: the
    parent killed it after a signal (it did not end within the grace)."""

    pid: int
    exit_code: int | None
    signal: int | None
    call: str | None = None
    killed_by_us: bool = False
    arena: object = None
    #: what the sandbox refused the child, one sentence per kind of attempt (none: not
    #: confined, or nothing refused)
    refusals: tuple = ()

    def signal_text(self) -> str:
        """``signal 11 (SIGSEGV)``."""
        from cosim.master.slaves.calls import signal_text
        return signal_text(self.signal)

    def death(self, process: str = "the run's process") -> str | None:
        """How a child killed by a signal died, the FMU call named where it was in one
        ("joint (x.fmu): the FMU crashed with signal 11 (SIGSEGV) in fmi2DoStep(…)"); None
        when it exited."""
        if self.signal is None:
            return None
        if self.call is not None:
            from cosim.master.slaves.calls import crash_words
            return crash_words(self.call, self.signal)
        return f"{process} died by {self.signal_text()}"

    def verdict(self, process: str = "the run's process", after: str = "",
                suspects: str = "") -> tuple[str, str]:
        """(status, reason) of a child that did not end by itself, in the words every caller
        says: ``interrupted`` when the parent killed it after a signal; else ``failed`` — by
        a signal (the FMU call named, or "outside any FMU call" and the ``suspects``), or by
        its exit code. ``process``: what the child was; ``after``: what the caller adds
        (default "<process> is gone")."""
        if self.killed_by_us:
            return "interrupted", (f"interrupted by the user; {process} did not end in time "
                                   "after the signal and was killed")
        if self.signal is None:
            return "failed", f"{process} ended with exit code {self.exit_code}"
        where = "" if self.call is not None else " outside any FMU call" + (
            f" ({suspects})" if suspects else "")
        return "failed", f"{self.death(process)}{where}; {after or process + ' is gone'}"


def run_in_child(child: Callable[[], int], named_infos, t0: float, h: float,
                 confinement=None) -> ChildEnd:
    """Run ``child()`` (returning an exit code) in a forked process and supervise it.

    ``named_infos``: (instance name, model info) of the system's instances;
    ``t0``, ``h``: the experiment's, to name a step the child died in. The arena stays with
    the returned :class:`ChildEnd` (its ``arena``) for the rows the child left.
    ``confinement``: a :class:`cosim.master.sandbox.Confinement` (:func:`.confinement_for`)
    that the child enters before it loads an FMU, or None (not confined); its refusals,
    each naming the FMU call it came from, are the ChildEnd's.
    """
    from cosim.master.model.archive import remove_extractions
    from cosim.master.arena import new_arena
    from cosim.master.procstat import die_with_parent
    arena = new_arena()
    for stream in (sys.stdout, sys.stderr):
        stream.flush()                     # nothing buffered is written twice
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:                           # the child: never returns
        die_with_parent()     # (a parent already gone is noticed in _child_main)
        _child_main(child, arena, [name for name, _ in named_infos], parent, confinement)
    refusals: list = []
    try:
        if confinement is not None:
            confinement.watch(pid, lambda: call_in_arena(arena, named_infos, t0, h))
        status, killed = _wait(pid)
    finally:
        remove_extractions(pid)
        if confinement is not None:
            from cosim.master.sandbox import refusal_text
            refusals = [refusal_text(r) for r in confinement.finish()]
    if os.WIFEXITED(status):
        return ChildEnd(pid, os.WEXITSTATUS(status), None, killed_by_us=killed, arena=arena,
                        refusals=tuple(refusals))
    sig = os.WTERMSIG(status)
    return ChildEnd(pid, None, sig, call_in_arena(arena, named_infos, t0, h), killed, arena,
                    tuple(refusals))


def confinement_for(settings, infos, inputs=(), outputs=(), isolate: str = "auto"):
    """(the Confinement of a run's process or None, a notice or None) by ``settings`` (a
    :class:`cosim.master.sandbox.SandboxSettings`): ``infos`` the run's FMUs (their files
    and extracted folders are read), ``inputs`` other files it reads, ``outputs`` the files
    or folders it writes; ``isolate``: where its FMUs run (``--isolate``). The C parts a
    confined child would otherwise compile (it may not start the compiler) are built here."""
    from cosim.master import sandbox
    from cosim.master.clib import cache_dir
    from cosim.master.model.archive import extracted
    from cosim.master.slaves.factory import built_by_us
    from cosim.master.slaves.me_native import library as me_library
    foreign = any(not built_by_us(info) for info in infos)
    mode = sandbox.mode_of(settings)
    confine, notice = sandbox.decide(mode, foreign, isolate)
    if not confine or isolate == "always":   # always: each worker confines itself
        sandbox.not_confined(notice or ("--sandbox off" if mode == "off" else
                                        "every FMU of the run was built by buscosim "
                                        "(--sandbox auto)" if not confine else
                                        "--isolate always: each FMU's worker is confined"))
        return None, notice
    from cosim.master.execution.core import library as core_library
    import fmpy  # noqa: F401  (its import runs ldconfig: here, not in the confined child)
    core_library()                       # built (and loaded) here: the child may not compile
    me_library()
    reads = [*inputs, cache_dir(), *(str(i.path) for i in infos),
             *(extracted(i) for i in infos)]
    return sandbox.Confinement(sandbox.resolve(settings, reads, outputs)), None


def warm_up() -> None:
    """Load, in this process, what every supervised child would otherwise load again: the
    master's modules, fmpy's FMI bindings and the compiled stepping core (our code and
    libraries only; an FMU's library is loaded in the child, where its code may crash).
    A process that forks a child per case calls it once: a child then starts warm (the
    imports cost a forked case 40 ms of its 90)."""
    if _WARM:
        return
    import importlib
    for name in ("fmpy.fmi2", "fmpy.fmi3", "cosim.master.execution.execution"):
        importlib.import_module(name)          # the bindings and loop a slave uses
    from cosim.master.execution.core import library
    library()
    _WARM.append(True)


_WARM: list = []


def _child_main(child, arena, names, parent: int, confinement) -> None:
    from cosim.master.model.archive import adopt_inherited_extractions
    from cosim.master.model.pythonfmu_rules import exit_process
    from cosim.master.arena import share
    from cosim.master.errors import ConfigError
    code = 1
    try:
        adopt_inherited_extractions()
        if os.getppid() != parent:         # gone before the death signal was asked for
            exit_process(1, hard=True)
        share(arena, names)
        if confinement is not None:        # for good, before any FMU library is loaded
            try:
                confinement.enter()
            except ConfigError as exc:
                sys.stderr.write(f"error: {exc}\n")
                exit_process(2, hard=True)
        code = child()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:                  # the child function maps errors to codes itself
        import traceback
        traceback.print_exc()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        exit_process(code, hard=True)


def _wait(pid: int) -> tuple[int, bool]:
    """The child's wait status; a signal here (KeyboardInterrupt from the CLI's handler) is
    passed on as SIGTERM, then the child is killed if it does not end within the grace."""
    deadline, killed = None, False
    while True:
        try:
            if deadline is None:
                return os.waitpid(pid, 0)[1], killed
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return status, killed
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                killed, deadline = True, None
                continue
            time.sleep(0.02)
        except KeyboardInterrupt:
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            if deadline is None and not killed:
                deadline = time.monotonic() + KILL_GRACE_S


def call_in_arena(arena, named_infos, t0: float, h: float) -> str | None:
    """The FMU call a dead run's process was in, from its arena (None: in none)."""
    from cosim.master.execution.core.loop import core_call_in
    from cosim.master.slaves.base import describe_call
    from cosim.master.slaves.calls import records_of
    text = core_call_in(arena, named_infos, t0, h)
    if text is not None:
        return text
    for (name, info), (code, t, step) in zip(named_infos, records_of(arena, len(named_infos))):
        text = describe_call(name, info, code, t, step)
        if text is not None:
            return text
    return None
