"""Wall time to identify c, k at one frequency for each design, through fmpy.

Each design is identified (from trim, 0.1°, at the empty bus's critical-mode frequency
at 40 km/h: about 0.18 Hz, 5 periods at 1 ms) in its own process, one at a time.
Last line: ``worst_seconds_per_frequency: <n>``.
"""
import sys
import time

from _bench import size


def _one(fmu):
    from cosim.analysis.identify import identify
    from cosim.bus.jointdrive import JointDriver
    from cosim.analysis.linearize import settle
    f = float(sys.argv[2]) if len(sys.argv) > 2 else size(0.185, 2.0)
    with JointDriver(fmu) as drv:
        settle(drv, 40 / 3.6)
        t = time.perf_counter()
        res = identify(drv, f, speed_mps=40 / 3.6)
        return time.perf_counter() - t, res.c_nms_per_rad, res.k_nm_per_rad, f


def main(out_dir="fmus"):
    from cosim.bus.build import build_all
    from cosim.master.execution.case_pool import run_cases
    from joint_model import shipped_designs
    build_all(out_dir)
    names = size(shipped_designs() + ["linear"], ["linear"])
    results = run_cases(_one, [f"{out_dir}/joint_{n}.fmu" for n in names], jobs=1)
    worst = 0.0
    for name, res in zip(names, results):
        if isinstance(res, Exception):
            print(f"{name:8s} failed: {res}")
            continue
        secs, c, k, f = res
        worst = max(worst, secs)
        print(f"{name:8s} {secs:6.2f} s at {f:.3g} Hz  (c = {c:.4g} N m s/rad, k = {k:.4g} N m/rad)")
    print(f"worst_seconds_per_frequency: {worst:.2f}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
