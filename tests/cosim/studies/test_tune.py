"""`buscosim tune` (issue 25): the optimizer finds what the map says, resumes without computing
a finished trial again, says when nothing is feasible, and checks a file before any trial."""
import csv
import json
import signal
import subprocess
import sys
import time

import pytest

from cosim.analysis.cases import build_case
from cosim.analysis.stability import critical_speed

from ..util import cli, tagged_env

pytest.importorskip("distributed")


def _tune_file(path, fmu_dir, free, require, objective="c_eq_nms_per_rad", loads=("empty",),
               trials=30, fixed="", joint="joint_linear.fmu", extra=""):
    text = (f'[tune]\njoint = "{fmu_dir / joint}"\nvehicle_fmu = "{fmu_dir / "vehicle.fmu"}"\n'
            f"loads = {json.dumps(list(loads))}\ntrials = {trials}\n{extra}\n"
            f"[free]\n{free}\n[fixed]\n{fixed}\n[require]\n{require}\n"
            f'[minimize]\nobjective = "{objective}"\n')
    path.write_text(text)
    return path


def _rows(path):
    return list(csv.DictReader(path.open()))


def _c_for_v_crit(v_kmh: float) -> float:
    """The linear joint's c [N m s/rad] (k = 0) whose map critical speed (empty) is ``v_kmh``:
    bisection on the map, independent of the tuning (V_crit rises with c here)."""
    lo, hi = 1e3, 1e6
    for _ in range(60):
        mid = (lo * hi) ** 0.5
        v = critical_speed(build_case("empty", mid, 0.0)).v_crit_kmh
        lo, hi = (mid, hi) if v is not None and v < v_kmh else (lo, mid)
    return (lo * hi) ** 0.5


def _ancestors(pid: int) -> set:
    out = set()
    while pid > 1:
        try:
            pid = int(open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[1])
        except OSError:
            break
        out.add(pid)
    return out


