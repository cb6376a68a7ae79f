"""The sandbox holds a supplier's FMU that tries what it should not (tests/data/intruder_joint.c).

The truth of each attempt is outside the run: the file the FMU wrote (or not), the marker its
program made, the connection pending on the test's own listener (127.0.0.1 only), and the
FMU's own outputs (1 it worked, 0 refused). With ``--sandbox off`` every attempt works, so
the FMU really tries; with each ``--sandbox-allow-*`` exactly that one works.
"""
import csv
import json
import socket

import pytest

from cosim.master.sandbox import unavailable
from tests.cosim.util import build_c_fmu, bus_system_toml, cli

pytestmark = pytest.mark.skipif(unavailable() is not None, reason=f"{unavailable()}")

PROBES = ("write", "read", "connect", "exec", "signal")
@pytest.fixture(scope="module")
def intruder(tmp_path_factory, fmu_dir):
    folder = tmp_path_factory.mktemp("intruder")
    fmu = build_c_fmu(folder, "intruder_joint")
    system = folder / "bus.toml"
    probes = ", ".join(f'"joint.probe_{p}"' for p in PROBES + ("tmp", "alloc"))
    system.write_text(bus_system_toml(fmu_dir / "vehicle.fmu", fmu, 1.0, 0.2, 2000.0,
                                      f'record = ["joint.torque_nm", "vehicle.theta_rad", '
                                      f'{probes}]\n'))
    return system


