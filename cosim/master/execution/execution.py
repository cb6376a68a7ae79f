"""Execution: owns the instances, one algorithm, observers and manipulators (libcosim's shape).
Each step k (t = t0 + k h, from the integer step count): manipulators give the values they
impose for [t, t + h]; the algorithm sets inputs, steps every instance, reads and checks
outputs; observers sample at t + h. The run's notices end with the sandbox's refusals."""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

from .algorithm import FixedStepAlgorithm, Link
from cosim.master.errors import ConfigError, ModelError, TerminationRequested
from cosim.master.model.types import FAMILY, TEXT, WIDE_INTEGERS, typed_start
from .cpu import count_loop_cpu
from .instance import Instance
from cosim.master.slaves.fmi2 import start_value_setter
from .manipulators import SetValue, from_event
from cosim.master.slaves.factory import slave_factory as remote_factory
from .observers import TimeSeriesRecorder
from .interrupt import stepping_ended, stepping_started, stop_requested
from .symptoms import frozen_output_notices
from cosim.master.sandbox import new_run, sandbox_notices
from cosim.master.system.spec import System, n_steps, split_name



@dataclass
class RunResult:
    """Outcome of a run: status 'ok', 'terminated' (an FMU asked to end), 'failed' or
    'interrupted', and what was recorded."""

    status: str
    recorder: TimeSeriesRecorder
    failed_at_s: float | None = None
    reason: str = ""
    notices: list = field(default_factory=list)
    steps_done: int = 0
    solver_stats: dict = field(default_factory=dict)   # instance -> Model Exchange counts
    engine: str = "python"       # the stepping loop that ran: "core" (compiled) or "python"
    loop_cpu_s: float = 0.0      # CPU [s] of the stepping thread (an isolated FMU's: not in it)


