"""Real-time factors of the default scenario of ``buscosim run`` (joint A, gust at 5 s, 1 ms).

Builds the FMUs into a temporary folder, then times, side by side in alternating rounds (the
fastest counts: a shared, noisy machine): the co-simulation itself, 30 s in this process
with recording, on the compiled core and on the Python loop; and the whole command for a 60 s
run in a fresh process (start-up, validation, the run, the CSV and its sidecar).
Prints ``realtime_factor:`` (the core, goal >= 300), ``realtime_factor_python:``,
``command_realtime_factor:`` (goal >= 60) and ``command_realtime_factor_python:``.
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench import size

STOP_S, COMMAND_STOP_S, ROUNDS = size(30.0, 0.5), size(60.0, 0.5), size(3, 1)


def main():
    from cosim.bus.build import build_joint, build_vehicle
    from cosim.bus.scenario import BUS_EVENTS
    from cosim.bus.system import RunOptions, default_system
    from cosim.master.execution.execution import Execution
    from cosim.master.system.spec import System
    with tempfile.TemporaryDirectory() as tmp:
        joint, vehicle = build_joint("A", tmp), build_vehicle(tmp)
        run_s = {"core": float("inf"), "python": float("inf")}
        cmd_s = dict(run_s)
        for _ in range(ROUNDS):
            for engine in ("core", "python"):
                spec, _ = default_system(RunOptions(joint_fmu=str(joint), vehicle_fmu=str(vehicle),
                                                    stop_s=STOP_S, engine=engine))
                system = System(spec)
                t = time.perf_counter()
                result = Execution(system, event_kinds=BUS_EVENTS).run()
                run_s[engine] = min(run_s[engine], time.perf_counter() - t)
                assert result.status == "ok" and result.engine == engine, result.notices
                t = time.perf_counter()
                subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--joint",
                                str(joint), "--vehicle", str(vehicle), "--stop-time",
                                str(COMMAND_STOP_S), "--engine", engine,
                                "--out", str(Path(tmp) / f"{engine}.csv")],
                               check=True, capture_output=True)
                cmd_s[engine] = min(cmd_s[engine], time.perf_counter() - t)
        same = (Path(tmp) / "core.csv").read_bytes() == (Path(tmp) / "python.csv").read_bytes()
    for engine in ("core", "python"):
        print(f"{engine:6s}: co-simulation {STOP_S:g} s at 1 ms {run_s[engine]:.3f} s wall "
              f"({run_s[engine] / STOP_S * 1e3:.2f} us/step); whole command, {COMMAND_STOP_S:g} s "
              f"run: {cmd_s[engine]:.2f} s")
    print(f"the two commands' CSVs are byte for byte the same: {same}")
    print(f"realtime_factor: {STOP_S / run_s['core']:.1f}")
    print(f"realtime_factor_python: {STOP_S / run_s['python']:.1f}")
    print(f"command_realtime_factor: {COMMAND_STOP_S / cmd_s['core']:.1f}")
    print(f"command_realtime_factor_python: {COMMAND_STOP_S / cmd_s['python']:.1f}")


if __name__ == "__main__":
    main()
