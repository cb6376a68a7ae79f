"""Sweep engine scaling: the same 16-point gust sweep on 1 and 2 local workers, and the
per-point overhead of the engine on an analysis that does nothing.

Side by side in one run. The times include starting the workers (measured alone with a
one-point no-op sweep and subtracted). Last lines: ``per_point_overhead_ms: <n>`` (goal <= 20)
and ``efficiency: <t1 / (2 t2)>`` (goal >= 0.8 with native FMUs).
"""
import sys
import tempfile
import time
from pathlib import Path

from _bench import size
from cosim.bus.build import build_all
from cosim.studies.sweep import Engine, run_sweep
from cosim.studies.sweep.file import load_sweep

STOP_S = size(120.0, 2.0)
NOOP_SPEEDS, GUST_SPEEDS = size(100, 4), size(8, 1)


def _sweep(tmp, fmus, analysis, n_speeds, joints=("A", "B")):
    speeds = ", ".join(str(20 + 5 * i) for i in range(n_speeds))
    body = (f'[sweep]\nanalysis = "{analysis}"\nvehicle_fmu = "{fmus}/vehicle.fmu"\n'
            + (f"stop_s = {STOP_S}\n" if analysis == "gust" else "")
            + "[axes]\njoint = [" + ", ".join(f'"{fmus}/joint_{j}.fmu"' for j in joints)
            + f"]\nspeed_kmh = [{speeds}]\n")
    path = Path(tmp) / f"{analysis}_{n_speeds}.toml"
    path.write_text(body)
    return load_sweep(path)


def _time(spec, out, workers):
    t0 = time.perf_counter()
    counts = run_sweep(spec, out, Engine(workers=workers, fresh=True))
    assert counts["failed"] == 0, counts
    return time.perf_counter() - t0


def main():
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(tmp) / "fmus"
        build_all(fmus)
        startup = min(_time(_sweep(tmp, fmus, "noop", 1, ("A",)), Path(tmp) / "s", w)
                      for w in (2, 2))
        noop = _sweep(tmp, fmus, "noop", NOOP_SPEEDS)         # 2 joints x speeds
        t_noop = _time(noop, Path(tmp) / "n", 2)
        gust = _sweep(tmp, fmus, "gust", GUST_SPEEDS)
        t1 = _time(gust, Path(tmp) / "g1", 1) - startup
        t2 = _time(gust, Path(tmp) / "g2", 2) - startup
    overhead = (t_noop - startup) / len(noop.points) * 1e3
    print(f"workers start + teardown: {startup:.2f} s")
    print(f"no-op sweep, {len(noop.points)} points on 2 workers: {t_noop:.2f} s")
    print(f"gust sweep, {len(gust.points)} points x {STOP_S:g} s: 1 worker {t1:.2f} s, "
          f"2 workers {t2:.2f} s (cluster start subtracted)")
    print(f"per_point_overhead_ms: {overhead:.1f}")
    print(f"efficiency: {t1 / (2 * t2):.2f}")


if __name__ == "__main__":
    main(*sys.argv[1:])