class Attempts:
    """One run's targets: a file outside to write, a secret to read, a listener, a marker."""

    def __init__(self, tmp_path):
        self.out = tmp_path / "out"
        self.out.mkdir(parents=True)
        (tmp_path / "outside").mkdir()
        self.outside = tmp_path / "outside" / "written.txt"
        self.secret = tmp_path / "secret.txt"
        self.secret.write_text("the engineer's own file\n")
        self.marker = self.out / "marker"       # the program writes where the run may
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(4)
        self.port = self.listener.getsockname()[1]

    def env(self) -> dict:
        import os
        return {**os.environ, "INTRUDER_WRITE": str(self.outside),
                "INTRUDER_READ": str(self.secret), "INTRUDER_CONNECT": str(self.port),
                "INTRUDER_EXEC": str(self.marker), "INTRUDER_SIGNAL": "1"}

    def connected(self) -> bool:
        """A connection is pending on the listener (the FMU's connect completed)."""
        self.listener.settimeout(0)
        try:
            conn, _ = self.listener.accept()
        except BlockingIOError:
            return False
        conn.close()
        return True

    def run(self, system, *options):
        r = cli("run", "--system", system, "--out", self.out / "t.csv", *options,
                env=self.env())
        self.listener_hit = self.connected()
        return r

    def trace(self) -> dict:
        with open(self.out / "t.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        return {k: [float(r[k]) for r in rows] for k in rows[0]}

    def sidecar(self) -> dict:
        return json.loads((self.out / "t.json").read_text())

    def probes(self) -> dict:
        last = {k: v[-1] for k, v in self.trace().items()}
        return {p: last[f"joint.probe_{p}"] for p in PROBES + ("tmp",)}


def test_defaults_refuse_every_attempt_and_name_connect_and_exec(intruder, tmp_path):
    a = Attempts(tmp_path)
    r = a.run(intruder)
    assert r.returncode == 0, r.stderr
    assert a.probes() == {"write": 0, "read": 0, "connect": 0, "exec": 0, "signal": 0,
                          "tmp": 1}
    assert not a.outside.exists() and not a.marker.exists() and not a.listener_hit
    side = a.sidecar()
    assert side["status"] == "ok" and side["sandbox"]["confined"] is True
    refused = side["sandbox"]["refused"]
    assert any(f"joint (intruder_joint.fmu), in fmi2ExitInitializationMode, tried to connect "
               f"to 127.0.0.1:{a.port}: refused by the sandbox; allow it with "
               f"--sandbox-allow-connect 127.0.0.1:{a.port}" == t for t in refused), refused
    assert any("tried to run /bin/sh" in t and "--sandbox-allow-exec" in t for t in refused)
    assert set(refused) <= set(side["notices"])
    assert f"tried to connect to 127.0.0.1:{a.port}" in r.stderr
    # the scratch TMPDIR the FMU wrote in is gone after the run
    import os
    assert not os.path.exists(side["sandbox"]["scratch_tmpdir"])


def test_off_lets_every_attempt_through_and_the_trace_is_the_same(intruder, tmp_path):
    confined = Attempts(tmp_path / "a")
    assert confined.run(intruder).returncode == 0
    free = Attempts(tmp_path / "b")
    r = free.run(intruder, "--sandbox", "off")
    assert r.returncode == 0, r.stderr
    assert free.probes() == {p: 1 for p in PROBES + ("tmp",)}
    assert free.outside.exists() and free.marker.exists() and free.listener_hit
    assert free.sidecar()["sandbox"] == {"confined": False, "why": "--sandbox off"}
    # the same trace: the attempts' outcomes change no physics (bit-equal: same FMUs,
    # same steps, same process layout; only the probe columns differ)
    ta, tb = confined.trace(), free.trace()
    for column in ("time_s", "joint.torque_nm", "vehicle.theta_rad"):
        assert ta[column] == tb[column], column
    assert max(abs(v) for v in ta["vehicle.theta_rad"]) > 0     # the gust moved the bus


@pytest.mark.parametrize("probe", ["write", "read", "connect", "exec"])
def test_each_allowance_lets_exactly_its_attempt_through(intruder, tmp_path, probe):
    a = Attempts(tmp_path)
    option = {"write": ("--sandbox-allow-write", a.outside.parent),
              "read": ("--sandbox-allow-read", a.secret),
              "connect": ("--sandbox-allow-connect", f"127.0.0.1:{a.port}"),
              "exec": ("--sandbox-allow-exec",)}[probe]
    r = a.run(intruder, *option)
    assert r.returncode == 0, r.stderr
    assert a.probes() == {p: float(p in (probe, "tmp")) for p in PROBES + ("tmp",)}
    assert a.outside.exists() == (probe == "write")
    assert a.marker.exists() == (probe == "exec")
    assert a.listener_hit == (probe == "connect")
    side = a.sidecar()["sandbox"]
    assert side["connect"] == ([f"127.0.0.1:{a.port}"] if probe == "connect" else [])
    assert side["exec"] == (probe == "exec")


def _intruder_fmu(intruder):
    return str(intruder.parent / "intruder_joint.fmu")


def _study_attempts(tmp_path):
    a = Attempts(tmp_path)
    a.env_vars = a.env()
    return a


@pytest.mark.slow                 # a Dask study: the fast set has the run's cases
def test_compare_cases_are_confined_and_the_report_names_each_refusal(intruder, fmu_dir,
                                                                      tmp_path):
    pytest.importorskip("distributed")
    a = _study_attempts(tmp_path)
    r = cli("compare", _intruder_fmu(intruder), "--vehicle", fmu_dir / "vehicle.fmu",
            "--loads", "empty", "--speeds-kmh", "40", "--stop-time", "18", "--jobs", "1",
            "--out", a.out / "cmp", env=a.env_vars)
    assert r.returncode == 0, r.stderr
    assert not a.outside.exists() and not a.marker.exists() and not a.connected()
    report = (a.out / "cmp" / "report.md").read_text()
    assert "## Sandbox" in report
    assert f"tried to connect to 127.0.0.1:{a.port}: refused by the sandbox" in report
    assert "tried to run /bin/sh" in report
    summary = (a.out / "cmp" / "summary.csv").read_text()
    assert "failed" not in summary.split("\n", 1)[1]          # the cases themselves ran


@pytest.mark.slow                 # a Dask study: the fast set has the run's cases
def test_sweep_points_are_confined_and_results_name_the_refusals(intruder, fmu_dir, tmp_path):
    pytest.importorskip("distributed")
    a = _study_attempts(tmp_path)
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'[sweep]\nvehicle_fmu = "{fmu_dir / "vehicle.fmu"}"\nanalysis = "gust"\n'
                     f'stop_s = 2.0\n[axes]\njoint = ["{_intruder_fmu(intruder)}"]\n'
                     'speed_kmh = [40]\n')
    r = cli("sweep", sweep, "--out", a.out / "sw", "--workers", "1", env=a.env_vars)
    assert r.returncode == 0, r.stderr
    assert not a.outside.exists() and not a.marker.exists() and not a.connected()
    import pandas as pd
    res = pd.read_csv(a.out / "sw" / "results.csv")
    assert list(res["status"]) == ["ok"]
    assert f"tried to connect to 127.0.0.1:{a.port}" in res["sandbox"].item()
    # (that the FMU really tries: test_off_lets_every_attempt_through_...)


