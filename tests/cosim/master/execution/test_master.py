"""Master tests without FMUs: timing, coupling delays, order, errors, validation, events."""
import math

import numpy as np
import pytest

from cosim.master.errors import ConfigError, SystemStructureError
from cosim.master.execution.execution import Execution
from cosim.master.execution.manipulators import Pulse, Ramp, SetValue, Sine, StepChange, from_event
from cosim.master.system.spec import Connection, Experiment, System, SystemSpec

from ...mock import MockSlave, counter_model, make_info, ramp_model, sink_model

SRC = make_info("src", outputs=("y",), no_feedthrough=("y",))
SINK = make_info("sink", inputs=("u",), outputs=("seen",))


def _run(exp, models, conns=(), infos=None, record=(), manipulators=(), status_at=None):
    infos = infos or {"src": SRC, "sink": SINK}
    spec = SystemSpec({n: (f"{n}.fmu", {}) for n in infos}, tuple(conns), exp, tuple(record))
    system = System(spec, infos=dict(infos))
    slaves = {}

    def factory(info, name):
        slaves[name] = MockSlave(info, name, models[name], (status_at or {}).get(name))
        return slaves[name]
    return Execution(system, manipulators, slave_factory=factory).run(), slaves


def test_time_is_integer_steps_and_10s_at_1ms_is_10000_steps():
    exp = Experiment(0.0, 10.0, 1e-3)
    res, slaves = _run(exp, {"src": counter_model, "sink": sink_model},
                       [Connection("src.y", "sink.u")])
    assert res.status == "ok" and res.steps_done == 10_000
    assert len(res.recorder.time_s) == 10_001
    t = np.array([c[0] for c in slaves["src"].calls])
    # times handed to doStep are t0 + k h exactly (no accumulated round-off)
    assert np.array_equal(t, np.arange(10_000) * 1e-3)
    assert res.recorder.time_s[-1] == 10.0


@pytest.mark.parametrize("algorithm, order, expected_lag", [
    ("jacobi", (), 0),                      # sink sees y(t_k) = k during step k
    ("gauss-seidel", ("src", "sink"), 1),   # sink stepped after src: sees y(t_k+1)
    ("gauss-seidel", ("sink", "src"), 0),   # sink first: sees y(t_k)
])
def test_coupling_delay_of_each_algorithm(algorithm, order, expected_lag):
    exp = Experiment(0.0, 0.05, 1e-3, algorithm, order=order)
    _, slaves = _run(exp, {"src": counter_model, "sink": sink_model}, [Connection("src.y", "sink.u")])
    seen = [c[2]["u"] for c in slaves["sink"].calls]
    assert seen[1:] == [k + expected_lag for k in range(1, 50)]


def test_default_order_steps_consumer_of_state_outputs_first():
    spec = SystemSpec({"src": ("s", {}), "sink": ("k", {})}, (Connection("src.y", "sink.u"),),
                      Experiment(0, 1, 0.1))
    system = System(spec, infos={"src": SRC, "sink": SINK})
    # y has no direct feedthrough, so the edge does not constrain: file order kept
    assert system.gauss_seidel_order() == ["src", "sink"]
    fb = make_info("src", inputs=("u",), outputs=("y",))   # with feedthrough
    spec2 = SystemSpec({"sink": ("k", {}), "src": ("s", {})}, (Connection("src.y", "sink.u"),),
                       Experiment(0, 1, 0.1))
    assert System(spec2, infos={"src": fb, "sink": SINK}).gauss_seidel_order() == ["src", "sink"]


def test_extrapolation_gives_midpoint_value_of_a_ramp():
    exp = Experiment(0.0, 0.01, 1e-3, "jacobi", extrapolate=True)
    _, slaves = _run(exp, {"src": ramp_model, "sink": sink_model}, [Connection("src.y", "sink.u")])
    seen = [c[2]["u"] for c in slaves["sink"].calls]
    t = np.arange(10) * 1e-3
    # first step has no history; afterwards the held value is y(t_k + h/2), exact for a ramp
    np.testing.assert_allclose(seen[1:], t[1:] + 0.5e-3, rtol=0, atol=1e-15)


def test_non_finite_output_names_instance_variable_and_time():
    def bad(t, h, inputs):
        return {"y": math.nan if t >= 0.0045 else 1.0}
    res, slaves = _run(Experiment(0, 0.01, 1e-3), {"src": bad, "sink": sink_model},
                       [Connection("src.y", "sink.u")])
    assert res.status == "failed"
    assert "src.y = nan at t = 0.006" in res.reason
    assert res.failed_at_s == pytest.approx(0.005)
    assert all(s.closed for s in slaves.values())
    assert len(res.recorder.time_s) == 6          # samples up to t = 5 ms are kept


def test_dostep_discard_or_error_stops_with_the_fmu_log():
    res, _ = _run(Experiment(0, 0.01, 1e-3), {"src": counter_model, "sink": sink_model},
                  [Connection("src.y", "sink.u")], status_at={"sink": {0.003: "discard"}})
    assert res.status == "failed" and "sink: fmi2DoStep(t = 0.003" in res.reason
    assert "mock failure" in res.reason


