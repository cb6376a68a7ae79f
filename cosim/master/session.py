"""A co-simulation stepped by its caller, saved and restored as a whole (shooting, bisection).

The same :class:`~cosim.master.execution.Execution` (connections, algorithm, extrapolation)
as a recorded run, but the caller advances it step by step, sets driven inputs between
steps, reads outputs, and saves / restores the complete state: every FMU's FMUstate
(``fmi2GetFMUstate`` / ``fmi2SetFMUstate``, FMI 2.0.2 §2.1.8) together with the master's own
memory (input and output values, the previous outputs that extrapolation uses, the step
count). Saving needs every FMU to declare ``canGetAndSetFMUstate``; all run in this process.
"""
from __future__ import annotations

from dataclasses import dataclass

from .errors import ConfigError, UnsupportedFmuError
from .execution import Execution
from .slaves import make_slave
from .system import System, split_name


class Driven:
    """A manipulator whose value the caller sets (``None``: leave the input alone)."""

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
        ex = self.execution
        for k in range(self.k, self.k + n_steps):
            ex.advance(k)
            self.k = k + 1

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
        return Snapshot(self.k, states, values, tuple(self.execution._man_last))

    def restore(self, snap: Snapshot) -> None:
        """Back to a saved state (driven inputs keep the values set since)."""
        for inst, state, (ins, outs, prev) in zip(self.instances, snap.fmu_states, snap.values):
            inst.slave.set_state(state)
            inst.in_values[:], inst.out_values, inst.out_prev = ins, list(outs), list(prev)
        self.execution._man_last[:] = snap.man_last
        self.k = snap.k

    def close(self) -> None:
        for inst in self.instances:
            inst.slave.close()
        self.instances = []
