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


def test_a_system_files_run_builds_its_run_once(fmu_dir, tmp_path, counts, capsys):
    """`buscosim run --system`: one System, one Execution (it was validated on one and run
    on another); a bus system's verdict is judged as the default bus run's (joint A, empty,
    40 km/h is stable: docs/paper-claims)."""
    import json

    from tests.cosim.util import bus_system_toml
    (tmp_path / "bus.toml").write_text(bus_system_toml(
        fmu_dir / "vehicle.fmu", fmu_dir / "joint_A.fmu", 20.0, 1.0, 30000.0))
    r = cli_here(capsys, "run", "--system", tmp_path / "bus.toml", "--isolate", "never",
                 "--out", tmp_path / "s.csv")
    assert r.returncode == 0, r.stderr
    assert counts == {"bind_joint": 0, "System": 1, "Execution": 1}
    verdict = json.loads((tmp_path / "s.json").read_text())["verdict"]
    assert verdict["word"] == "stable" and f"verdict: {verdict['sentence']}" in r.stdout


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


def test_a_checked_run_writes_its_sidecar_once_and_complete(fmu_dir, tmp_path, monkeypatch,
                                                          capsys):
    """--step-check: the run at h/2 is made before the pair is written, and the sidecar is
    written once with the check in it (it was written, read back and written again)."""
    import json
    import os
    side = tmp_path / "t.json"
    replaced = []
    real = os.replace

    def counted(src, dst, *a, **k):
        replaced.append(os.fspath(dst))
        return real(src, dst, *a, **k)
    monkeypatch.setattr(os, "replace", counted)
    r = cli_here(capsys, "run", "--joint", fmu_dir / "joint_A.fmu", "--vehicle",
                 fmu_dir / "vehicle.fmu", "--stop-time", "16", "--isolate", "never",
                 "--step-check", "--out", tmp_path / "t.csv")
    assert r.returncode == 0, r.stderr
    assert replaced.count(os.fspath(side)) == 1
    check = json.loads(side.read_text())["step_check"]
    assert check["step_s"] == 1e-3 and "growth_rate_per_s" in check["changes"]
    assert "step check: step fine" in r.stdout


def _sidecar_without_the_command(path):
    """The sidecar without what differs between any two runs of one case: the caller's
    words, the second it ended, the names of the process's own temporary folders."""
    import json
    import re
    text = re.sub(r"buscosim_fmu_\d+_\w+", "buscosim_fmu_PID", path.read_text())
    side = json.loads(text)
    for key in ("command", "created_utc"):
        side.pop(key)
    return side


@pytest.mark.parametrize("joint", ["ours", "supplier"])
def test_the_cli_and_the_api_write_the_same_run(fmu_dir, tmp_path, joint):
    """The same case by `buscosim run` and `cosim.run_bus` (with the step check): the CSVs
    byte-equal, the sidecars equal but for the command line and the time; a supplier's joint
    (a C FMU we did not build) goes to the supervised process in both."""
    import cosim
    from tests.cosim.util import KV_MAP, build_c_fmu, cli
    if joint == "ours":
        fmu, joint_map, params = fmu_dir / "joint_A.fmu", "", ()
    else:
        fmu, joint_map, params = build_c_fmu(tmp_path, "kv_joint"), KV_MAP, ("joint.c=5e3",
                                                                            "joint.k=2e4")
    r = cli("run", "--joint", fmu, "--joint-map", joint_map, "--vehicle",
            fmu_dir / "vehicle.fmu", "--stop-time", "12", "--step-check", "--out",
            tmp_path / "cli.csv", "--quiet", *[a for p in params for a in ("--param", p)])
    assert r.returncode == 0, r.stderr
    outcome = cosim.run_bus(joint_fmu=str(fmu), joint_map=joint_map, params=params,
                            vehicle_fmu=str(fmu_dir / "vehicle.fmu"), stop_s=12.0,
                            step_check=True, csv_path=tmp_path / "api.csv")
    assert outcome.status == "ok" and outcome.step_check is not None
    assert (tmp_path / "cli.csv").read_bytes() == (tmp_path / "api.csv").read_bytes()
    assert _sidecar_without_the_command(tmp_path / "cli.json") == \
        _sidecar_without_the_command(tmp_path / "api.json")


def test_a_notebooks_summary_shows_the_runs_plot(fmu_dir, tmp_path):
    """`_repr_html_`: the verdict, σ and the plot written with the run (the same PNG bytes)."""
    import base64
    import re

    import cosim
    out = cosim.run_bus(joint_fmu=str(fmu_dir / "joint_A.fmu"),
                        vehicle_fmu=str(fmu_dir / "vehicle.fmu"), stop_s=20.0,
                        csv_path=tmp_path / "a.csv", plot_path=tmp_path / "a.png")
    summary = out._repr_html_()
    png = re.search(r"data:image/png;base64,([A-Za-z0-9+/=]+)", summary)
    assert out.word in summary and "σ [1/s]" in summary
    assert png and base64.b64decode(png.group(1)) == (tmp_path / "a.png").read_bytes()