def _wait_for_points(proc, points, n, timeout_s=300):
    """Readiness of the interrupt: ``n`` finished trials on disk."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if points.is_dir() and len(list(points.glob("[!.]*.json"))) >= n:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} trials after {timeout_s} s")


@pytest.mark.slow
def test_linear_joint_finds_the_damping_of_the_required_speed_and_resumes(fmu_dir, tmp_path):
    v_req = 60.0
    spec = _tune_file(tmp_path / "t.toml", fmu_dir,
                      'c_nms_per_rad = ["2e3 N*m*s/rad", "200 kN*m*s/rad", "log"]',
                      f'v_crit_kmh = ">= {v_req:g} km/h"', fixed="k_nm_per_rad = 0")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cosim.cli", "tune", str(spec), "--out", str(out),
           "--workers", "2", "--no-check"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=tagged_env(str(tmp_path)))
    _wait_for_points(proc, out / "points", 4)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "run the same command again to resume" in err
    before = {p.name: p.stat().st_mtime_ns for p in (out / "points").glob("[!.]*.json")}
    assert len(before) >= 4
    # the outputs of the finished trials were written at the interrupt
    assert len(_rows(out / "trials.csv")) >= 4

    again = cli(*cmd[3:], env=tagged_env(str(tmp_path)))
    assert again.returncode == 0, again.stderr
    assert f"{len(before)} of " in again.stderr and "trials done before" in again.stderr
    for name, mtime in before.items():        # no finished trial was computed again
        assert (out / "points" / name).stat().st_mtime_ns == mtime, name
    best = json.loads((out / "best.json").read_text())
    c_best = best["parameters"]["c_nms_per_rad"]["value"]
    c_ref = _c_for_v_crit(v_req)
    # the accuracy: 2 % on c; the search meets the requirement to 1e-6 relative
    assert c_best == pytest.approx(c_ref, rel=0.02)
    assert best["requirements"][0]["per_load"]["empty"]["value"] >= v_req * (1 - 1e-6)
    rows = _rows(out / "trials.csv")
    assert len(rows) <= 30 and rows[0]["phase"] == "start" and rows[0]["feasible"] == "False"
    # the command users have agrees: the map at the best c gives the required speed
    cs = cli("critical-speed", "--load", "empty", "--c", repr(c_best), "--k", "0", "--json")
    assert cs.returncode == 0, cs.stderr
    assert json.loads(cs.stdout)["v_crit_kmh"] == pytest.approx(v_req, rel=0.005)
    for name in ("tune.png", "report.md", "report.html", "inputs.json"):
        assert (out / name).stat().st_size > 0, name


@pytest.mark.slow
def test_two_hydraulic_parameters_make_an_infeasible_start_design_feasible(fmu_dir, tmp_path):
    spec = _tune_file(tmp_path / "t.toml", fmu_dir,
                      '"laminar1_damping_nms_per_rad" = ["2e3 N*m*s/rad", "8e4 N*m*s/rad", "log"]'
                      '\n"accumulator_Z_precharge_pressure_bar" = [5, 19]',
                      'v_crit_kmh = ">= 60"', loads=("empty", "full"), trials=14,
                      fixed='"temperature_c" = "20 degC"', joint="joint_A.fmu")
    out = tmp_path / "out"
    r = cli("tune", spec, "--out", out, "--workers", "2", env=tagged_env(str(tmp_path)))
    assert r.returncode == 0, r.stderr
    rows = _rows(out / "trials.csv")
    start = rows[0]
    assert start["phase"] == "start" and start["feasible"] == "False"
    assert "v_crit_kmh >= 60 km/h (full:" in start["misses"]
    best = json.loads((out / "best.json").read_text())
    assert best["feasible"] and best["misses"] == []
    for load in ("empty", "full"):
        assert best["requirements"][0]["per_load"][load]["value"] >= 60 * (1 - 1e-6)
    feasible = [float(r["objective"]) for r in rows if r["feasible"] == "True"]
    assert best["objective"]["value"] == min(feasible)
    # how sure: c_eq follows the damping valve, not the accumulator's precharge
    influence = best["spread"]["influence"]     # |objective change| of the probes, relative
    assert influence["laminar1_damping_nms_per_rad"] > 0.1      # measured 0.63
    assert best["spread"]["probes"]["accumulator_Z_precharge_pressure_bar"]["no_effect"]
    # the check run: the start design and the best, compared at 40/60/80 km/h
    check = _rows(out / "check" / "summary.csv")
    assert {(r["design"], r["load"], r["speed_kmh"]) for r in check} == \
        {(d, ld, v) for d in ("start", "best") for ld in ("empty", "full")
         for v in ("40.0", "60.0", "80.0")}
    v_crit = {(r["design"], r["load"]): float(r["v_crit_kmh"]) for r in check}
    assert v_crit[("start", "full")] < 60 <= v_crit[("best", "full")] * (1 + 1e-6)
    assert "## Check run" in (out / "report.md").read_text()


@pytest.mark.slow          # 7-9 s: a worker's own deadline / a whole tune round
def test_no_feasible_design_is_exit_3_with_the_closest_trial(fmu_dir, tmp_path, cluster):
    """On a cluster of separate processes (tests/conftest.py): the FMUs go by content."""
    addr, worker_procs = cluster
    spec = _tune_file(tmp_path / "t.toml", fmu_dir,
                      'c_nms_per_rad = ["1e3 N*m*s/rad", "5e3 N*m*s/rad"]',
                      'v_crit_kmh = ">= 80"', fixed="k_nm_per_rad = 0", trials=8)
    out = tmp_path / "out"
    r = cli("tune", spec, "--out", out, "--scheduler", addr, env=tagged_env(str(tmp_path)))
    assert r.returncode == 3, r.stderr
    assert "no feasible design in the bounds" in r.stderr
    assert "misses: v_crit_kmh >= 80 km/h (empty:" in r.stderr
    assert not (out / "best.json").exists()
    closest = json.loads((out / "closest.json").read_text())
    assert not closest["feasible"]
    # V_crit rises with c: the closest trial is the one of the largest c tried
    rows = _rows(out / "trials.csv")
    largest = max(rows, key=lambda row: float(row["c_nms_per_rad"]))
    assert closest["trial"] == int(largest["trial"])
    assert "No trial meets every requirement" in (out / "report.md").read_text()
    # the cluster's workers computed the trials: each record's process descends from one
    pids = {int(json.loads(p.read_text())["worker"].split(":")[1])
            for p in (out / "points").glob("*.json")}
    roots = {w.pid for w in worker_procs}
    assert pids and all(_ancestors(pid) & roots for pid in pids)


def test_every_problem_of_a_tune_file_is_reported_before_anything_runs(fmu_dir, tmp_path):
    spec = _tune_file(
        tmp_path / "bad.toml", fmu_dir,
        '"laminar1_damping_nms_per_rad" = ["8e4 N*m*s/rad", "2e3 N*m*s/rad", "log"]\n'
        '"laminar9_damping" = [1, 2]\n"temperature_c" = [0, 10]\n"theta_rad" = [0, 1]\n'
        '"accumulator_Z_precharge_pressure_bar" = ["5 m", 19]',
        'v_crit_kmh = "> 80"\ncomfort = ">= 3"\nsafe_gust_n = { min = "20 kN" }',
        objective="c_eq", loads=("empty", "fulll"), trials=3, joint="joint_A.fmu",
        fixed='"temperature_c" = "20 degC"', extra="colour = 1")
    out = tmp_path / "out"
    r = cli("tune", spec, "--out", out)
    assert r.returncode == 2, r.stderr
    for text in ("tune.colour: unknown key", "tune.loads", "tune.trials = 3",
                 "unknown parameter 'laminar9_damping' (did you mean laminar1_damping_nms_per_rad",
                 "fixed.temperature_c: also in [free]", "bounds reversed",
                 "free.theta_rad: theta_rad is an input",
                 "free.accumulator_Z_precharge_pressure_bar: unit 'm'",
                 "require.v_crit_kmh = '> 80'", "require.comfort: unknown requirement",
                 "require.safe_gust_n: this metric comes from a run",
                 "minimize.objective = 'c_eq'"):
        assert text in r.stderr, text
    assert not out.exists()            # nothing ran, nothing was written


@pytest.mark.slow
def test_a_design_file_is_tuned_into_a_design_file_build_accepts(fmu_dir, tmp_path):
    from joint_model.design import DESIGN_DIR, load_design
    design = tmp_path / "valve.toml"
    design.write_text((DESIGN_DIR / "A.toml").read_text().replace('name = "A"',
                                                                   'name = "valve"'))
    spec = tmp_path / "t.toml"
    spec.write_text(f'[tune]\ndesign = "valve.toml"\nvehicle_fmu = "{fmu_dir / "vehicle.fmu"}"\n'
                    'loads = ["full"]\ntrials = 8\n'
                    '[free]\n"laminar1_damping_nms_per_rad" = ["2e3 N*m*s/rad", "8e4 N*m*s/rad",'
                    ' "log"]\n"relief1_crack_bar" = [100, 130]\n'
                    '[fixed]\n"temperature_c" = "293.15 K"\n'
                    '[require]\nv_crit_kmh = ">= 50"\n[minimize]\nobjective = "c_eq_nms_per_rad"\n')
    out = tmp_path / "out"
    r = cli("tune", spec, "--out", out, "--workers", "2", "--no-check",
            env=tagged_env(str(tmp_path)))
    assert r.returncode == 0, r.stderr
    best = json.loads((out / "best.json").read_text())
    tuned = load_design(out / "best_design.toml")
    start = load_design(design)
    c_best = best["parameters"]["laminar1_damping_nms_per_rad"]["value"]
    assert tuned.laminar[0]["damping_nms_per_rad"] == c_best
    # the relief valve never opens at the identification's 0.1°: measured without effect
    # (issue 33, item 8), so the design keeps its start value, not the search's last digits
    probes = best["spread"]["probes"]
    assert probes["relief1_crack_bar"]["no_effect"] and probes["relief1_crack_bar"]["feasible"]
    assert not probes["laminar1_damping_nms_per_rad"]["no_effect"]
    assert best["design_values"]["relief1_crack_bar"] == start.relief[0]["crack_bar"]
    assert "relief1_crack_bar = 120" in r.stderr and "no effect" in r.stderr
    assert "Tuned by buscosim tune" in tuned.description
    assert "kept at the start value (no effect on the objective): relief1_crack_bar" in \
        tuned.description
    # the fixed value, converted to the design's unit (293.15 K = 20 degC, atol: float sum)
    assert tuned.temperature_c == pytest.approx(20.0, abs=1e-9)
    # everything else is the start design's
    assert tuned.laminar[1:] == start.laminar[1:] and tuned.relief == start.relief
    assert "**No effect:** `relief1_crack_bar`" in (out / "report.md").read_text()
    built = cli("build", "--design", out / "best_design.toml", "--out", tmp_path / "built")
    assert built.returncode == 0, built.stderr
    assert (tmp_path / "built" / "joint_valve.fmu").is_file()


def test_a_bad_tune_file_of_a_design_leaves_nothing_behind(fmu_dir, tmp_path):
    """The design's FMU is built to check the names, but kept only once the file is valid."""
    from joint_model.design import DESIGN_DIR
    (tmp_path / "valve.toml").write_text((DESIGN_DIR / "A.toml").read_text())
    spec = tmp_path / "t.toml"
    spec.write_text(f'[tune]\ndesign = "valve.toml"\nvehicle_fmu = "{fmu_dir / "vehicle.fmu"}"\n'
                    '[free]\n"friction_scale" = [0, 1]\n'
                    '[require]\npeak_pressure_bar = { at_kmh = 50, max = "90 bar" }\n'
                    'v_crit_kmh = ">= 50"\n[minimize]\nobjective = "comfort"\n')
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = dict(tagged_env(str(tmp_path)), TMPDIR=str(tmp))
    r = cli("tune", spec, "--out", tmp_path / "out", env=env)
    assert r.returncode == 2, r.stderr
    assert "free/fixed.friction_scale: not a value of the design file" in r.stderr
    assert "minimize.objective = 'comfort'" in r.stderr
    assert not (tmp_path / "out").exists() and not list(tmp.glob("buscosim_tune_fmu_*"))