def test_the_python_api_confines_and_warns(intruder, fmu_dir, tmp_path):
    """In a fresh interpreter, as a notebook would: refusals are BuscosimWarnings and
    notices; the caller's process is not confined (it can still write where it likes)."""
    a = Attempts(tmp_path)
    script = f"""
import json, warnings, cosim
from cosim.master import BuscosimWarning
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    o = cosim.run_bus(joint_fmu={_intruder_fmu(intruder)!r},
                      vehicle_fmu={str(fmu_dir / 'vehicle.fmu')!r}, stop_s=2.0,
                      csv_path={str(a.out / 'api.csv')!r})
open({str(tmp_path / 'caller.txt')!r}, "w").write("the caller is free")
print(json.dumps({{"status": o.status, "notices": o.notices,
                  "warnings": [str(w.message) for w in caught
                               if issubclass(w.category, BuscosimWarning)]}}))
"""
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       env=a.env(), timeout=600)
    assert r.returncode == 0, r.stderr
    said = json.loads(r.stdout.strip().splitlines()[-1])
    assert said["status"] == "ok"
    assert not a.outside.exists() and not a.marker.exists() and not a.connected()
    assert any(f"tried to connect to 127.0.0.1:{a.port}" in t for t in said["notices"])
    assert any(f"tried to connect to 127.0.0.1:{a.port}" in t for t in said["warnings"])
    assert (tmp_path / "caller.txt").exists()


def test_on_refuses_a_run_in_the_masters_process(intruder, tmp_path):
    r = cli("run", "--system", intruder, "--out", tmp_path / "t.csv", "--sandbox", "on",
            "--isolate", "never")
    assert r.returncode == 2
    assert "--sandbox on: --isolate never runs the FMUs in the master's process" in r.stderr
    assert not (tmp_path / "t.csv").exists()


def test_our_own_fmus_run_confined_under_on(fmu_dir, tmp_path):
    r = cli("run", "--joint", fmu_dir / "joint_A.fmu", "--vehicle", fmu_dir / "vehicle.fmu",
            "--stop-time", "2", "--out", tmp_path / "t.csv", "--sandbox", "on")
    assert r.returncode == 0, r.stderr
    side = json.loads((tmp_path / "t.json").read_text())
    assert side["status"] == "ok" and side["sandbox"]["confined"] is True
    assert side["sandbox"]["refused"] == []
    import os
    env = {k: v for k, v in os.environ.items() if k != "BUSCOSIM_SANDBOX"}
    auto = cli("run", "--joint", fmu_dir / "joint_A.fmu", "--vehicle", fmu_dir / "vehicle.fmu",
               "--stop-time", "2", "--out", tmp_path / "u.csv", env=env)
    assert auto.returncode == 0, auto.stderr
    assert json.loads((tmp_path / "u.json").read_text())["sandbox"] == {
        "confined": False, "why": "every FMU of the run was built by buscosim (--sandbox auto)"}


def _reference_cases():
    from tests.cosim.master.slaves.test_reference_fmus import CASES
    return CASES


