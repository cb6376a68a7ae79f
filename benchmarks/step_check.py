"""What a step check costs (issue 35): the same ``buscosim run`` with and without it.

The default bus (joint A, empty, 40 km/h, gust at 5 s), 60 s at 1 ms, each command in a fresh
process, alternating rounds, the fastest counts (a shared, noisy machine). ``--step-check``
runs the case again at 0.5 ms (twice the steps, no files): the extra run costs twice the
first's stepping, so the whole command costs about 3× without start-up and writing, less with
them. Prints ``step_check_cost:`` (wall time with / without; goal <= 3.5).
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import fmu_folder, size

STOP_S, ROUNDS = size(60.0, 6.0), size(3, 1)


def _command_s(args) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cosim.cli", "run", *args], check=True,
                   capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        fmus = fmu_folder(tmp)
        common = ["--joint", str(fmus / "joint_A.fmu"), "--vehicle", str(fmus / "vehicle.fmu"),
                  "--stop-time", str(STOP_S), "--quiet"]
        plain, checked = [], []
        for _ in range(ROUNDS):
            plain.append(_command_s(common + ["--out", str(Path(tmp) / "a.csv")]))
            checked.append(_command_s(common + ["--out", str(Path(tmp) / "b.csv"),
                                                "--step-check"]))
    print(f"buscosim run, {STOP_S:g} s: {min(plain):.2f} s, with --step-check "
          f"{min(checked):.2f} s (fastest of {ROUNDS})")
    print(f"step_check_cost: {min(checked) / min(plain):.2f}")


if __name__ == "__main__":
    main()