def test_a_maximum_requirement_that_binds_decides_feasibility(fmu_dir, tmp_path):
    """A '<=' requirement's shortfall has the sign of value - limit: 120 bar misses
    'peak_pressure_bar <= 90 bar' by (120 - 90) / 90, 80 bar meets it (a '>=' one the
    other way round); the evaluator calls a trial feasible only if both are met."""
    from cosim.studies.tune.search import Evaluator
    from cosim.studies.tune.spec import load_tune
    path = _tune_file(tmp_path / "t.toml", fmu_dir,
                      '"laminar1_damping_nms_per_rad" = ["2e3 N*m*s/rad", "8e4 N*m*s/rad"]',
                      'peak_pressure_bar = { at_kmh = 60, max = "90 bar" }\n'
                      'v_crit_kmh = ">= 40"', joint="joint_A.fmu")
    spec = load_tune(path, fmu_dir)
    ev = Evaluator(spec, points=None, pool=None, engine=None)

    def record(peak_bar, v_crit_kmh):
        return {"status": "ok", "values": {"empty": {"peak_pressure_bar@60": peak_bar,
                                                     "v_crit_kmh": v_crit_kmh}}}
    by_metric = {r.metric: r for r in spec.requirements}
    assert by_metric["peak_pressure_bar"].op == "<=" and by_metric["v_crit_kmh"].op == ">="
    # one subtraction and one division in doubles: 1e-12 relative
    assert by_metric["peak_pressure_bar"].margin(120.0) == pytest.approx(30 / 90, rel=1e-12)
    assert by_metric["peak_pressure_bar"].margin(80.0) == pytest.approx(-10 / 90, rel=1e-12)
    assert by_metric["v_crit_kmh"].margin(30.0) == pytest.approx(10 / 40, rel=1e-12)
    assert ev.feasible(record(80.0, 50.0))
    assert not ev.feasible(record(120.0, 50.0))           # an over-pressure design
    assert not ev.feasible(record(80.0, 30.0))
    assert not ev.feasible({"status": "failed", "values": {}})


