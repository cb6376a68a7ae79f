"""The main job of the Quick start: build the FMUs, co-simulate the default bus, map, claims."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.cases import build_case, family
from ..analysis.maps import Family, MapGrid, compute, plot, write_csv
from ..bus.build import build_all
from ..analysis.verdict_run import RunOutputs, run_with_verdict
from ..bus.scenario import GUST_AT_S, GUST_FORCE_N
from ..bus.system import RunOptions
from ..master import (
    ProgressObserver, atomic_write_text, ensure_dir, needs_fresh_process, run_cases)
from .claims import evaluate_claims, format_claims

DEMO_STOP_S = RunOptions().stop_s          # the same run as `buscosim run`


@dataclass(frozen=True)
class DemoResult:
    """What the demo wrote, the status of its co-simulation ('ok', 'failed', …) and its
    verdict in words (as `buscosim run` prints it; also in traces.json and traces.png)."""

    fmus: list
    status: str
    reason: str
    files: dict
    verdict: str = ""


def _cosimulation(job) -> tuple[str, str, str]:
    """The default run (in a child process for PythonFMU FMUs, see cosim.master.model.pythonfmu_rules)."""
    fmus, out, progress = job
    opts = RunOptions(joint_fmu=f"{fmus}/joint_A.fmu", vehicle_fmu=f"{fmus}/vehicle.fmu",
                      stop_s=DEMO_STOP_S)
    observers = [ProgressObserver(progress, int(round(DEMO_STOP_S / opts.step_s)), 2.0)] \
        if progress else []     # (the progress callback is picklable for a child process)
    outputs = RunOutputs(Path(out) / "traces.csv", Path(out) / "traces.png",
                         f"empty bus, 40 km/h, joint design A, {GUST_FORCE_N:g} N gust at "
                         f"{GUST_AT_S:g} s")
    bus = run_with_verdict(opts, outputs, observers)
    return bus.outcome.status, bus.outcome.result.reason, bus.sentence


def run_demo(fmus_dir, out_dir, built=None, progress=None) -> DemoResult:
    """Build the FMUs into ``fmus_dir``; write traces, a stability map and the claims to ``out_dir``.

    ``built(path)`` is called for each FMU built; ``progress(fraction, elapsed_s)``
    during the co-simulation (it must be picklable: a module-level function).
    """
    out = ensure_dir(out_dir)
    paths = build_all(fmus_dir, progress=built)
    fresh = needs_fresh_process([Path(fmus_dir) / "joint_A.fmu", Path(fmus_dir) / "vehicle.fmu"])
    (res,) = run_cases(_cosimulation, [(str(fmus_dir), str(out), progress)], jobs=1, fresh=fresh)
    status, reason, verdict = ("failed", str(res), "") if isinstance(res, Exception) else res
    base = build_case("empty", "1e4", "0")
    fam = Family(*family(base, "k=0,1e4,2e4,3e4,4e4"), highlight="0")
    result = compute(fam, MapGrid.from_ranges(), base)
    write_csv([result], out / "stability_thresholds.csv")
    plot(result, out / "stability_map.png", "empty bus, c = 1e4 N m s/rad, k varied (Fig. 15a)")
    atomic_write_text(out / "paper_claims.txt", format_claims(evaluate_claims()) + "\n")
    files = {name: out / name for name in ("traces.csv", "traces.png", "stability_map.png",
                                           "stability_thresholds.csv", "paper_claims.txt")}
    return DemoResult(paths, status, reason, files, verdict)
