"""The Python API against the command line for a supplier's joint (issue 42).

The default bus, 60 s at 1 ms, with joint A re-packaged as a supplier's (``generationTool``
"SupplierTool 4.2": ``isolate="auto"`` treats it as third-party), written to a CSV: (a)
``buscosim run`` and (b) ``cosim.run_bus(...)`` in a fresh interpreter, each the whole
process, alternating rounds, the fastest of each counts (a shared, noisy machine). Prints
``cli_s:``, ``api_s:`` and ``api_over_cli:`` (goal <= 1.1), and ``same_trace:`` (the two
CSVs byte for byte).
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
    cli_s, api_s = min(times["cli"]), min(times["api"])
    print(f"whole processes, fastest of {ROUNDS} alternating rounds, {STOP_S:g} s at 1 ms")
    print(f"cli_s: {cli_s:.2f}")
    print(f"api_s: {api_s:.2f}")
    print(f"api_over_cli: {api_s / cli_s:.2f}")
    print(f"same_trace: {same}")


if __name__ == "__main__":
    main()
