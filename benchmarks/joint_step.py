"""µs per 1 ms communication step of each joint design: native FMU, PythonFMU FMU, physics.

Side by side in one run on the same sinusoid (1 Hz, 2°). An FMU step is timed through the
master's hot path (the prebound ctypes calls an Instance makes per step: fmi2SetReal of the
inputs, fmi2DoStep, fmi2GetReal of the outputs). PythonFMU FMUs run in a fresh process each
(one instance per process). Last lines: ``worst_native_us_per_step: <n>`` (goal <= 5) and
``speedup_vs_pythonfmu: <n>`` (worst hydraulic design of each backend, goal >= 20; the smallest
per-design ratio beside it).
"""
import math
import sys
import tempfile
import time

from _bench import size
from cosim.bus.build import build_all
from cosim.master.slaves.fmi2 import Fmi2Slave
from cosim.master.model.info import load_model_info
from cosim.master.execution.case_pool import run_cases
from joint_model import HydraulicJoint, shipped_designs

N_STEPS = size(3000, 300)
DT = 1e-3
AMP, W = math.radians(2.0), 2 * math.pi
INPUTS = ("theta_rad", "theta_dot_radps", "speed_mps")
OUTPUTS = ("torque_nm", "p_x_pa", "p_y_pa", "power_dissipated_w", "energy_dissipated_j")


def _inputs(k):
    t = k * DT
    return AMP * math.sin(W * t), AMP * W * math.cos(W * t), 12.0


def physics_us(name):
    j = HydraulicJoint(name)
    j.reset(0.0, 12.0)
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        th, s, v = _inputs(k)
        j.step(th, s, v, DT)
    return (time.perf_counter() - t0) / N_STEPS * 1e6


def fmu_us(path):
    """µs per step through the master's hot path (set inputs, doStep, get outputs)."""
    info = load_model_info(path)
    slave = Fmi2Slave(info, "joint")
    slave.setup(0.0)
    slave.enter_initialization()
    slave.exit_initialization()
    write = slave.real_writer([info.variables[n].value_reference for n in INPUTS])
    read = slave.real_reader([info.variables[n].value_reference for n in OUTPUTS])
    step = slave.stepper()
    inputs = [_inputs(k) for k in range(N_STEPS)]
    blocks = []                  # the best of six blocks: the machine is shared and noisy
    for b in range(6):
        t0 = time.perf_counter()
        for k in range(b * N_STEPS // 6, (b + 1) * N_STEPS // 6):
            write(inputs[k])
            step(k * DT, DT)
            read()
        blocks.append((time.perf_counter() - t0) / (N_STEPS // 6) * 1e6)
    slave.close()
    return min(blocks)


def main():
    names = shipped_designs() + ["linear"]
    with tempfile.TemporaryDirectory() as nat, tempfile.TemporaryDirectory() as py:
        build_all(nat)
        build_all(py, backend="pythonfmu")
        native, python = [float("inf")] * len(names), [float("inf")] * len(names)
        for _ in range(size(2, 1)):        # interleaved repeats, best of each (as master_overhead)
            native = [min(a, fmu_us(f"{nat}/joint_{n}.fmu")) for a, n in zip(native, names)]
            python = [min(a, b) for a, b in zip(python, run_cases(
                fmu_us, [f"{py}/joint_{n}.fmu" for n in names], jobs=1))]
    print(f"{'design':8s} {'physics':>9s} {'pythonfmu':>10s} {'native':>8s} {'speedup':>8s}"
          "   (us per 1 ms step)")
    ratios = []
    for name, n_us, p_us in zip(names, native, python):
        phys = physics_us(name) if name != "linear" else float("nan")
        ratios.append(p_us / n_us)
        print(f"{name:8s} {phys:9.1f} {p_us:10.1f} {n_us:8.2f} {ratios[-1]:8.1f}")
    hydraulic = slice(0, len(names) - 1)
    print(f"linear joint: {ratios[-1]:.1f}x (its physics is a few multiplications; the native "
          "step is the ctypes cost of three calls)")
    print(f"worst_native_us_per_step: {max(native):.2f}")
    print(f"speedup_vs_pythonfmu: {max(python[hydraulic]) / max(native[hydraulic]):.1f} "
          f"(worst hydraulic design vs worst; per design min {min(ratios[hydraulic]):.1f})")


if __name__ == "__main__":
    main(*sys.argv[1:])
