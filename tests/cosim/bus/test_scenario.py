"""Bus events: the gust of eq. 15 and the steering events, built on the master's manipulators."""
import pytest

from cosim.bus.scenario import BUS_EVENTS, gust, gust_from_params, lane_change, steer_sine, \
    steer_step, verdict_start_s
from cosim.master.errors import ConfigError
from cosim.master.execution.manipulators import Pulse, Sine, StepChange, from_event
from cosim.master.system.spec import Event


def test_gust_targets_the_vehicle_and_follows_eq15():
    g = gust(start_s=0.005, duration_s=0.002, force_n=1000.0)
    assert isinstance(g, Pulse) and g.target == "vehicle.gust_force_n"
    h = 1e-3
    assert [g.value_at(k, 0.0, h) for k in range(4, 8)] == [0.0, 1000.0, 1000.0, 0.0]
    aero = gust_from_params({"c_a": 2.0, "area_m2": 20.0, "wind_speed_mps": 6.386})
    # F = 1/2 rho C_A A v^2 with rho = 1.225 kg/m^3 (eq. 15); exact arithmetic, rel 1e-12
    assert aero.value == pytest.approx(0.5 * 1.225 * 2 * 20 * 6.386 ** 2, rel=1e-12)
    with pytest.raises(ConfigError, match="force_n or all of"):
        gust_from_params({"c_a": 2.0})


def test_steering_events():
    h = 1e-2
    step = steer_step(start_s=0.5, amplitude_rad=0.02)
    assert isinstance(step, StepChange) and step.target == "vehicle.steer_rad"
    assert [step.value_at(k, 0.0, h) for k in (49, 50, 51)] == [0.0, 0.02, 0.02]
    sine = steer_sine(start_s=1.0, amplitude_rad=0.01, frequency_hz=1.0)
    assert isinstance(sine, Sine) and sine.amplitude == 0.01
    lc = lane_change(amplitude_rad=0.02, duration_s=4.0)
    assert lc.frequency_hz == 0.25 and lc.cycles == 1.0


def test_bus_event_kinds_extend_the_generic_ones():
    assert isinstance(from_event(Event("steer_step", {"amplitude_rad": 0.1}), BUS_EVENTS),
                      StepChange)
    assert isinstance(from_event(Event("gust", {"force_n": 5.0}), BUS_EVENTS), Pulse)
    assert isinstance(from_event(Event("set", {"target": "a.b", "time_s": 0, "value": 1}),
                                 BUS_EVENTS).set_to, float)
    with pytest.raises(ConfigError, match="event type 'earthquake'"):
        from_event(Event("earthquake", {}), BUS_EVENTS)
    assert verdict_start_s(5.0) == 8.0


def test_an_event_key_typo_is_named_with_the_keys_of_its_type():
    """No Python signature: the key, the close match and the type's keys (issue 33, item 12)."""
    from cosim.master.errors import ConfigError
    with pytest.raises(ConfigError, match=r"event gust: unknown key 'duraton_s' \(did you "
                                          r"mean 'duration_s'\?\); its keys: start_s, "):
        from_event(Event("gust", {"duraton_s": 0.2}), BUS_EVENTS)
    with pytest.raises(ConfigError, match=r"event pulse: missing key 'target'.*"
                                          r"missing key 'value'"):
        from_event(Event("pulse", {"start_s": 1.0, "duration_s": 0.1}), BUS_EVENTS)
    with pytest.raises(ConfigError, match=r"event type 'gusst' \(did you mean 'gust'\?\)"):
        from_event(Event("gusst", {}), BUS_EVENTS)
    with pytest.raises(ConfigError, match=r"event without type: give type ="):
        from_event(Event("", {"force_n": 1.0}), BUS_EVENTS)
