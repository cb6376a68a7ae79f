"""The Python API against the command line for a supplier's joint (issue 42).

The default bus, 60 s at 1 ms, with joint A re-packaged as a supplier's (``generationTool``
"SupplierTool 4.2": ``isolate="auto"`` treats it as third-party), written to a CSV: (a)
``buscosim run`` and (b) ``cosim.run_bus(...)`` in a fresh interpreter, each the whole
process, alternating rounds, the fastest of each counts (a shared, noisy machine). Prints
``cli_s:``, ``api_s:`` and ``api_over_cli:`` (goal <= 1.1), and ``same_trace:`` (the two
CSVs byte for byte).

Then a supplier's joint that segfaults in its 2001st fmi2DoStep (tests/data/kv_joint.c,
compiled here) through ``cosim.run_bus`` under each ``isolate`` choice, each in a fresh
interpreter with a TMPDIR of its own: ``crash_survived:`` the number of choices (of 3) under
which the calling interpreter went on with ``status == "failed"`` naming fmi2DoStep and left
TMPDIR empty (goal 3, issue 42).
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import fmu_folder, size
from supplier_speed import supplier_copy

STOP_S, ROUNDS = size(60.0, 2.0), size(3, 1)

API = """import cosim
out = cosim.run_bus(joint_fmu={joint!r}, vehicle_fmu={vehicle!r}, stop_s={stop}, csv_path={csv!r})
assert out.status == "ok", out.result.reason
"""


CRASH = """import cosim, warnings
warnings.simplefilter("ignore")
out = cosim.run_bus(joint_fmu={joint!r}, joint_map={joint_map!r}, vehicle_fmu={vehicle!r},
                    stop_s=6.0, params=("joint.c=5e3", "joint.k=2e4", "joint.crash_at_s=2"),
                    isolate={isolate!r}, csv_path={csv!r})
print(out.status, "fmi2DoStep(t = 2 s" in (out.result.reason or ""))
"""


def crash_survived(vehicle, tmp: Path) -> int:
    """Of the three ``isolate`` choices, under how many a segfaulting FMU left the caller
    alive with a failed outcome naming the call, and its TMPDIR empty."""
    import os
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tests.cosim.util import KV_MAP, build_c_fmu
    joint = build_c_fmu(tmp, "kv_joint")
    survived = 0
    for isolate in ("auto", "always", "never"):
        scratch = tmp / f"tmp_{isolate}"
        scratch.mkdir()
        r = subprocess.run([sys.executable, "-c", CRASH.format(
            joint=str(joint), joint_map=KV_MAP, vehicle=str(vehicle), isolate=isolate,
            csv=str(tmp / f"crash_{isolate}.csv"))], capture_output=True, text=True,
            env={**os.environ, "TMPDIR": str(scratch)})
        alive = r.returncode == 0 and r.stdout.split() == ["failed", "True"]
        survived += alive and not any(scratch.iterdir())
    return survived


def _timed(args) -> float:
    t = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    return time.perf_counter() - t


def main():
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmus = fmu_folder(tmp)
        joint = supplier_copy(fmus / "joint_A.fmu", tmp / "supplier_joint.fmu")
        vehicle = fmus / "vehicle.fmu"
        cli = [sys.executable, "-m", "cosim.cli", "run", "--joint", str(joint), "--vehicle",
               str(vehicle), "--stop-time", str(STOP_S), "--out", str(tmp / "cli.csv"),
               "--quiet"]
        api = [sys.executable, "-c", API.format(joint=str(joint), vehicle=str(vehicle),
                                                stop=STOP_S, csv=str(tmp / "api.csv"))]
        times = {"cli": [], "api": []}
        for _ in range(ROUNDS):
            times["cli"].append(_timed(cli))
            times["api"].append(_timed(api))
        same = (tmp / "cli.csv").read_bytes() == (tmp / "api.csv").read_bytes()
        survived = crash_survived(vehicle, tmp)
    cli_s, api_s = min(times["cli"]), min(times["api"])
    print(f"whole processes, fastest of {ROUNDS} alternating rounds, {STOP_S:g} s at 1 ms")
    print(f"cli_s: {cli_s:.2f}")
    print(f"api_s: {api_s:.2f}")
    print(f"api_over_cli: {api_s / cli_s:.2f}")
    print(f"same_trace: {same}")
    print(f"crash_survived: {survived}")


if __name__ == "__main__":
    main()