def test_tune_gives_up_when_every_first_trial_fails_with_one_configuration_error():
    """A budget spent on trials that all fail the same way (each with its own numbers) ends
    after GIVE_UP_AFTER trials, naming the error; a mix of failures, or a model error, goes on."""
    from cosim.master.errors import ConfigError
    from cosim.studies.tune.search import GIVE_UP_AFTER, Evaluator, Trial
    ev = Evaluator.__new__(Evaluator)

    def trials(errors):
        ev.trials = [Trial(i, "evolve", {}, str(i), {"status": "failed", "error": e}, (0.5,))
                     for i, e in enumerate(errors)]
    trials([f"ConfigError: c={-1000.5 - i}: must be >= 0" for i in range(GIVE_UP_AFTER - 1)])
    ev._give_up_if_hopeless()                              # too few to judge
    trials([f"ConfigError: c={-1000.5 - i}: must be >= 0" for i in range(GIVE_UP_AFTER)])
    with pytest.raises(ConfigError, match=f"tune stopped after {GIVE_UP_AFTER} trials: every "
                       "one failed with the same configuration error.*c=-1000.5"):
        ev._give_up_if_hopeless()
    trials(["ModelError: diverged"] * GIVE_UP_AFTER)
    ev._give_up_if_hopeless()
    trials(["ConfigError: a"] * (GIVE_UP_AFTER - 1) + ["ConfigError: b"])
    ev._give_up_if_hopeless()


