"""MockSlave: in-process stand-ins for FMUs so that master tests need no FMU files."""
import math
from pathlib import Path

from cosim.master.model.info import ModelInfo, Variable


def make_info(name, inputs=(), outputs=(), parameters=(), no_feedthrough=()):
    """A ModelInfo with Real variables (value references in order)."""
    variables, vr = {}, 0
    for causality, names in (("input", inputs), ("output", outputs), ("parameter", parameters)):
        for n in names:
            variability = "fixed" if causality == "parameter" else "continuous"
            variables[n] = Variable(n, vr, "Real", causality, variability, 0.0, "", "",
                                    n in no_feedthrough)
            vr += 1
    return ModelInfo(Path(f"{name}.fmu"), name, name, "guid", "mock", True, variables, "0" * 64)


class MockSlave:
    """Calls ``model(t, h, inputs dict) -> outputs dict`` in doStep; records what it saw.

    A :class:`cosim.master.slaves.contract.Slave` (test_slave_contract checks it): the
    members the master does not exercise through a mock are plain and honest (no state,
    no native functions, nothing in progress).
    """

    deadline_enforced = False

    def __init__(self, info, name, model, status_at=None):
        self.info, self.name, self.model = info, name, model
        self.values = {v.value_reference: 0.0 for v in info.variables.values()}
        self.names = {v.value_reference: v.name for v in info.variables.values()}
        self.calls, self.log, self.closed = [], [], False
        self.status_at = status_at or {}
        self.health, self.close_error = "ok", None

    def setup(self, start_time, stop_time=None, tolerance=None):
        self.t0, self.tolerance = start_time, tolerance

    def enter_initialization(self):
        pass

    def exit_initialization(self):
        pass

    def set_real(self, refs, values):
        for r, v in zip(refs, values):
            self.values[r] = v

    def get_real(self, refs):
        return [self.values[r] for r in refs]

    set_integer = set_boolean = set_string = set_binary = set_real
    get_integer = get_boolean = get_string = get_binary = get_real

    def real_reader(self, refs):
        refs = list(refs)
        return lambda: self.get_real(refs)

    def real_writer(self, refs):
        refs = list(refs)
        return lambda values: self.set_real(refs, values)

    def stepper(self):
        return self.do_step

    def do_step(self, t, h):
        inputs = {self.names[r]: v for r, v in self.values.items()
                  if self.info.variables[self.names[r]].causality == "input"}
        self.calls.append((t, h, dict(inputs)))
        for when, status in self.status_at.items():
            if t >= when - 1e-12:
                self.log.append(f"[{status}] mock failure at {t}")
                return status
        outs = self.model(t, h, inputs)
        for n, v in outs.items():
            self.values[self.info.variables[n].value_reference] = v
        return "ok"

    def step_status(self, status, t, h):
        return {2: "discard"}.get(status, "error")

    def last_successful_time(self):
        return None

    def get_state(self):
        return dict(self.values)

    def set_state(self, state):
        self.values = dict(state)

    def free_state(self, state):
        pass

    def log_tail(self, n=3):
        return " | ".join(self.log[-n:])

    def call_in_progress(self):
        return None

    def note_status(self, status):
        pass

    def call_error(self, what, reason):
        from cosim.master import ModelError
        return ModelError(f"{self.name}: {what} failed: {reason}")

    def stats(self):
        return {}

    def native_functions(self):
        return None

    def declare_smooth_inputs(self, refs):
        pass

    def close(self):
        self.closed = True


def counter_model(t, h, inputs):
    """Output y = number of completed steps (so y(t_k) = k)."""
    return {"y": round((t + h) / h)}


def ramp_model(t, h, inputs):
    return {"y": t + h}


def sink_model(t, h, inputs):
    return {"seen": inputs.get("u", math.nan)}
