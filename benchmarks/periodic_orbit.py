"""Time to find the periodic orbits at one speed (issue 14 goal: one orbit in <= 10 s).

Native FMUs, in this process: the linear joint (c = 5000 N m s/rad, k = 20000 N m/rad, magic
tyres) and hydraulic design A, both 0.3 km/h below their critical speed where an unstable
cycle exists. Each line: the setup (instantiate, settle, save straight running), the search
over the default grid of 12 kicks with Brent refinement and the multiplier, the number of
kicks and the orbit found. Last line: ``worst_orbit_s: <n>`` (goal <= 10).
"""
import sys
import tempfile
import time
from pathlib import Path

from _bench import size
from cosim.analysis.cases import build_case
from cosim.analysis.periodic import Shooter, find_orbits, gust_grid
from cosim.analysis.stability import critical_speed
from cosim.bus.build import build_all
from cosim.bus.system import RunOptions
from cosim.studies.case import Joint
from cosim.studies.postcritical import GRID, PostcriticalStudy, hopf_of


#: the kicks of a quick run (gust_grid's low, high, count)
QUICK_GRID = (2, 1e4, 1e5)


class Counting(Shooter):
    kicks = 0

    def kick(self, *a, **kw):
        Counting.kicks += 1
        return super().kick(*a, **kw)


def _one(fmus: Path, joint: str, params: tuple, v_kmh: float) -> float:
    opts = RunOptions(joint_fmu=str(fmus / joint), vehicle_fmu=str(fmus / "vehicle.fmu"),
                      speed_mps=v_kmh / 3.6, params=params)
    Counting.kicks = 0
    t0 = time.perf_counter()
    with Counting(opts) as sh:
        t1 = time.perf_counter()
        orbits, _ = find_orbits(sh, gust_grid(*size(GRID, QUICK_GRID)))
    t2 = time.perf_counter()
    found = ", ".join(f"{o.amplitude_deg:.3g} deg, T = {o.period_s:.4g} s, multiplier "
                      f"{o.floquet:.4g}" for o in orbits) or "none"
    print(f"{joint} at {v_kmh:.2f} km/h: setup {t1 - t0:.2f} s, search {t2 - t1:.2f} s "
          f"({Counting.kicks} kicks, {(t2 - t1) / Counting.kicks * 1e3:.0f} ms each): {found}")
    return t2 - t0


def main():
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp) / "fmus"
        build_all(fmus)
        vc_lin = critical_speed(build_case("empty", 5000, 20000)).v_crit_kmh
        lin = ("joint.c_nms_per_rad=5000", "joint.k_nm_per_rad=20000", "vehicle.tyre=magic")
        times = [_one(fmus, "joint_linear.fmu", lin, vc_lin - 0.3)]
        if not size(False, True):              # quick: the linear joint only
            hopf = hopf_of(PostcriticalStudy(Joint("joint_A", str(fmus / "joint_A.fmu")),
                                             vehicle_fmu=str(fmus / "vehicle.fmu")))
            times.append(_one(fmus, "joint_A.fmu", (), hopf["v_crit_kmh"] - 0.3))
    print(f"worst_orbit_s: {max(times):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