@pytest.mark.slow          # 7 s: every trial runs twice
def test_a_step_check_requirement_is_a_metric_of_every_trial(fmu_dir, tmp_path):
    """Issue 35: tune can require that the step check passes (step_change <= 1 %)."""
    spec = _tune_file(tmp_path / "t.toml", fmu_dir,
                      '"c_nms_per_rad" = ["2e3 N*m*s/rad", "8e4 N*m*s/rad", "log"]',
                      'v_crit_kmh = ">= 50"\nstep_change = { at_kmh = 60, max = "1 %" }',
                      trials=8)
    out = tmp_path / "out"
    r = cli("tune", spec, "--out", out, "--workers", "2", "--no-check")
    assert r.returncode == 0, r.stderr
    best = json.loads((out / "best.json").read_text())
    req = next(q for q in best["requirements"] if q["metric"] == "step_change")
    got = req["per_load"]["empty"]["value"]
    assert 0 <= got < 0.01 and req["per_load"]["empty"]["met"]
    rows = _rows(out / "trials.csv")
    assert all(r["step_change@60[empty]"] for r in rows if r["status"] == "ok")


def test_a_trial_of_a_joint_with_a_flipped_torque_fails_naming_it(fmu_dir):
    """A joint mapped with the wrong torque sign identifies as c_eq = −c: minimising it would
    'tune' a joint that drives the articulation (issue 41). The trial fails with the
    convention check's sentence, as a configuration error, so that tune stops after
    GIVE_UP_AFTER such trials."""
    from cosim.master.errors import ConfigError
    import dataclasses

    from cosim.studies.case import Case, Fmu, Joint
    from cosim.studies.tune.trial import trial_task
    case = Case("tune-trial", Joint("lin", str(fmu_dir / "joint_linear.fmu"),
                                    "torque_nm=torque_nm*-1", ("joint.c_nms_per_rad=15000",)),
                Fmu(str(fmu_dir / "vehicle.fmu")),
                {"loads_f": [["empty", 0.185]], "gust_kmh": [], "safe_gust_kmh": [],
                 "gust_n": 1000.0, "stop_s": 20.0})
    with pytest.raises(ConfigError, match="convention check.*drives the articulation.*"
                       "drop the \\*-1 of torque_nm in tune.joint_map"):
        trial_task(case)
    ok = dataclasses.replace(case, joint=dataclasses.replace(case.joint, joint_map=""))
    values = trial_task(ok)["values"]["empty"]
    assert values["c_eq_nms_per_rad"] == pytest.approx(15000, rel=1e-3)


