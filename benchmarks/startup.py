"""Start-up of the command line (issue 20): ``buscosim --help`` and a one-step ``buscosim run``.

Each in a fresh process, wall time, the median of 7 alternating rounds (a shared, noisy
machine). The one-step run (the default bus, 1 ms, CSV and sidecar written) bounds from above
the time to the first step: it also writes its outputs and exits. Prints ``help_s:`` (goal
<= 0.3) and ``first_step_s:`` (goal <= 0.8). Uses the FMUs in fmus/ (``buscosim build``), or builds them into a temporary folder.

The sandbox (issue 45), side by side in the same rounds: the one-step run and a 60 s run
(60 000 steps) with ``--sandbox on`` and ``off``: ``sandbox_added_ms:`` (the one-step run's
median difference; goal <= 20) and ``sandbox_step_ratio:`` (the 60 s runs' wall, on over off,
minus what the one-step difference explains, per step; goal: 1.00, nothing added to a step).

The whole process of a 60 s run at 1 ms of the default bus exported as SSP (Jacobi), side by
side with the C++ master ecos (pip ``ecospy``, where installed) on the same SSP, both writing
the same recorded columns as CSV: ``whole_run_60s_s:`` and ``whole_run_over_ecos:`` (issue 42's
goal: <= 1.0).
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


def _confinement_s(fmus, tmp) -> float:
    """What the sandbox adds to a supervised child: the policy, the scratch folder, Landlock,
    the filter, the listener's hand-over and the watcher, the median of alternating rounds
    of an empty child with and without it (one process: no start-up noise)."""
    from cosim.master import SandboxSettings, confinement_for, load_model_info, run_in_child
    infos = [load_model_info(fmus / "joint_A.fmu"), load_model_info(fmus / "vehicle.fmu")]
    named = list(zip(("joint", "vehicle"), infos))
    on, off = [], []
    for _ in range(3 * ROUNDS):
        t = time.perf_counter()
        confinement, _ = confinement_for(SandboxSettings("on"), infos, outputs=[tmp])
        assert run_in_child(lambda: 0, named, 0.0, 1e-3, confinement).exit_code == 0
        on.append(time.perf_counter() - t)
        t = time.perf_counter()
        assert run_in_child(lambda: 0, named, 0.0, 1e-3).exit_code == 0
        off.append(time.perf_counter() - t)
    return statistics.median(on) - statistics.median(off)


_ECOS = """
import sys, ecospy
ssp, out, ids = sys.argv[1], sys.argv[2], sys.argv[3].split(",")
sim = ecospy.EcosSimulation(step_size=1e-3, ssp_path=ssp)
sim.add_csv_writer(out, identifiers=ids)
assert sim.init(parameter_set="start_values")
sim.step_until(float(sys.argv[4]))
sim.terminate()
"""


def _versus_ecos(cli, fmus, tmp: Path) -> None:
    """Our whole 60 s run of the exported SSP against ecos's, alternating, medians."""
    import csv
    import zipfile
    try:
        import ecospy  # noqa: F401
    except (ImportError, OSError) as exc:        # not installed, or no libtbb.so.12
        print(f"whole_run_over_ecos: not measured (ecospy: {exc})")
        return
    ssp = tmp / "bus.ssp"
    subprocess.run(cli + ["run", "--quiet", "--joint", str(fmus / "joint_A.fmu"), "--vehicle",
                          str(fmus / "vehicle.fmu"), "--algorithm", "jacobi", "--dry-run",
                          "--gust-n", "0", "--param", "vehicle.theta0_rad=0.02",   # no event:
                          # ecos skips our events' annotation; an initial angle instead
                          "--export-ssp", str(ssp)], check=True, capture_output=True)
    with zipfile.ZipFile(ssp) as zf:
        zf.extractall(tmp / "ssp")
    stop = size(60, 2)                           # (quick: a smoke run of 2 s)
    ours = cli + ["run", "--quiet", "--system", str(ssp), "--stop-time", str(stop), "--out",
                  str(tmp / "ours.csv")]
    _wall(ours)                                  # the bytecode caches: not timed
    with open(tmp / "ours.csv", newline="") as fh:
        columns = next(csv.reader(fh))[1:]
    ecos = [sys.executable, "-c", _ECOS, str(tmp / "ssp"), str(tmp / "ecos.csv"),
            ",".join(c.replace(".", "::", 1) for c in columns), str(stop)]
    _wall(ecos)
    walls = {"ours": [], "ecos": []}
    for _ in range(ROUNDS):
        walls["ours"].append(_wall(ours))
        walls["ecos"].append(_wall(ecos))
    med = {k: statistics.median(v) for k, v in walls.items()}
    import pandas as pd
    a = pd.read_csv(tmp / "ours.csv")["vehicle.theta_rad"].to_numpy()
    b = pd.read_csv(tmp / "ecos.csv", skipinitialspace=True)["vehicle::theta_rad[REAL]"].to_numpy()
    print(f"the same run: max |θ_ours - θ_ecos| = {abs(a - b).max():.3g} rad of a "
          f"{abs(a).max():.3g} rad peak, {len(a)} and {len(b)} rows (ecos writes 6 decimals: "
          "its rounding)")
    print(f"whole_run_60s_s: {med['ours']:.3f} ({stop:g} s: buscosim run of the exported SSP, "
          f"{len(columns)} recorded columns as CSV)")
    print(f"whole_run_over_ecos: {med['ours'] / med['ecos']:.2f} (ecos {med['ecos']:.3f} s, "
          "the same SSP and columns, its own CSV writer, from Python)")


def main():
    cli = [sys.executable, "-m", "cosim.cli"]
    with tempfile.TemporaryDirectory() as tmp:
        fmus = fmu_folder(tmp)
        run = cli + ["run", "--quiet", "--joint", str(fmus / "joint_A.fmu"), "--vehicle",
                     str(fmus / "vehicle.fmu"), "--stop-time", "0.001", "--gust-n", "0",
                     "--out", str(Path(tmp) / "one.csv")]
        _wall(run)                    # bytecode caches and the core's build: not timed
        long = [a if a != "0.001" else str(size(60, 2)) for a in run]   # (quick: 2 s)
        helps, firsts, confined = [], [], {"on": [], "off": [], "on60": [], "off60": []}
        for _ in range(ROUNDS):
            helps.append(_wall(cli + ["--help"]))
            firsts.append(_wall(run))
            for mode in ("on", "off"):
                confined[mode].append(_wall(run + ["--sandbox", mode]))
                confined[mode + "60"].append(_wall(long + ["--sandbox", mode]))
        added = _confinement_s(fmus, Path(tmp))
        _versus_ecos(cli, fmus, Path(tmp))
    med = {k: statistics.median(v) for k, v in confined.items()}
    print(f"medians of {ROUNDS} rounds, fresh processes, wall time")
    print(f"help_s: {statistics.median(helps):.3f}")
    print(f"first_step_s: {statistics.median(firsts):.3f}")
    print(f"sandbox_added_ms: {added * 1e3:.1f} (a supervised child with and without the "
          f"sandbox, in one process; whole one-step runs: on {med['on']:.3f} s, off "
          f"{med['off']:.3f} s)")
    print(f"sandbox_step_ratio: {(med['on60'] - added) / med['off60']:.3f} (60 s runs: on "
          f"{med['on60']:.3f} s, off {med['off60']:.3f} s)")


if __name__ == "__main__":
    main()
