"""The paper's simulated manoeuvres (Figs. 17–19) co-simulated with the linear joint FMU.

Straight-ahead running, a 1000 N lateral gust on the trailer for 0.2 s at 5 s,
then free motion. The verdict (stable / unstable, oscillatory or not, growth rate,
frequency) comes from the θ(t) trace, and is set beside the linear model's.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.verdict import describe, verdict
from ..bus.interface import VEHICLE_THETA
from ..bus.plots import TracePlot
from ..bus.run import run_bus
from ..bus.scenario import GUST_AT_S, GUST_DURATION_S, GUST_FORCE_N, verdict_start_s
from ..bus.system import RunOptions
from ..master import (atomic_write_text, ensure_dir, json_text, needs_fresh_process,
                      parse_quantity, run_cases)
from .claims import MANOEUVRES, manoeuvre_verdict
from ..bus.metrics import GROWTH_RATE

STOP_S = 35.0


@dataclass(frozen=True)
class ManoeuvreCase:
    name: str
    text: str
    load: str
    v_kmh: float
    c: float
    k: float
    fmu_dir: str
    out_dir: str


def run_one(case: ManoeuvreCase) -> dict:
    """Co-simulate one case (in its own process); return its verdict and files."""
    opts = RunOptions(joint_fmu=f"{case.fmu_dir}/joint_linear.fmu",
                      vehicle_fmu=f"{case.fmu_dir}/vehicle.fmu", load=case.load,
                      speed_mps=case.v_kmh / 3.6, stop_s=STOP_S, gust_at_s=GUST_AT_S,
                      params=(f"joint.c_nms_per_rad={case.c}", f"joint.k_nm_per_rad={case.k}"))
    csv_path = Path(case.out_dir) / f"{case.name}.csv"
    result = run_bus(opts, csv_path).result
    data = result.recorder.as_dict()
    v = verdict(data["time_s"], data[VEHICLE_THETA], t_from=verdict_start_s(GUST_AT_S))
    TracePlot({case.name: data}).save(Path(case.out_dir) / f"{case.name}.png",
                                      f"{case.text}\nverdict: {describe(v)}")
    return {"name": case.name, "status": result.status, "verdict": v.word, "mode": v.mode,
            GROWTH_RATE.name: v.growth_rate_per_s, "frequency_hz": v.frequency_hz,
            "description": describe(v), "csv": str(csv_path)}


def run_all(fmu_dir, out_dir, jobs: int | None = None, progress=None) -> list[dict]:
    """Run the three cases in parallel processes; write ``verdicts.json`` and ``verdicts.txt``."""
    out = ensure_dir(out_dir)
    cases = [ManoeuvreCase(f"fig{17 + i}", text, load, v, parse_quantity(c, "N*m*s/rad", "c"),
                           parse_quantity(k, "N*m/rad", "k"), str(fmu_dir), str(out))
             for i, (text, load, v, c, k) in enumerate(MANOEUVRES)]
    fresh = needs_fresh_process([Path(fmu_dir) / "joint_linear.fmu", Path(fmu_dir) / "vehicle.fmu"])
    results = run_cases(run_one, cases, jobs, progress, fresh=fresh)
    rows, lines = [], ["Paper manoeuvres (Figs. 17-19), co-simulation with the linear joint FMU",
                       f"gust {GUST_FORCE_N:g} N for {GUST_DURATION_S:g} s at {GUST_AT_S} s; verdict "
                       f"from theta(t) after {verdict_start_s(GUST_AT_S)} s; the linear model's least-stable eigenvalue beside it", ""]
    for case, res in zip(cases, results):
        lin, ev = manoeuvre_verdict(case.load, case.v_kmh, case.c, case.k)
        if isinstance(res, Exception):
            res = {"name": case.name, "status": "failed", "verdict": "error", "description": str(res)}
        lead = ev[0]
        res.update(text=case.text, linear_verdict="stable" if lin == "stable" else "unstable",
                   linear_mode="oscillatory" if abs(lead.imag) > 1e-9 else "non-oscillatory",
                   linear_eigenvalue=[float(ev[0].real), float(ev[0].imag)])
        rows.append(res)
        lines.append(f"{case.name}: {case.text}")
        lines.append(f"    co-simulation: {res['description']}")
        lines.append(f"    linear model:  {res['linear_verdict']} ({res['linear_mode']}), eigenvalue {ev[0].real:+.4f} {ev[0].imag:+.4f}j 1/s")
    atomic_write_text(out / "verdicts.json", json_text(rows, indent=2) + "\n")
    atomic_write_text(out / "verdicts.txt", "\n".join(lines) + "\n")
    return rows
