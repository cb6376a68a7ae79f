"""A co-simulation stepped by its caller, saved and restored as a whole (shooting, bisection).

The same :class:`~cosim.master.execution.execution.Execution` (connections, algorithm, extrapolation)
as a recorded run, but the caller advances it step by step, sets driven inputs between
steps, reads outputs, and saves / restores the complete state: every FMU's FMUstate
(``fmi2GetFMUstate`` / ``fmi2SetFMUstate``, FMI 2.0.2 §2.1.8) together with the master's own
memory (input and output values, the previous outputs that extrapolation uses, the step
count). Saving needs every FMU to declare ``canGetAndSetFMUstate``; all run in this process.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

from cosim.master.errors import ConfigError, UnsupportedFmuError
from .cpu import count_loop_cpu
from .execution import Execution
from cosim.master.slaves.factory import make_slave
from cosim.master.system.spec import System, split_name

#: advance() uses the compiled core from this many steps on (one step: the Python loop)
CORE_MIN_STEPS = 16


class Driven:
    """A manipulator whose value the caller sets (``None``: leave the input alone)."""

    constant = True            # between two settings: the same value every step

    def __init__(self, target: str, value: float | None = None):
        self.target, self.value = target, value

    def value_at(self, k: int, t0: float, h: float):
        return self.value


@dataclass(frozen=True)
class Snapshot:
    """The saved state of a :class:`Session` (opaque; give it back to :meth:`Session.restore`)."""

    k: int
    fmu_states: tuple
    values: tuple
    man_last: tuple


class Session:
    """Step a system, set driven inputs, read outputs, save and restore everything.

    Parameters
    ----------
    system : System
        Validated; its events act as in a run.
    driven : sequence of str
        ``"instance.input"`` names the caller sets with :meth:`set` between steps.
    """

    def __init__(self, system: System, driven=()):
        self._cannot_save = [f"{info.path.name}: does not declare canGetAndSetFMUstate (FMI "
                             "2.0.2 §2.1.8), so its state cannot be saved and restored"
                             for info in system.infos.values() if not info.can_get_set_state]
        self._driven = {name: Driven(name) for name in driven}
        self.execution = Execution(system, manipulators=list(self._driven.values()),
                                   slave_factory=make_slave)
        self.instances: list = []
        self.k = 0
        self._names = list(system.infos)

    def __enter__(self):
        try:
            self.execution.start(self.instances)
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def time_s(self) -> float:
        ex = self.execution
        return ex.t0 + self.k * ex.h

    @property
    def step_s(self) -> float:
        return self.execution.h

    def set(self, name: str, value: float | None) -> None:
        """The value of a driven input from the next step on (None: no longer imposed)."""
        if name not in self._driven:
            raise ConfigError(f"{name!r} is not a driven input of this session "
                              f"(driven: {sorted(self._driven)})")
        self._driven[name].value = value

    def reader(self, name: str):
        """A function returning the current value of output ``"instance.output"``."""
        inst_name, var = split_name(name, "output")
        inst = self.instances[self._names.index(inst_name)]
        if var not in inst.out_names:
            raise ConfigError(f"{name!r} is not an output the session reads; it reads "
                              f"{[f'{inst_name}.{n}' for n in inst.out_names]}")
        slot = inst.out_names.index(var)
        return lambda: inst.out_values[slot]

    def advance(self, n_steps: int = 1) -> None:
        """``n_steps`` communication steps (a model failure raises ModelError)."""
        if n_steps >= CORE_MIN_STEPS and self._core(()) is not None:
            _, error = self.advance_recorded(n_steps, ())
            if error is not None:
                raise error
            return
        ex, cpu0 = self.execution, time.thread_time()
        try:
            for k in range(self.k, self.k + n_steps):
                ex.advance(k)
                self.k = k + 1
        finally:
            count_loop_cpu(time.thread_time() - cpu0)

    def advance_recorded(self, n_steps: int, names) -> tuple:
        """``n_steps`` steps and the outputs ``names`` after each: (rows: steps done ×
        (1 + len(names)), the step count then the values; the exception that ended the steps
        early, not raised, or None). On the compiled core where it can run the system."""
        import numpy as np

        from cosim.master.execution.core.loop import finish_step
        from cosim.master.errors import ModelError, TerminationRequested
        core = self._core(tuple(names))
        if core is None:
            return self._python_recorded(n_steps, names)
        core.load()
        blocks, cpu0 = [], time.thread_time()
        k = core.run(self.k, lambda b: blocks.append(b.copy()), lambda k: False,
                     k_end=self.k + n_steps)
        count_loop_cpu(time.thread_time() - cpu0)
        self.k, error = k, None
        if core.failure is not None:
            try:
                finish_step(self.execution, self.instances, k, core.failure)
            except (ModelError, TerminationRequested) as exc:
                error = exc
        rows = np.concatenate(blocks) if blocks else np.zeros((0, 1 + len(names)))
        return rows, error

    def _python_recorded(self, n_steps: int, names) -> tuple:
        import numpy as np

        from cosim.master.errors import ModelError, TerminationRequested
        readers = [self.reader(n) for n in names]
        rows, cpu0 = [], time.thread_time()
        try:
            for _ in range(n_steps):
                self.execution.advance(self.k)
                self.k += 1
                rows.append([self.k] + [read() for read in readers])
        except (ModelError, TerminationRequested) as exc:
            return np.array(rows).reshape(-1, 1 + len(names)), exc
        finally:
            count_loop_cpu(time.thread_time() - cpu0)
        return np.array(rows).reshape(-1, 1 + len(names)), None

    def _core(self, names: tuple):
        """The compiled core recording ``names`` (built once per tuple), or None."""
        cores = self.__dict__.setdefault("_cores", {})
        if names not in cores:
            from .core.loop import step_loop
            cols = []
            for name in names:
                inst_name, var = split_name(name, "output")
                i = self._names.index(inst_name)
                cols.append((name, i, "out", self.instances[i].out_names.index(var)))
            cores[names] = step_loop(self.execution, self.instances, (), cols)[0]
        return cores[names]

    @property
    def can_save(self) -> bool:
        """True if every FMU can get and set its state (:meth:`save`, :meth:`restore`)."""
        return not self._cannot_save

    def save(self) -> Snapshot:
        """The complete state now (UnsupportedFmuError naming the FMUs that cannot)."""
        if self._cannot_save:
            raise UnsupportedFmuError("; ".join(self._cannot_save))
        states = tuple(inst.slave.get_state() for inst in self.instances)
        values = tuple((list(i.in_values), list(i.out_values), list(i.out_prev))
                       for i in self.instances)
        return Snapshot(self.k, states, values, tuple(self.execution.event_last))

    def restore(self, snap: Snapshot) -> None:
        """Back to a saved state (driven inputs keep the values set since)."""
        for inst, state, (ins, outs, prev) in zip(self.instances, snap.fmu_states, snap.values):
            inst.slave.set_state(state)
            inst.in_values[:], inst.out_values, inst.out_prev = ins, list(outs), list(prev)
        self.execution.event_last[:] = snap.man_last
        self.k = snap.k

    def free(self, snap: Snapshot) -> None:
        """Give back the FMU states of a snapshot no longer wanted (once; before close)."""
        for inst, state in zip(self.instances, snap.fmu_states):
            inst.slave.free_state(state)

    def close(self) -> None:
        for inst in self.instances:
            inst.slave.close()
        self.instances = []
        self.__dict__.pop("_cores", None)      # bound to the closed instances
