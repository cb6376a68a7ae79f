"""The studies on the compiled core and on the Python loop, side by side (issue 20).

Each command in a fresh process, wall time on this machine's cores (2 workers here), with
``BUSCOSIM_ENGINE=core`` (the default where the core runs a system) and ``=python``:

- ``buscosim postcritical --joint fmus/joint_A.fmu`` with its defaults (41 + 6 speeds);
- ``buscosim compare`` of the six joint FMUs in fmus/ with its defaults (96 cases).

Prints ``postcritical_s:`` (goal <= 10), ``compare_s:`` (goal <= 5) and the Python-loop
figures ``postcritical_python_s:``, ``compare_python_s:``; ``compare_floor_s:`` (the sum of the
compare cases' own step-loop CPU time over the cores) and ``compare_over_floor:`` (goal <= 1.5,
issue 42); the two engines' result tables are
compared (``same_results:``). ``postcritical_floor_s:`` and ``postcritical_over_floor:`` are
the same floor and ratio for postcritical (its speeds' kicks; no goal of their own: what
``postcritical_s`` can reach without faster steps). And ``buscosim linearize`` of joint A as
its co-simulation FMU and as its Model Exchange build (the same circuit integrated by CVODE), the fastest of
three alternating runs each: ``linearize_cs_s:``, ``linearize_me_s:`` and
``linearize_me_over_cs:`` (goal <= 2, issue 31). Needs the FMUs (``buscosim build``); takes
about 10 minutes.
"""
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import fmu_folder, size

JOINTS = size(("joint_A", "joint_B", "joint_Bhi", "joint_C", "joint_D", "joint_linear"),
              ("joint_linear",))
#: the studies' own sizes in quick mode (default: theirs)
POST_QUICK = size((), ("--speeds-kmh", "60", "--gusts-n", "1e4:1e5:2"))
#: the joint of the postcritical study (quick: the linear joint, its cheapest)
POST_JOINT = size(("joint_A", ()), ("joint_linear", ("--param", "c_nms_per_rad=5000",
                                                     "--param", "k_nm_per_rad=20000")))
COMPARE_QUICK = size((), ("--speeds-kmh", "40", "--loads", "empty", "--stop-time", "18"))


def _timed(args, engine: str) -> float:
    env = dict(os.environ, BUSCOSIM_ENGINE=engine)
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args), "--quiet"],
                       env=env, capture_output=True, text=True)
    if r.returncode not in (0, 3):
        sys.exit(f"{args[0]} ({engine}) failed: {r.stderr[-2000:]}")
    return time.perf_counter() - t


def _table(path: Path, drop=("wall_s", "worker", "csv")) -> list:
    return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(path.open())]


def main():
    out, same = {}, True
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmus = fmu_folder(tmp)
        for engine in ("core", "python"):
            out[f"postcritical_{engine}"] = _timed(
                ["postcritical", "--joint", fmus / f"{POST_JOINT[0]}.fmu", *POST_JOINT[1],
                 "--vehicle", fmus / "vehicle.fmu", "--out", tmp / f"post_{engine}",
                 *POST_QUICK], engine)
            out[f"compare_{engine}"] = _timed(
                ["compare", *[fmus / f"{j}.fmu" for j in JOINTS], "--vehicle",
                 fmus / "vehicle.fmu", "--out", tmp / f"cmp_{engine}", *COMPARE_QUICK], engine)
        for name in ("post_{}/branches.csv", "post_{}/safe_gust.csv", "cmp_{}/summary.csv"):
            a, b = (_table(tmp / name.format(e)) for e in ("core", "python"))
            same &= a == b
        floor = _floor_s(tmp / "cmp_core" / "points")
        post_floor = _floor_s(tmp / "post_core" / "points")
        out |= _linearize_times(fmus, tmp)
    print(f"fresh processes, {os.cpu_count()} cores, wall time")
    print(f"postcritical_s: {out['postcritical_core']:.1f}")
    print(f"postcritical_python_s: {out['postcritical_python']:.1f}")
    print(f"postcritical_floor_s: {post_floor:.1f}")
    print(f"postcritical_over_floor: {out['postcritical_core'] / post_floor:.2f}")
    print(f"compare_s: {out['compare_core']:.1f}")
    print(f"compare_python_s: {out['compare_python']:.1f}")
    print(f"compare_floor_s: {floor:.1f}")
    print(f"compare_over_floor: {out['compare_core'] / floor:.2f}")
    print(f"same_results: {same}")
    print(f"linearize_cs_s: {out['linearize_cs']:.2f}")
    print(f"linearize_me_s: {out['linearize_me']:.2f}")
    print(f"linearize_me_over_cs: {out['linearize_me'] / out['linearize_cs']:.2f}")


def _floor_s(points: Path) -> float:
    """A study's floor (compare's, postcritical's): the sum of its cases' own step-loop CPU time (each case's
    ``loop_cpu_s``: the thread that stepped its runs, the step check's run at h/2 included)
    divided by the cores. A case without co-simulation (the joints' identification) adds
    nothing, so the floor is low and the ratio strict."""
    import json
    cpu = sum(json.loads(f.read_text()).get("loop_cpu_s") or 0.0 for f in points.glob("*.json"))
    return cpu / (os.cpu_count() or 1)


def _linearize_times(fmus: Path, tmp: Path) -> dict:
    """Fastest wall time of ``linearize`` per joint A build, rounds alternating."""
    from cosim.bus.build import build_joint
    joints = {"cs": fmus / "joint_A.fmu",
              "me": build_joint("A", tmp / "me", interface="model-exchange")}
    best = {f"linearize_{k}": float("inf") for k in joints}
    for _ in range(size(3, 1)):
        for key, fmu in joints.items():
            best[f"linearize_{key}"] = min(best[f"linearize_{key}"], _timed(
                ["linearize", "--joint", fmu, "--json", tmp / f"lin_{key}.json",
                 *size((), ("--freq", "0.2,2", "--amp-deg", "1"))], "core"))
    return best


if __name__ == "__main__":
    main()
