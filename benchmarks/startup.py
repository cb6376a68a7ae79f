"""Start-up of the command line (issue 20): ``buscosim --help`` and a one-step ``buscosim run``.

Each in a fresh process, wall time, the median of 7 alternating rounds (a shared, noisy
machine). The one-step run (the default bus, 1 ms, CSV and sidecar written) bounds from above
the time to the first step: it also writes its outputs and exits. Prints ``help_s:`` (goal
<= 0.3) and ``first_step_s:`` (goal <= 0.8). Uses the FMUs in fmus/ (``buscosim build``), or builds them into a temporary folder.
"""
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import fmu_folder, size

ROUNDS = size(7, 1)


def _wall(cmd) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t


def main():
    cli = [sys.executable, "-m", "cosim.cli"]
    with tempfile.TemporaryDirectory() as tmp:
        fmus = fmu_folder(tmp)
        run = cli + ["run", "--quiet", "--joint", str(fmus / "joint_A.fmu"), "--vehicle",
                     str(fmus / "vehicle.fmu"), "--stop-time", "0.001", "--gust-n", "0",
                     "--out", str(Path(tmp) / "one.csv")]
        _wall(run)                    # bytecode caches and the core's build: not timed
        helps, firsts = [], []
        for _ in range(ROUNDS):
            helps.append(_wall(cli + ["--help"]))
            firsts.append(_wall(run))
    print(f"medians of {ROUNDS} rounds, fresh processes, wall time")
    print(f"help_s: {statistics.median(helps):.3f}")
    print(f"first_step_s: {statistics.median(firsts):.3f}")


if __name__ == "__main__":
    main()