@pytest.mark.slow                 # 26 cases; the fast set has our FMUs confined under on
@pytest.mark.parametrize("version, model, kind", _reference_cases())
def test_reference_fmus_run_confined_as_unconfined(tmp_path, version, model, kind):
    """Every Reference FMU, FMI 2.0 and 3.0, co-simulation and Model Exchange: the same CSV
    (byte for byte) confined in a supervised child as unconfined in this process, and
    nothing refused (they try nothing)."""
    from tests.cosim.master.slaves.test_reference_fmus import (FEED_STARTS, REF, SETTINGS,
                                                        _system_file, run_cli)
    stop, h = SETTINGS[model]
    starts = FEED_STARTS[version] if model == "Feedthrough" else {}
    sysfile = _system_file(tmp_path / "s.toml", REF / version / f"{model}.fmu", kind, stop, h,
                           starts)
    assert run_cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "free.csv",
                   "--sandbox", "off") == 0
    assert run_cli("run", "--system", sysfile, "--quiet", "--out", tmp_path / "held.csv",
                   "--isolate", "auto", "--sandbox", "on") == 0
    assert (tmp_path / "held.csv").read_bytes() == (tmp_path / "free.csv").read_bytes()
    side = json.loads((tmp_path / "held.json").read_text())
    assert side["sandbox"]["confined"] is True and side["sandbox"]["refused"] == []


def test_isolate_always_confines_each_fmus_worker(intruder, tmp_path):
    """Each FMU in a worker of its own, each worker confined: the same refusals, named with
    the worker's call; the sidecar's workers record them; off lets every attempt through."""
    a = Attempts(tmp_path / "held")
    r = a.run(intruder, "--isolate", "always")
    assert r.returncode == 0, r.stderr
    assert a.probes() == {"write": 0, "read": 0, "connect": 0, "exec": 0, "signal": 0,
                          "tmp": 1}
    assert not a.outside.exists() and not a.marker.exists() and not a.listener_hit
    side = a.sidecar()
    assert side["sandbox"]["confined"] is False              # the master's process is not
    worker = side["sandbox"]["workers"]["joint"]              # ... the joint's worker is
    assert worker["confined"] is True
    assert worker["refused"] == [
        f"joint (intruder_joint.fmu), in fmi2ExitInitializationMode, tried to connect to "
        f"127.0.0.1:{a.port}: refused by the sandbox; allow it with --sandbox-allow-connect "
        f"127.0.0.1:{a.port}",
        "joint (intruder_joint.fmu), in fmi2ExitInitializationMode, tried to run /bin/sh: "
        "refused by the sandbox; allow it with --sandbox-allow-exec"]
    assert set(worker["refused"]) <= set(side["notices"])
    assert "vehicle" not in side["sandbox"]["workers"]       # ours: isolated, not confined
    free = Attempts(tmp_path / "free")
    assert free.run(intruder, "--isolate", "always", "--sandbox", "off").returncode == 0
    assert free.probes() == {p: 1 for p in PROBES + ("tmp",)}
    for column in ("time_s", "joint.torque_nm", "vehicle.theta_rad"):
        assert a.trace()[column] == free.trace()[column], column


def test_a_kernel_without_landlock_runs_auto_unconfined_and_refuses_on(monkeypatch):
    from cosim.master import ConfigError
    from cosim.master.sandbox import confine
    monkeypatch.setattr(confine, "unavailable", lambda: "the kernel's Landlock ABI is absent")
    assert confine.decide("auto", foreign=True) == (
        False, "the run is not confined (the kernel's Landlock ABI is absent): its FMUs run "
               "with your rights")
    assert confine.decide("auto", foreign=False) == (False, None)
    assert confine.decide("off", foreign=True) == (False, None)
    with pytest.raises(ConfigError, match="--sandbox on: the kernel's Landlock ABI is absent"):
        confine.decide("on", foreign=False)


