"""µs per 1 ms communication step of each joint design: physics alone and FMU through fmpy.

Both are measured side by side in one run on the same sinusoid (1 Hz, 2°).
Last line: ``worst_us_per_step: <n>`` (worst FMU figure). Goal <= 20 µs.
"""
import math
import sys
import time

from cosim.bus.build import build_all
from cosim.bus.jointdrive import JointDriver
from joint_model import HydraulicJoint, shipped_designs

N_STEPS = 3000
DT = 1e-3
AMP, W = math.radians(2.0), 2 * math.pi


def _inputs(k):
    t = k * DT
    return AMP * math.sin(W * t), AMP * W * math.cos(W * t)


def physics_us(name):
    j = HydraulicJoint(name)
    j.reset(0.0, 12.0)
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        th, s = _inputs(k)
        j.step(th, s, 12.0, DT)
    return (time.perf_counter() - t0) / N_STEPS * 1e6


def fmu_us(path):
    d = JointDriver(path)
    d.start(0.0, 12.0)
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        th, s = _inputs(k)
        d.step(th, s, 12.0, DT)
    el = (time.perf_counter() - t0) / N_STEPS * 1e6
    d.close()
    return el


def main(out_dir="fmus"):
    from cosim.master.isolation import run_cases
    build_all(out_dir)
    worst = 0.0
    names = shipped_designs() + ["linear"]
    # each FMU in a fresh process, one at a time (PythonFMU binaries: once per process)
    fmu_times = run_cases(fmu_us, [f"{out_dir}/joint_{n}.fmu" for n in names], jobs=1)
    print(f"{'design':8s} {'physics us/step':>16s} {'fmu us/step':>12s} {'fmu/physics':>12s}")
    for name, fmu in zip(names, fmu_times):
        phys = physics_us(name) if name != "linear" else float("nan")
        worst = max(worst, fmu)
        print(f"{name:8s} {phys:16.1f} {fmu:12.1f} {fmu / phys:12.2f}")
    print(f"worst_us_per_step: {worst:.1f}")


if __name__ == "__main__":
    main(*sys.argv[1:])
