"""A run is described once: `buscosim run` and `cosim.run_bus` bind the joint, load the
System and make the Execution once each (issue 42: they were made three, two and two times).

Counted by wrapping the constructors in this process: the run goes in-process
(``--isolate never``, our own FMUs) so that every construction is seen here.
"""
import pytest

from tests.cosim.util import cli_here


@pytest.fixture
def counts(monkeypatch):
    import cosim.bus.system as bus_system
    from cosim.master import Execution, System
    seen = {"bind_joint": 0, "System": 0, "Execution": 0}
    bind = bus_system.bind_joint

    def counted_bind(*a, **k):
        seen["bind_joint"] += 1
        return bind(*a, **k)
    monkeypatch.setattr(bus_system, "bind_joint", counted_bind)
    for cls in (System, Execution):
        init = cls.__init__

        def counted_init(self, *a, _init=init, _name=cls.__name__, **k):
            seen[_name] += 1
            _init(self, *a, **k)
        monkeypatch.setattr(cls, "__init__", counted_init)
    return seen


def test_buscosim_run_builds_its_run_once(fmu_dir, tmp_path, counts, capsys):
    r = cli_here(capsys, "run", "--joint", fmu_dir / "joint_A.fmu", "--vehicle",
                 fmu_dir / "vehicle.fmu", "--stop-time", "2", "--isolate", "never", "--out",
                 tmp_path / "t.csv")
    assert r.returncode == 0, r.stderr
    assert counts == {"bind_joint": 1, "System": 1, "Execution": 1}


def test_the_api_builds_its_run_once(fmu_dir, tmp_path, counts):
    import cosim
    outcome = cosim.run_bus(joint_fmu=str(fmu_dir / "joint_A.fmu"),
                            vehicle_fmu=str(fmu_dir / "vehicle.fmu"), stop_s=2.0,
                            csv_path=tmp_path / "a.csv")
    assert outcome.status == "ok"
    assert counts == {"bind_joint": 1, "System": 1, "Execution": 1}


def test_a_chosen_step_is_a_run_of_its_own_plan(fmu_dir, tmp_path, counts, capsys):
    """--step auto runs trial runs first: each is a plan of its own, the chosen run too."""
    r = cli_here(capsys, "run", "--joint", fmu_dir / "joint_A.fmu", "--vehicle",
                 fmu_dir / "vehicle.fmu", "--stop-time", "20", "--isolate", "never",
                 "--step", "auto", "--out", tmp_path / "t.csv")
    assert r.returncode == 0, r.stderr
    assert counts["bind_joint"] == counts["System"] == counts["Execution"] >= 2
