"""Real-time factor of the default scenario of ``buscosim run`` (30 s at 1 ms, joint A, gust).

Builds the FMUs into a temporary folder, then times the co-simulation itself and the
whole command (start-up, validation, writing the CSV) in a fresh process.
Last line: ``realtime_factor: <n>`` (simulated seconds per wall-clock second of the run).
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STOP_S = 30.0


def main():
    from cosim.bus.build import build_all
    from cosim.bus.scenario import BUS_EVENTS
    from cosim.bus.system import RunOptions, default_system
    from cosim.master.execution import Execution
    from cosim.master.system import System
    with tempfile.TemporaryDirectory() as tmp:
        build_all(tmp)
        opts = RunOptions(joint_fmu=f"{tmp}/joint_A.fmu", vehicle_fmu=f"{tmp}/vehicle.fmu",
                          stop_s=STOP_S)
        spec, _ = default_system(opts)
        system = System(spec)
        run_s = float("inf")
        for _ in range(3):           # best of three (shared, noisy machine)
            t = time.perf_counter()
            result = Execution(system, event_kinds=BUS_EVENTS).run()
            run_s = min(run_s, time.perf_counter() - t)
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--joint",
                        opts.joint_fmu, "--vehicle", opts.vehicle_fmu, "--stop-time", str(STOP_S),
                        "--out", str(Path(tmp) / "t.csv")], check=True, capture_output=True)
        cmd_s = time.perf_counter() - t
    print(f"co-simulation {STOP_S:g} s at 1 ms: {run_s:.2f} s wall, status {result.status}, "
          f"{run_s / result.steps_done * 1e6:.1f} us/step")
    print(f"whole command (fresh process, incl. start-up and CSV): {cmd_s:.2f} s "
          f"-> {STOP_S / cmd_s:.1f}x real time")
    print(f"realtime_factor: {STOP_S / run_s:.1f}")


if __name__ == "__main__":
    main()