def test_validation_collects_all_problems():
    spec = SystemSpec({"src": ("s", {"nope": 1}), "sink": ("k", {})},
                      (Connection("src.yy", "sink.u"), Connection("sink.seen", "src.y"),
                       Connection("src.y", "sink.u"), Connection("src.y", "sink.u")),
                      Experiment(0.0, 1.0, 0.3))
    with pytest.raises(SystemStructureError) as exc:
        System(spec, infos={"src": SRC, "sink": SINK})
    msg = str(exc.value)
    for part in ("no variable 'yy' (did you mean y?)", "target is a output", "2 sources",
                 "not a multiple", "components.src.start", "nope"):
        assert part in msg, part


@pytest.mark.parametrize("exp, word", [(Experiment(0, 1, 0.0), "step_s"),
                                       (Experiment(1, 0.5, 0.1), "stop_s"),
                                       (Experiment(0, 1, 0.1, "newton"), "algorithm")])
def test_bad_experiment(exp, word):
    spec = SystemSpec({"src": ("s", {})}, (), exp)
    with pytest.raises(SystemStructureError, match=word):
        System(spec, infos={"src": SRC})


def test_unconnected_inputs_are_notices():
    spec = SystemSpec({"sink": ("k", {})}, (), Experiment(0, 1, 0.1))
    system = System(spec, infos={"sink": SINK})
    assert any("sink.u is not connected" in n for n in system.notices)


def test_pulse_window_is_exact_in_whole_steps():
    g = Pulse("sink.u", start_s=0.005, duration_s=0.002, value=1000.0)
    res, slaves = _run(Experiment(0, 0.01, 1e-3), {"src": counter_model, "sink": sink_model},
                       manipulators=[g])
    seen = [c[2]["u"] for c in slaves["sink"].calls]
    assert seen == [0.0] * 5 + [1000.0] * 2 + [0.0] * 3


def test_decimation_keeps_first_and_last():
    res, _ = _run(Experiment(0, 0.01, 1e-3, decimation=3), {"src": counter_model, "sink": sink_model},
                  [Connection("src.y", "sink.u")])
    np.testing.assert_allclose(res.recorder.time_s, [0, 0.003, 0.006, 0.009, 0.01], atol=1e-15)


def test_generic_manipulators_and_set_value():
    from cosim.master.system.spec import Event
    h = 1e-2
    step = StepChange("v.u", start_s=0.5, value=0.02)
    assert [step.value_at(k, 0.0, h) for k in (49, 50, 51)] == [0.0, 0.02, 0.02]
    sine = Sine("v.u", start_s=1.0, amplitude=0.01, frequency_hz=1.0, cycles=1)
    # value at the step midpoint: quarter period after the start gives the amplitude
    assert sine.value_at(int(1.245 / h), 0.0, h) == pytest.approx(0.01, rel=1e-3)
    assert sine.value_at(int(2.5 / h), 0.0, h) == 0.0 and sine.value_at(50, 0.0, h) == 0.0
    ramp = Ramp("v.u", start_s=1.0, duration_s=1.0, value=10.0)
    # midpoints 0.995 s (before), 1.495 s (half way: 4.95), 2.5 s (held at the end)
    assert [ramp.value_at(k, 0.0, h) for k in (99, 149, 250)] == pytest.approx([0.0, 4.95, 10.0],
                                                                                  abs=1e-12)
    sv = SetValue("j.u", time_s=0.3, set_to=5.0)
    assert sv.value_at(29, 0.0, h) is None and sv.value_at(30, 0.0, h) == 5.0
    assert isinstance(from_event(Event("step", {"target": "v.u", "start_s": 1, "value": 2})),
                      StepChange)
    with pytest.raises(ConfigError, match="event type 'gust'"):
        from_event(Event("gust", {}))          # a bus event: unknown to the general master
    with pytest.raises(ConfigError, match="sine"):
        from_event(Event("sine", {"nonsense": 1}))


def test_event_on_output_is_refused():
    spec = SystemSpec({"src": ("s", {}), "sink": ("k", {})}, (), Experiment(0, 0.01, 1e-3))
    system = System(spec, infos={"src": SRC, "sink": SINK})
    with pytest.raises(ConfigError, match="events can drive inputs"):
        Execution(system, [SetValue("src.y", 0.0, 1.0)], slave_factory=lambda i, n: None)


def test_json_outputs_are_strict_json_with_null_for_nan_and_inf():
    """Python writes NaN and Infinity, which JSON has no word for: browsers, jq and most
    languages refuse such a file (issue 33, item 12)."""
    import json

    import numpy as np

    from cosim.master import json_text
    text = json_text({"sigma": float("nan"), "v": [1.5, float("inf"), np.float64("-inf")],
                      "t": (1, 2), "p": __import__("pathlib").Path("/x")}, indent=1)
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"not JSON: {c}")) == \
        {"sigma": None, "v": [1.5, None, None], "t": [1, 2], "p": "/x"}
