"""One case, one verdict: run, the Python API, compare, sweep and tune say the same (issue 41).

Every door judges the same full-rate trace with the same function, so the words are equal
and σ, f equal to the summary files' printing (rtol 1e-9: the CSVs hold repr-exact floats,
the JSON sidecar too; what is left is the runs' own bytes, identical by construction).
"""
import json

import pandas as pd
import pytest

from ..util import cli

pytest.importorskip("distributed")

LOAD, SPEED_KMH, STOP_S = "empty", 60.0, 30.0


def test_run_api_compare_sweep_and_tune_give_one_verdict(fmu_dir, tmp_path):
    joint = fmu_dir / "joint_B.fmu"
    r = cli("run", "--quiet", "--vehicle", fmu_dir / "vehicle.fmu", "--joint", joint, "--load",
            LOAD, "--speed-kmh", SPEED_KMH, "--stop-time", STOP_S, "--out", tmp_path / "r.csv")
    assert r.returncode == 0, r.stderr
    ref = json.loads((tmp_path / "r.json").read_text())["verdict"]
    assert ref["word"] == "stable" and ref["mode"] == "oscillatory"
    sigma, f = ref["growth_rate_per_s"], ref["frequency_hz"]
    got = {"api": _api(fmu_dir, joint), "compare": _compare(fmu_dir, joint, tmp_path),
           "sweep": _sweep(fmu_dir, joint, tmp_path), "tune": _tune(fmu_dir, joint)}
    for door, (word, s, freq) in got.items():
        assert word == ref["word"], door
        assert s == pytest.approx(sigma, rel=1e-9), door
        if freq is not None:
            assert freq == pytest.approx(f, rel=1e-9), door


def _api(fmu_dir, joint):
    import cosim
    out = cosim.run_bus(joint_fmu=str(joint), vehicle_fmu=str(fmu_dir / "vehicle.fmu"),
                        load=LOAD, speed_mps=SPEED_KMH / 3.6, stop_s=STOP_S, isolate="never")
    return out.word, out.verdict.growth_rate_per_s, out.verdict.frequency_hz


def _compare(fmu_dir, joint, tmp_path):
    r = cli("compare", joint, "--vehicle", fmu_dir / "vehicle.fmu", "--loads", LOAD,
            "--speeds-kmh", SPEED_KMH, "--stop-time", STOP_S, "--no-step-check",
            "--out", tmp_path / "cmp", "--jobs", "1")
    assert r.returncode == 0, r.stderr
    row = pd.read_csv(tmp_path / "cmp" / "summary.csv").iloc[0]
    return row["verdict"], float(row["growth_rate_per_s"]), float(row["frequency_hz"])


def _sweep(fmu_dir, joint, tmp_path):
    sw = tmp_path / "s.toml"
    sw.write_text(f'[sweep]\nvehicle_fmu = "{fmu_dir / "vehicle.fmu"}"\nanalysis = "gust"\n'
                  f'stop_s = {STOP_S}\n[axes]\njoint = ["{joint}"]\nload = ["{LOAD}"]\n'
                  f"speed_kmh = [{SPEED_KMH}]\n")
    r = cli("sweep", sw, "--out", tmp_path / "sw", "--workers", "1")
    assert r.returncode == 0, r.stderr
    row = pd.read_csv(tmp_path / "sw" / "results.csv").iloc[0]
    return row["verdict"], float(row["growth_rate_per_s"]), float(row["frequency_hz"])


def _tune(fmu_dir, joint):
    """A tune trial's gust metric, computed as a worker computes it."""
    from cosim.studies.case import Case, Fmu, Joint
    from cosim.studies.tune.trial import metric_key, trial_task
    case = Case("tune-trial", Joint("B", str(joint)), Fmu(str(fmu_dir / "vehicle.fmu")),
                {"loads_f": [[LOAD, 0.185]], "gust_kmh": [SPEED_KMH], "safe_gust_kmh": [],
                 "gust_n": 1000.0, "stop_s": STOP_S, "identify": False})
    values = trial_task(case)["values"][LOAD]
    sigma = values[metric_key("growth_rate_per_s", SPEED_KMH)]
    return ("stable" if sigma < 0 else "unstable"), sigma, None
