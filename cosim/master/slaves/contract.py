"""The Slave contract: what the master may call on one FMU instance, and in which order.

Every implementation — FMI 2.0 CS (:mod:`.fmi2`), FMI 3.0 CS (:mod:`.fmi3`), Model Exchange
(:mod:`.model_exchange`), the isolated slave (:mod:`.isolated`) — and the tests' mock satisfy
:class:`Slave`; ``tests/cosim/master/test_slave_contract.py`` checks each against it. Callers
use only these members: no probing for optional methods.

Call order (FMI 2.0.2 §4.2.4, FMI 3.0 §4.2.4, as the master makes it)::

    construct (instantiated) -> setup -> set_* (start values) -> enter_initialization
        -> (set_* / get_*)* -> exit_initialization
        -> ( set inputs -> step -> get outputs )* [get_state / set_state between steps]
        -> close (always; also after a failure, as the instance's health allows)

Step results are one vocabulary for every implementation (:data:`STEP_RESULTS`):

- ``"ok"``: the step is done (FMI OK or Warning);
- ``"discard"``: the FMU could not complete the step and did not ask to end (the master
  ends the run as failed: it never retries, FMI 2.0.2 §4.2.2);
- ``"terminate"``: the FMU asks to end the simulation (FMI 2.0 ``fmi2Terminated`` after a
  discard, FMI 3.0 ``terminateSimulation``, Model Exchange ``terminateSimulation``);
  :meth:`Slave.last_successful_time` says until when its outputs are valid.

Error and fatal are never returned: they raise :class:`cosim.master.errors.ModelError`
carrying the FMU's last log messages, and the slave's ``health`` remembers them.
"""
from __future__ import annotations

from typing import Callable, NamedTuple, Protocol, Sequence

#: what :meth:`Slave.do_step` and the function of :meth:`Slave.stepper` return
STEP_RESULTS = ("ok", "discard", "terminate")


class NativeFunctions(NamedTuple):
    """C addresses of an instance for the stepping core (:mod:`cosim.master.execution.core`),
    valid while it lives: its component and its DoStep, Get/SetReal (FMI 3.0: Float64)
    functions (a Model Exchange instance: its integration record and the C integration's
    functions of the FMI 2.0 signatures); ``version`` 2 or 3; FMI 3.0: the addresses of the
    flags fmi3DoStep writes (eventHandlingNeeded, terminateSimulation, earlyReturn,
    lastSuccessfulTime), which the slave itself reads when the core hands a step back."""
    component: int
    do_step: int
    get_real: int
    set_real: int
    version: int = 2
    flags: tuple = (None, None, None, None)


class Slave(Protocol):
    """One FMU instance as the master drives it (see the module's text for the call order).

    Attributes
    ----------
    info : ModelInfo
        The FMU file's model description (:mod:`cosim.master.model.info`).
    name : str
        The instance name, in every message.
    health : str
        The worst status seen: ``ok``, ``discard``, ``error``, ``fatal`` (decides what
        :meth:`close` may still call).
    deadline_enforced : bool
        True if the slave itself stops a call that does not return (an isolated slave kills
        its worker); the in-process watchdog then leaves it alone.
    close_error : str or None
        Set by :meth:`close` when ending the instance failed in a way that fails the run
        (a hang or crash at the end); None otherwise.
    """

    info: object
    name: str
    health: str
    deadline_enforced: bool
    close_error: str | None

    # -- set-up and initialization
    def setup(self, start_time: float, stop_time: float | None = None,
              tolerance: float | None = None) -> None: ...
    def enter_initialization(self) -> None: ...
    def exit_initialization(self) -> None: ...

    # -- values by FMI type (value references, values in the same order)
    def get_real(self, refs: Sequence[int]) -> list: ...
    def set_real(self, refs: Sequence[int], values: Sequence[float]) -> None: ...
    def get_integer(self, refs: Sequence[int]) -> list: ...
    def set_integer(self, refs: Sequence[int], values: Sequence[int]) -> None: ...
    def get_boolean(self, refs: Sequence[int]) -> list: ...
    def set_boolean(self, refs: Sequence[int], values: Sequence[bool]) -> None: ...
    def get_string(self, refs: Sequence[int]) -> list: ...
    def set_string(self, refs: Sequence[int], values: Sequence[str]) -> None: ...
    def get_binary(self, refs: Sequence[int]) -> list: ...
    def set_binary(self, refs: Sequence[int], values: Sequence) -> None: ...

    # -- the hot path: prebound functions for fixed value references
    def real_reader(self, refs: Sequence[int]) -> Callable[[], list]: ...
    def real_writer(self, refs: Sequence[int]) -> Callable[[Sequence[float]], None]: ...
    def stepper(self) -> Callable[[float, float], str]: ...

    # -- stepping
    def do_step(self, t: float, h: float) -> str:
        """Advance from ``t`` by ``h``: one of :data:`STEP_RESULTS`; error and fatal raise."""
    def last_successful_time(self) -> float | None:
        """After ``"terminate"``: the time up to which the FMU's outputs are valid, or None."""
    def step_status(self, status: int, t: float, h: float) -> str:
        """What a raw FMI status (discard or worse) returned by the step means: a step result,
        or the ModelError of error and fatal raised (the stepping core's failures)."""

    # -- state
    def get_state(self) -> object: ...
    def set_state(self, state: object) -> None: ...
    def free_state(self, state: object) -> None:
        """Give back a state of :meth:`get_state` (before the instance is freed; each once).
        Not for an FMU where freeing is unsafe (PythonFMU's over-release) or that failed
        fatally: its states stay allocated."""

    # -- diagnostics
    def log_tail(self, n: int = 3) -> str:
        """The last ``n`` distinct FMU log messages, oldest first, joined by `` | ``."""
    def call_in_progress(self) -> str | None:
        """The FMU call running now, named for a message (``fmi2DoStep(t = 2 s, h = 0.001 s)``),
        or None; read from another thread by the watchdog."""
    def note_status(self, status: int) -> None:
        """Remember a raw FMI status in ``health``."""
    def call_error(self, what: str, reason: object) -> Exception:
        """The ModelError of a failed call ``what``: instance, file, reason, FMU log."""
    def stats(self) -> dict:
        """Solver statistics (Model Exchange); empty for co-simulation."""

    # -- inputs that are samples of a smooth signal
    def declare_smooth_inputs(self, refs: Sequence[int]) -> None:
        """The continuous inputs ``refs`` carry samples of a smooth signal (an extrapolated
        connection, a drive's sine): a change of their value at a communication point is no
        jump of the model's right-hand side. A slave with an integrator of its own (Model
        Exchange) keeps its history across such changes and restarts at any other; the others
        ignore it. Before the first step."""

    # -- the stepping core
    def native_functions(self) -> NativeFunctions | None:
        """The C functions the stepping core calls, or None where it cannot call this slave
        directly (not an instance in this process with scalar Float64 variables only: a CS
        instance's own functions, a Model Exchange instance's C integration)."""

    def close(self) -> None:
        """Terminate and free as ``health`` allows; never raises (see ``close_error``)."""