class Execution:
    """Runs a validated :class:`System`.

    Parameters
    ----------
    system : System
    manipulators : list
        Objects with ``target`` ("inst.var", an input) and ``value_at(k, t0, h)``;
        the system's events are added to them.
    event_kinds : dict
        Event type -> factory for the system's events (default: the generic
        kinds of :mod:`cosim.master.execution.manipulators`).
    observers : list
        Extra observers (:class:`cosim.master.execution.observers.Observer`); a recorder is
        always present.
    slave_factory : callable
        ``(info, name) -> slave``; default: in-process or out-of-process per the
        experiment's ``isolate`` (:func:`cosim.master.slaves.isolated.slave_factory`); tests pass
        a MockSlave factory.

    Attributes
    ----------
    recorded_columns : list
        Per recorded variable: (name, instance index, "out" or "in", slot, recorded as text).
    event_slots : list
        Per manipulator: the (instance index, input slot) it drives.
    linked_inputs : set
        The (instance index, input slot) that a connection writes (after :meth:`start`).
    event_last : list
        The value each manipulator last imposed, None before its first (after :meth:`start`):
        the stepping core and a session's snapshots carry it on.
    """

    def __init__(self, system: System, manipulators=(), observers=(), slave_factory=None,
                 event_kinds=None):
        self.system = system
        exp = system.spec.experiment
        self.t0, self.h, self.n = exp.start_s, exp.step_s, n_steps(exp)
        # the step that ends the run ends on the stop time bit for bit: t0 + (n - 1) h +
        # h_last == stop_s (exact: the two times lie within a factor 2, Sterbenz), where
        # t0 + n h may miss it by a rounding (0.0002 + 0.0001 > 0.0003), which a strict FMU
        # told the stop time refuses
        self.stop_s = exp.stop_s
        self._h_last = exp.stop_s - (self.t0 + (self.n - 1) * self.h) if self.n else self.h
        self.manipulators = list(manipulators) + [from_event(e, event_kinds)
                                                     for e in system.spec.events]
        self.algorithm = FixedStepAlgorithm(exp.algorithm)
        self.slave_factory = slave_factory or remote_factory(exp.isolate, exp.step_timeout_s,
                                                             exp.sandbox)
        self.extra_observers = list(observers)
        self._phase, self._lock, self._core = 0, threading.Lock(), None
        self._plan()

    def _plan(self) -> None:
        sysm, names = self.system, list(self.system.infos)
        outs = {n: [] for n in names}
        ins = {n: [] for n in names}

        def slot(table, inst, var):
            if var not in table[inst]:
                table[inst].append(var)
            return table[inst].index(var)
        links = []
        for c in sysm.spec.connections:
            si, sv = split_name(c.source, "source")
            ti, tv = split_name(c.target, "target")
            extrapolate = sysm.spec.experiment.extrapolate if c.extrapolate is None else c.extrapolate
            family = FAMILY[sysm.infos[ti].variables[tv].type]
            numeric = family in ("Real", "Integer")
            scale, offset = sysm.unit_links.get((c.source, c.target), (c.scale, c.offset))
            links.append(Link(names.index(si), slot(outs, si, sv), names.index(ti),
                              slot(ins, ti, tv), scale if numeric else None, offset,
                              extrapolate and family == "Real"))
        self.event_slots = []
        for m in self.manipulators:
            inst, var = split_name(m.target, "event target")
            if inst not in sysm.infos or var not in sysm.infos[inst].variables:
                raise ConfigError(f"event target {m.target!r} is not a variable of the system")
            v = sysm.infos[inst].variables[var]
            if v.causality != "input" and v.variability != "tunable":
                raise ConfigError(f"event target {m.target!r} is a {v.variability} {v.causality}; "
                                  "events can drive inputs and tunable parameters only")
            if FAMILY[v.type] == "Integer" and isinstance(m, SetValue) \
                    and not float(m.set_to).is_integer():
                raise ConfigError(f"event target {m.target!r} is an Integer; value {m.set_to} "
                                  "is not a whole number")
            if FAMILY[v.type] not in ("Real", "Integer"):
                raise ConfigError(f"event target {m.target!r} is a {v.type}; events set "
                                  "numbers (Real or Integer inputs)")
            self.event_slots.append((names.index(inst), slot(ins, inst, var)))
        cols = []
        for ref in sysm.recorded():
            inst, var = split_name(ref, "record")
            v = sysm.infos[inst].variables[var]
            table, kind = (outs, "out") if v.causality != "input" else (ins, "in")
            cols.append((ref, names.index(inst), kind, slot(table, inst, var),
                         v.type in TEXT or v.fmi_type in WIDE_INTEGERS))
        self._outs, self._ins, self._links, self.recorded_columns = outs, ins, links, cols
        self._order = [names.index(n) for n in sysm.gauss_seidel_order()]

    def _instantiate(self, instances: list) -> None:
        """Fill ``instances`` (the caller closes what was made if one fails)."""
        for name, info in self.system.infos.items():
            self._phase += 1
            slave = self.slave_factory(info, name)
            instances.append(Instance(name, info, slave, self._outs[name], self._ins[name]))

    def _initialize(self, instances) -> list:
        """FMI 2.0.2 §3.2.3/§4.2.4: start values, initialization mode with the connected
        inputs set from their sources in dependency order (passes until nothing changes),
        then exit; returns notices (an algebraic loop that does not settle)."""
        exp = self.system.spec.experiment
        for inst in instances:
            self._phase += 1
            info = inst.info
            # a Model Exchange FMU integrates nothing itself: it is told the stop time that
            # sets the master's own integrator (its maximum step), as fmpy does
            told = self.system.spec.tells_stop_time(inst.name) or \
                info.model_exchange
            inst.slave.setup(exp.start_s, exp.stop_s if told else None,
                             exp.tolerance if exp.tolerance is not None
                             else info.default_tolerance)
            _, starts = self.system.spec.components[inst.name]
            for var, value in starts.items():
                start_value_setter(inst.slave, info.variables[var], value)
            for j, var in enumerate(inst.in_names):   # unconnected inputs keep their start
                inst.in_values[j] = starts.get(var, typed_start(info.variables[var]))
            inst.slave.enter_initialization()
        notices = self._propagate(instances)
        for i in self._order:
            self._phase += 1
            instances[i].slave.exit_initialization()
        for i, inst in enumerate(instances):
            # an extrapolated connection carries a smooth signal: no jump for an integrator
            inst.slave.declare_smooth_inputs([inst.info.variables[inst.in_names[
                ln.dst_slot]].value_reference for ln in self._links
                if ln.dst == i and ln.extrapolate])
            inst.read_outputs(self.t0)
        return notices

    def _propagate(self, instances, max_passes: int = 10) -> list:
        for i in self._order:
            instances[i].read_outputs(self.t0)
        for _ in range(max_passes):
            before = [list(inst.in_values) for inst in instances]
            for i in self._order:
                self.algorithm.set_initial_inputs(i)
                instances[i].read_outputs(self.t0)
            if before == [inst.in_values for inst in instances]:
                return []
        return [f"initialization: connected inputs still change after {max_passes} passes "
                "(an algebraic loop through outputs that depend on inputs); the last values "
                "are used"]

    def start(self, instances: list) -> list:
        """Instantiate and initialize ``instances`` (the caller closes them): the notices."""
        new_run()                       # (the sandboxed workers of an earlier run are not ours)
        self._instantiate(instances)
        self.algorithm.setup(instances, self._links, self._order)
        notices = self._initialize(instances)
        self.event_last = [None] * len(self.manipulators)
        self.linked_inputs = {(ln.dst, ln.dst_slot) for ln in self._links}
        return notices

    def advance(self, k: int) -> None:
        """Step k: manipulators, then the algorithm from t0 + k h to t0 + (k + 1) h."""
        self.algorithm.step(k, self.t0 + k * self.h, self.step_size(k),
                            self._overrides(k) if self.manipulators else None)

    def step_size(self, k: int) -> float:
        """The size of step k: h, and for the last step what ends it on the stop time."""
        return self._h_last if k == self.n - 1 else self.h

    def run(self, watch_s: float | None = None) -> RunResult:
        """Run to the stop time; a model failure ends the run with status 'failed'.

        ``watch_s``: run under :mod:`cosim.master.execution.watchdog` (a thread of its own) so that an
        in-process FMU call that does not return within ``watch_s``, or a signal while one
        is stuck, ends the run with what was recorded (``result.reason`` says which call).
        """
        rec = TimeSeriesRecorder(self.recorded_columns, self.n,
                                 self.system.spec.experiment.decimation, self.t0, self.h,
                                 stop_s=self.stop_s)
        self.result = RunResult("ok", rec, notices=self.start_notices())
        self._phase, self._lock = 0, threading.Lock()
        if watch_s is None:
            return self._run_steps()
        from .watchdog import watch
        return watch(self, watch_s)

    def start_notices(self) -> list[str]:
        """What a run says before its first step (also ``--dry-run``): the system's notices
        (an event-driven input is not 'unconnected'), the events' inputs, events that never act."""
        driven = {m.target for m in self.manipulators}
        notices = [n for n in self.system.notices if n.split(" ", 1)[0] not in driven]
        notices += [f"{t} is driven by a scenario event" for t in sorted(driven)]
        # an event at or after the stop time never acts: nothing else would reveal it
        notices += [f"{m.target}: the event at {m.start_s:g} s lies after the stop time "
                    f"{self.stop_s:g} s: it never acts (the run has no excitation from it)"
                    for m in self.manipulators if m.start_s >= self.stop_s]
        return notices

    def core_in_use(self):
        """The compiled core stepping this run (:mod:`.core.loop`), or None."""
        return self._core

    def beat(self) -> tuple:
        """Changes whenever a step ends or an FMU passes a phase (for the watchdog)."""
        core = self._core
        return self._phase, self.result.steps_done, core.run_struct.k if core else 0

    def abandon(self) -> RunResult:
        """The result as recorded so far, the run left stuck in an FMU call: the observers are
        locked for good, so a call that returns late records nothing more."""
        self._lock.acquire(timeout=5.0)
        result = self.result
        if self._core is not None:          # the rows of the core's chunk so far
            result.recorder.add_rows(self._core.pending_rows())
        if result.status == "ok" and result.steps_done < self.n:
            result.steps_done = result.recorder.last_k
        return result

    def _run_steps(self) -> RunResult:
        result, rec = self.result, self.result.recorder
        observers = [rec] + self.extra_observers
        for ob in self.extra_observers:      # e.g. a CSV stream that formats what is spooled
            ob.attach_recorder(rec)
        instances: list = []
        lock = self._lock
        try:
            result.notices += self.start(instances) + self._deadline_notice(instances)
            with lock:
                for ob in observers:
                    ob.sample(0, instances)
            stepping_started()
            cpu0 = time.thread_time()
            core = self._core_loop(instances, observers, result)
            if core is not None:
                self._core_steps(core, instances, observers)
            else:
                self._python_steps(instances, observers)
            result.steps_done = self.n
            result.loop_cpu_s = count_loop_cpu(time.thread_time() - cpu0)
            result.notices += frozen_output_notices(self.system, self.recorded_columns, rec,
                                                    self.stop_s)
        except TerminationRequested as exc:
            result.status, result.reason = "terminated", str(exc)
            if exc.step_complete:            # the sample at the terminating step is valid
                result.steps_done += 1
                with lock:
                    for ob in observers:
                        ob.sample(result.steps_done, instances)
            # the sidecar's time is the CSV's last row; the FMU's own time is in the reason
            result.failed_at_s = self.t0 + result.steps_done * self.h
        except ModelError as exc:
            result.status, result.reason = "failed", str(exc)
            result.failed_at_s = self.t0 + result.steps_done * self.h
        except KeyboardInterrupt:
            # the interrupt may fall anywhere in a step: the last complete row decides
            result.steps_done = rec.last_k
            result.status, result.reason = "interrupted", "interrupted by the user"
            result.failed_at_s = self.t0 + result.steps_done * self.h
        finally:
            stepping_ended()
            self._close(instances, result)
            result.notices += sandbox_notices(result.status != "ok")
        return result

    def _python_steps(self, instances, observers) -> None:
        result, lock = self.result, self._lock
        step, t0, h, last = self.algorithm.step, self.t0, self.h, self.n - 1
        overrides = self._overrides if self.manipulators else (lambda k: None)
        for k in range(self.n):
            result.steps_done = k        # the steps completed before this one
            step(k, t0 + k * h, h if k != last else self._h_last, overrides(k))
            with lock:
                for ob in observers:
                    ob.sample(k + 1, instances)
            if stop_requested():         # a signal asked to stop: here, between steps
                raise KeyboardInterrupt

    def _core_loop(self, instances, observers, result):
        """The compiled core for this run, or None: the Python loop
        (:func:`cosim.master.execution.core.loop.step_loop` decides, with its notice)."""
        if not self.n:
            return None
        from .core.loop import step_loop
        core, notice = step_loop(self, instances, observers[1:])
        if notice is not None:
            result.notices.append(notice)
        if core is not None:
            self._core = core
            result.engine = "core"
        return core

    def _core_steps(self, core, instances, observers) -> None:
        from cosim.master.execution.core.loop import finish_step
        rec, rest, lock, result = observers[0], observers[1:], self._lock, self.result

        def rows(block):
            with lock:
                rec.add_rows(block)

        def chunk_done(k):
            result.steps_done = k
            with lock:
                for ob in rest:
                    ob.sample_chunk(k)
            return stop_requested()
        k = core.run(0, rows, chunk_done, rec.fill_step)
        result.steps_done = k
        if core.failure is not None:
            finish_step(self, instances, k, core.failure)

    def _deadline_notice(self, instances) -> list:
        from cosim.master.arena import post_mortem, supervised
        inner = [i.name for i in instances if not i.slave.deadline_enforced]
        if self.system.spec.experiment.step_timeout_s is None or not inner or \
                supervised():          # a supervised run's process ends with a hang
            return []
        crash = ("a crash is caught by the crash guard" if post_mortem() else
                 "a crash of such an FMU ends the master (the trace stays as "
                 "<out>.partial-<pid>.csv up to the last flush)")
        return [f"--step-timeout with FMUs in this process ({', '.join(inner)}): a call that "
                "does not return in time ends the run with its trace (exit 3), but the FMU can "
                f"be neither stopped nor freed, and {crash}; --isolate auto or always stop "
                "a hung FMU"]

    def _close(self, instances, result) -> None:
        for inst in instances:
            self._phase += 1
            if inst.info.model_exchange:
                try:
                    result.solver_stats[inst.name] = inst.slave.stats()
                except Exception as exc:      # statistics are a report, never a failure
                    result.solver_stats[inst.name] = {"unavailable": str(exc)}
            inst.slave.close()
            error = inst.slave.close_error
            if error and result.status == "ok":
                result.status, result.failed_at_s = "failed", self.t0 + result.steps_done * self.h
                result.reason = error + ("; every step had completed and is in the trace"
                                         if result.steps_done == self.n else "")
        self._phase += 1

    def _overrides(self, k: int) -> dict | None:
        """The values the manipulators impose on [t_k, t_k+1], or None. An input that no
        connection writes keeps its value between steps: only a change is passed on."""
        out = None
        last, linked, t0, h = self.event_last, self.linked_inputs, self.t0, self.h
        for j, (m, target) in enumerate(zip(self.manipulators, self.event_slots)):
            value = m.value_at(k, t0, h)
            if value is None or (value == last[j] and target not in linked):
                continue
            last[j] = value
            if out is None:
                out = {}
            out.setdefault(target[0], {})[target[1]] = value
        return out