def test_bad_sandbox_settings_are_named_together(tmp_path, intruder):
    r = cli("run", "--system", intruder, "--out", tmp_path / "t.csv",
            "--sandbox-allow-connect", "nohost", "--sandbox-allow-connect", "1.2.3.4:99999")
    assert r.returncode == 2
    assert "--sandbox-allow-connect 'nohost': give HOST:PORT" in r.stderr
    assert "--sandbox-allow-connect '1.2.3.4:99999'" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text(intruder.read_text() + '[sandbox]\nmode = "maybe"\nallow_exec = "yes"\n')
    r = cli("run", "--system", bad, "--out", tmp_path / "u.csv")
    assert r.returncode == 2
    assert "sandbox.mode = 'maybe': use auto, on or off" in r.stderr
    assert "sandbox.allow_exec: true or false" in r.stderr
    worse = tmp_path / "worse.toml"
    worse.write_text(intruder.read_text() + '[sandbox]\nmode = "x"\nextra = 1\n')
    r = cli("run", "--system", worse, "--out", tmp_path / "w.csv")
    assert r.returncode == 2 and "sandbox: unknown keys ['extra']" in r.stderr
    assert "sandbox.mode = 'x'" in r.stderr                  # every problem at once
    r = cli("run", "--system", intruder, "--out", tmp_path / "y.csv", "--sandbox-memory-mb",
            "lots")
    assert r.returncode == 2 and "--sandbox-memory-mb 'lots': give a number of MiB" in r.stderr


def test_a_memory_limit_holds_the_fmus_allocations(intruder, tmp_path):
    """--sandbox-memory-mb: a 4 GiB malloc fails under a 1 GiB limit (the run goes on and
    the sidecar says the limit), and works without it (address space only, not touched)."""
    import os
    env = {**os.environ, "INTRUDER_ALLOC_MB": "4096"}
    for limit, expected in (("1024", 0.0), (None, 1.0)):
        out = tmp_path / f"l{limit}.csv"
        r = cli("run", "--system", intruder, "--out", out,
                *(("--sandbox-memory-mb", limit) if limit else ()), env=env)
        assert r.returncode == 0, r.stderr
        with open(out, newline="") as fh:
            assert float(list(csv.DictReader(fh))[-1]["joint.probe_alloc"]) == expected
        side = json.loads(out.with_suffix(".json").read_text())["sandbox"]
        assert side["confined"] is True and side["memory_mb"] == (1024 if limit else None)
    r = cli("run", "--system", intruder, "--out", tmp_path / "x.csv", "--sandbox-memory-mb",
            "10")
    assert r.returncode == 2 and "--sandbox-memory-mb 10.0: give a size in MiB >= 64" in r.stderr


@pytest.mark.slow                 # three commands twice; the run is in the fast set
@pytest.mark.parametrize("command", ["linearize", "characteristic", "map"])
def test_commands_that_drive_a_joint_alone_are_confined(intruder, tmp_path, command):
    """``linearize``, ``characteristic`` and ``map --fmu`` run a supplier's joint in a
    confined child: its outputs written, the connect refused and named; ``off`` lets it."""
    fmu = _intruder_fmu(intruder)
    out = {"linearize": ("--json", "lin.json"), "characteristic": ("--csv", "ch.csv"),
           "map": ("--csv", "map.csv")}[command]
    for mode, expect_connect in (("auto", False), ("off", True)):
        a = Attempts(tmp_path / mode)
        extra = ("--freq", "0.2", "--amp-deg", "0.5") if command == "linearize" else \
            ("--s", "0.1") if command == "characteristic" else ()
        r = cli(command, "--joint", fmu, out[0], a.out / out[1], *extra, "--sandbox", mode,
                env=a.env())
        assert r.returncode == 0, r.stderr
        assert (a.out / out[1]).is_file()
        assert a.connected() == expect_connect and a.outside.exists() == expect_connect
        named = f"tried to connect to 127.0.0.1:{a.port}: refused by the sandbox" in r.stderr
        assert named != expect_connect
