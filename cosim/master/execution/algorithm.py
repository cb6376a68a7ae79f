"""Fixed-step co-simulation algorithms: Gauss–Seidel (default) and Jacobi.

Timing (which value each FMU sees during the step [t_k, t_k+1]):

- **Jacobi**: every input holds the source's output at t_k (one-step coupling
  delay on every connection).
- **Gauss–Seidel**: instances step in order; an input whose source was already
  stepped holds the source's output at t_k+1 (no delay), the others hold t_k
  (one-step delay). The default order steps consumers of state outputs first
  (see :meth:`cosim.master.system.spec.System.gauss_seidel_order`): the joint gets θ_k, s_k
  (as it expects at the start of its step) and the vehicle then gets the joint
  torque at t_k+1.
- **extrapolate** (optional, per connection or for all): instead of the last
  value, an input holds a first-order estimate of its source at the step
  midpoint t_k + h/2: y_k + (y_k − y_k−1)/2 for a delayed value, (y_k + y_k+1)/2
  for a fresh one. Right for inputs an FMU holds over the step (a force); wrong
  for inputs an FMU reads as the value at the step start (the joint's θ_k, s_k,
  from which it builds its own path), so the default bus system never
  extrapolates those.

Recorded sample k belongs to t_k = t0 + k·h: outputs after the step that ends
at t_k, inputs as held during that step.
"""
from __future__ import annotations

from dataclasses import dataclass

from cosim.master.errors import ModelError, TerminationRequested
from .instance import Instance
from cosim.master.slaves.base import step_name


@dataclass(frozen=True)
class Link:
    """A resolved connection: target slot ← source slot × scale + offset."""

    src: int
    src_slot: int
    dst: int
    dst_slot: int
    scale: float
    offset: float
    extrapolate: bool = False


class FixedStepAlgorithm:
    """Gauss–Seidel or Jacobi stepping of the instances (extrapolation is per link)."""

    def __init__(self, kind: str = "gauss-seidel"):
        if kind not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"algorithm {kind!r}: use 'gauss-seidel' or 'jacobi'")
        self.kind = kind
        self.instances: list[Instance] = []
        self.links_into: dict = {}
        self.order: list[int] = []
        self.k = 0

    def setup(self, instances: list[Instance], links: list[Link], order: list[int]) -> None:
        self.instances, self.order = instances, order
        # per target instance: (source instance, source slot, target slot, scale, offset, extrapolate)
        self.plan = {i: [(instances[ln.src], ln.src_slot, ln.dst_slot, ln.scale, ln.offset,
                          ln.extrapolate, ln.src) for ln in links if ln.dst == i]
                     for i in range(len(instances))}
        self._seq = {i: (instances[i], self.plan[i]) for i in range(len(instances))}
        self._ordered = [instances[i] for i in order]

    def _set_inputs(self, i: int, overrides: dict, stepped) -> None:
        inst, plan = self._seq[i]
        values = inst.in_values
        for src, s_slot, d_slot, scale, offset, extrapolate, src_index in plan:
            y = src.out_values[s_slot]
            if scale is None:                 # Boolean and String: copied as they are
                values[d_slot] = y
                continue
            if extrapolate and self.k > 0:
                y_prev = src.out_prev[s_slot]
                y = 0.5 * (y + y_prev) if src_index in stepped else y + 0.5 * (y - y_prev)
            values[d_slot] = y * scale + offset
        if overrides:
            for slot, value in overrides.get(i, {}).items():
                values[slot] = value
        inst._write(values)

    def set_initial_inputs(self, i: int) -> None:
        """Inputs of instance ``i`` from its sources' current outputs (initialization mode)."""
        k, self.k = self.k, 0             # no extrapolation: no history yet
        self._set_inputs(i, {}, ())
        self.k = k

    @staticmethod
    def end_on_status(inst: Instance, status: str, t: float, h: float):
        """A step that did not return 'ok': 'terminate' (the FMU asks to end) ends the run
        cleanly, a discard fails it (:mod:`cosim.master.slaves.contract`)."""
        log = inst.slave.log_tail()
        if status == "terminate":
            last = inst.slave.last_successful_time()
            raise TerminationRequested(inst.name, t if last is None else last, log)
        raise ModelError(f"{inst.name}: {step_name(inst.info)}(t = {t:.6g} s, h = {h:.3g} s) "
                         f"returned {status} (reported by the FMU; not retried, FMI 2.0.2 "
                         "§4.2.2, FMI 3.0 §4.2.1)"
                         + (f"; FMU log: {log}" if log else ""))

    @staticmethod
    def _ended_at_step_end(exc: TerminationRequested, t: float, h: float) -> bool:
        """The FMU completed the step before asking to end: its outputs at t + h are valid."""
        return abs(exc.time_s - (t + h)) <= 1e-9 * max(1.0, abs(t + h))

    def _advance(self, i: int, t: float, h: float) -> None:
        inst = self.instances[i]
        status = inst.step(t, h)
        if status != "ok":
            self.end_on_status(inst, status, t, h)
        inst.read_outputs(t + h)

    def finish_after_termination(self, exc: TerminationRequested, i: int, rest, t: float,
                                 h: float, overrides, stepped: set):
        """Instance ``i`` asked to end the run. At the step end, the other instances complete
        the step so that the sample at t + h is whole (fmpy records it too); then the run ends."""
        stepped.add(i)
        if not self._ended_at_step_end(exc, t, h):
            raise exc
        self.instances[i].read_outputs(t + h)
        exc.step_complete = True
        for i in rest:
            self._set_inputs(i, overrides, stepped)
            try:
                self._advance(i, t, h)
            except TerminationRequested as other:
                if not self._ended_at_step_end(other, t, h):
                    exc.step_complete = False
            stepped.add(i)
        raise exc

    def jacobi_steps(self, t: float, h: float, first: int = 0, status: str | None = None) -> None:
        """Jacobi: step the instances from position ``first`` of the order (``status``: what
        the one at ``first`` already returned), then read every output. An instance that
        asks to end at the step end lets the others complete the step first."""
        ended = None
        for n, inst in enumerate(self._ordered[first:]):
            st = status if n == 0 and status is not None else inst.step(t, h)
            if st != "ok":
                try:
                    self.end_on_status(inst, st, t, h)
                except TerminationRequested as exc:
                    if not self._ended_at_step_end(exc, t, h):
                        raise
                    ended = ended or exc
        for inst in self._ordered:
            inst.read_outputs(t + h)
        if ended is not None:
            ended.step_complete = True
            raise ended

    def step(self, k: int, t: float, h: float, overrides: dict) -> None:
        """Advance every instance from t = t0 + k h to t + h."""
        self.k = k
        if self.kind == "jacobi":
            for i in self.order:
                self._set_inputs(i, overrides, ())
            self.jacobi_steps(t, h)
            return
        stepped: set = set()
        for n, i in enumerate(self.order):
            self._set_inputs(i, overrides, stepped)
            try:
                self._advance(i, t, h)
            except TerminationRequested as exc:
                self.finish_after_termination(exc, i, self.order[n + 1:], t, h, overrides,
                                              stepped)
            stepped.add(i)