def _fake_evaluator(objective_of, requirements=(), free=()):
    """An Evaluator without a pool: ``objective_of(values)`` is the trial's objective."""
    from types import SimpleNamespace
    from cosim.studies.tune.search import Evaluator
    ev = Evaluator.__new__(Evaluator)
    ev.spec = SimpleNamespace(requirements=list(requirements), loads=["empty"],
                              objective_key="c_eq_nms_per_rad", free=list(free))
    ev.trials = []

    def record(values):
        return {"status": "ok", "values": {"empty": {"c_eq_nms_per_rad": objective_of(values),
                                                     **values}}}
    ev.evaluate = lambda u, phase, batch: [record(v) for v in batch]
    return ev, record


def test_the_no_effect_probe_on_both_sides_of_its_threshold():
    """Moving a alone changes the objective by 0.09 % (below NO_EFFECT_RTOL = 0.1 %: no effect,
    reset to its start), b by 0.11 % (an effect, kept): a threshold 10× or 100× too loose
    dropped b from the design (issue 46)."""
    from types import SimpleNamespace
    from cosim.studies.tune.search import Trial
    from cosim.studies.tune.sensitivity import NO_EFFECT_RTOL, probe
    assert NO_EFFECT_RTOL == 1e-3
    free = [SimpleNamespace(name=n, low=0.0, high=10.0, start=1.0) for n in ("a", "b")]
    # the objective from the best (a = b = 5): +0.09 % moving a to 1, −0.11 % moving b to 1
    ev, record = _fake_evaluator(lambda v: 1000.0 + 0.9 * (5 - v["a"]) / 4
                                 - 1.1 * (5 - v["b"]) / 4, free=free)
    best = Trial(0, "evolve", {"a": 5.0, "b": 5.0}, "0", record({"a": 5.0, "b": 5.0}), (0.5, 0.5))
    sens = probe(ev, best)
    by = {p.name: p for p in sens.probes}
    # rel 1e-9: (1000.9 − 1000) / 1000 carries round-off of 1e-13
    assert by["a"].objective_change == pytest.approx(9e-4, rel=1e-9) and by["a"].no_effect
    assert by["b"].objective_change == pytest.approx(-1.1e-3, rel=1e-9) and not by["b"].no_effect
    assert sens.settled == {"a": 1.0, "b": 5.0}


def test_the_best_trial_is_the_feasible_one_of_least_objective_else_of_least_shortfall():
    """best_trial: the minimum, not the maximum (issue 46: caught by a slow test only)."""
    from types import SimpleNamespace
    from cosim.studies.tune.search import Trial, best_trial
    need = SimpleNamespace(key="v_crit_kmh", margin=lambda v: (50.0 - v) / 50.0)   # >= 50
    ev, _ = _fake_evaluator(lambda v: v["c"], requirements=[need])

    def trial(i, c, v_crit):
        rec = {"status": "ok", "values": {"empty": {"c_eq_nms_per_rad": c, "v_crit_kmh": v_crit}}}
        return Trial(i, "evolve", {"c": c}, str(i), rec, (0.5,))
    ev.trials = [trial(0, 3e4, 55.0), trial(1, 1e4, 52.0), trial(2, 2e4, 60.0), trial(3, 5e3, 40.0)]
    assert best_trial(ev).number == 1              # feasible (v_crit >= 50), least c
    ev.trials = [trial(0, 3e4, 45.0), trial(1, 1e4, 30.0), trial(2, 2e4, 49.0)]
    assert best_trial(ev).number == 2              # none feasible: the least shortfall
