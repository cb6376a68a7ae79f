"""The stepped session: driven inputs, save/restore of the whole co-simulation (FMI 2.0.2 §2.1.8)."""
import pytest

from cosim.bus.interface import VEHICLE_GUST_INPUT, VEHICLE_THETA
from cosim.bus.system import RunOptions, default_system
from cosim.master.errors import ConfigError, UnsupportedFmuError
from cosim.master.execution.session import Session
from cosim.master.system.spec import System

from ...util import KV_MAP


def _session(fmu_dir, joint="joint_B.fmu", **changes):
    path = joint if not isinstance(joint, str) else fmu_dir / joint
    opts = RunOptions(joint_fmu=str(path), vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                      speed_mps=50 / 3.6, gust_n=0.0, **changes)
    spec, _ = default_system(opts)
    return Session(System(spec), driven=(VEHICLE_GUST_INPUT,))


def _follow(s, theta, n):
    out = []
    for _ in range(n):
        s.advance(1)
        out.append(theta())
    return out


def test_restore_replays_the_same_trajectory_bit_for_bit(fmu_dir):
    with _session(fmu_dir) as s:
        theta = s.reader(VEHICLE_THETA)
        s.advance(200)
        snap = s.save()
        s.set(VEHICLE_GUST_INPUT, 5000.0)
        first = _follow(s, theta, 150)
        s.set(VEHICLE_GUST_INPUT, 0.0)
        first += _follow(s, theta, 1500)
        assert max(abs(x) for x in first) > 1e-4            # the kick moved the bus
        s.restore(snap)
        assert s.k == 200 and s.time_s == pytest.approx(0.2, abs=1e-15)
        s.set(VEHICLE_GUST_INPUT, 5000.0)
        again = _follow(s, theta, 150)
        s.set(VEHICLE_GUST_INPUT, 0.0)
        again += _follow(s, theta, 1500)
    assert again == first                                     # exact: the same arithmetic


def test_a_session_steps_like_a_recorded_run(fmu_dir):
    """The same Execution: θ(t) after a gust equals `run_bus`'s at every sample."""
    from cosim.bus.run import run_bus
    opts = RunOptions(joint_fmu=str(fmu_dir / "joint_B.fmu"),
                      vehicle_fmu=str(fmu_dir / "vehicle.fmu"), speed_mps=50 / 3.6,
                      stop_s=3.0, gust_at_s=1.0, gust_n=2000.0, gust_duration_s=0.2)
    ref = run_bus(opts).result.recorder.as_dict()[VEHICLE_THETA]
    with _session(fmu_dir) as s:
        theta = s.reader(VEHICLE_THETA)
        got = [theta()] + _follow(s, theta, 1000)
        s.set(VEHICLE_GUST_INPUT, 2000.0)
        got += _follow(s, theta, 200)
        s.set(VEHICLE_GUST_INPUT, 0.0)
        got += _follow(s, theta, 1800)
    assert got == list(ref)


def test_fmus_without_state_get_set_are_named_and_names_are_checked(fmu_dir, kv_fmu):
    with _session(fmu_dir, joint=kv_fmu, joint_map=KV_MAP) as s:
        assert not s.can_save
        with pytest.raises(UnsupportedFmuError, match="kv_joint.fmu: does not declare "
                                                     "canGetAndSetFMUstate"):
            s.save()
        with pytest.raises(ConfigError, match="not a driven input"):
            s.set("vehicle.steer_rad", 0.1)
        with pytest.raises(ConfigError, match="not an output the session reads"):
            s.reader("vehicle.gust_force_n")            # an input
