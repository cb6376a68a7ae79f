"""`compare` scaling: the same comparison (joints A and D, load full, 8 speeds, 30 s per
case: 2 identifications + 16 gust runs) on 1 and 2 local workers, side by side in one run.

The times include starting and closing the workers and writing the report; that fixed
cost is measured with a small compare (one joint, one speed, 12 s: two cases side by side on
two workers) minus its cases' own compute times, and subtracted.
Per-case overhead: wall time on 1 worker minus the cases' own compute times (``wall_s`` in
the point files), per case. Each configuration runs ``ROUNDS`` times, alternating; the
fastest round counts (the machine is shared). Last lines: ``per_case_overhead_ms: <n>`` and
``efficiency: <t1 / (2 t2)>`` (goal >= 0.8).
"""
import json
import sys
import tempfile
import time
from pathlib import Path

from _bench import size
from cosim.bus.build import build_all
from cosim.studies.compare import run_compare
from cosim.studies.compare.cases import CompareStudy, make_joints

SPEEDS = size((30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0, 65.0), (40.0,))
ROUNDS = size(2, 1)
STOP_S, START_STOP_S = size(30.0, 18.0), size(12.0, 18.0)   # 18 s: the shortest verdict


def _time(study, out: Path) -> tuple[float, float]:
    """Wall time of a fresh compare, and the sum of its cases' own compute times."""
    t0 = time.perf_counter()
    run_compare(study, out, fresh=True)
    wall = time.perf_counter() - t0
    cases = sum(json.loads(p.read_text()).get("wall_s", 0.0)
                for p in (out / "points").glob("[!.]*.json"))
    return wall, cases


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp) / "fmus"
        build_all(fmus)
        joints = make_joints([str(fmus / "joint_A.fmu"), str(fmus / "joint_D.fmu")])
        one = CompareStudy(joints[:1], ("full",), (40.0,), str(fmus / "vehicle.fmu"), START_STOP_S, 2)
        wall, cases = _time(one, Path(tmp) / "start")
        startup = wall - cases / 2               # two cases on two workers, side by side
        runs: dict = {1: [], 2: []}
        for _ in range(ROUNDS):               # alternating: a busy moment hits both alike
            for workers in (1, 2):
                study = CompareStudy(joints, ("full",), SPEEDS, str(fmus / "vehicle.fmu"),
                                     STOP_S, workers)
                runs[workers].append(_time(study, Path(tmp) / f"w{workers}"))
        runs = {w: min(r) for w, r in runs.items()}       # the least disturbed round
    n_cases = len(joints) * (1 + len(SPEEDS))
    (t1, c1), (t2, _) = runs[1], runs[2]
    print(f"cluster start + teardown + report: {startup:.2f} s")
    print(f"{n_cases} cases: 1 worker {t1:.2f} s (cases {c1:.2f} s), 2 workers {t2:.2f} s")
    print(f"per_case_overhead_ms: {(t1 - startup - c1) / n_cases * 1e3:.1f}")
    print(f"efficiency: {(t1 - startup) / (2 * (t2 - startup)):.2f}")


if __name__ == "__main__":
    sys.exit(main())
