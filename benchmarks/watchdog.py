"""What the protections of an in-process run cost: the default bus (our native FMUs, in
process), 30 s at 1 ms, run side by side in one process, alternating, ``ROUNDS`` times:

- ``plain``: ``Execution.run()`` in the calling thread, nothing written;
- ``watched``: ``run(watch_s=60)``, the run in a thread of its own under the watchdog;
- ``watched+csv``: the same with the crash-consistent CSV stream (partial pair rewritten
  with every 4096 rows, synced at most every 0.5 s), as ``buscosim run`` does;
- ``csv-unsynced``: that stream without the partial sidecar and the syncs (the CSV only).

Prints the median CPU µs per step of each and, last, ``watched_over_plain: <ratio>`` and
``csv_over_watched: <ratio>`` and ``synced_over_unsynced_csv: <ratio>``. Needs a C compiler (builds our FMUs into a temp folder).
"""
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _bench import size

ROUNDS = size(5, 1)
STOP_S = size(30.0, 0.5)


def main() -> None:
    from cosim.bus.build import build_all
    from cosim.bus.scenario import BUS_EVENTS
    from cosim.bus.system import RunOptions, default_system
    from cosim.master.execution.execution import Execution
    from cosim.master.results.csv_stream import CsvStream
    from cosim.master.system.spec import System
    with tempfile.TemporaryDirectory() as tmp:
        build_all(Path(tmp) / "fmus")
        opts = RunOptions(joint_fmu=f"{tmp}/fmus/joint_A.fmu", vehicle_fmu=f"{tmp}/fmus/vehicle.fmu",
                          stop_s=STOP_S)
        system = System(default_system(opts)[0])
        steps = int(round(STOP_S / opts.step_s))

        def plain():
            Execution(system, event_kinds=BUS_EVENTS).run()

        def watched():
            Execution(system, event_kinds=BUS_EVENTS).run(watch_s=60.0)

        def with_csv():
            stream = CsvStream(Path(tmp) / "b.csv")
            Execution(system, observers=[stream], event_kinds=BUS_EVENTS).run(watch_s=60.0)
            stream.finish()
            stream.discard()
        def with_csv_unsynced():           # the stream of before: no partial sidecar, no sync
            original = CsvStream._sync
            CsvStream._sync = lambda self: self._fh.flush()
            try:
                with_csv()
            finally:
                CsvStream._sync = original
        cases = {"plain": plain, "watched": watched, "watched+csv": with_csv,
                 "csv-unsynced": with_csv_unsynced}
        times = {name: [] for name in cases}
        for _ in range(ROUNDS):
            for name, fn in cases.items():
                t0 = time.process_time()
                fn()
                times[name].append((time.process_time() - t0) / steps * 1e6)
    med = {name: statistics.median(v) for name, v in times.items()}
    for name, v in times.items():
        print(f"{name:12s} {med[name]:6.2f} µs/step (CPU; rounds: "
              + ", ".join(f"{x:.2f}" for x in v) + ")")
    print(f"watched_over_plain: {med['watched'] / med['plain']:.3f}")
    print(f"csv_over_watched: {med['watched+csv'] / med['watched']:.3f}")
    print(f"synced_over_unsynced_csv: {med['watched+csv'] / med['csv-unsynced']:.3f}")


if __name__ == "__main__":
    sys.exit(main())
