"""A bus run with its verdict: ``buscosim run`` of the default bus system.

The verdict comes from θ(t) after the gust (the linear regime: the window ends at
|θ| = 1° for a growing motion): stable with its decay rate, unstable with growth rate
and frequency, jackknifed at t (the vehicle FMU ended the run), or undetermined.
"""
from __future__ import annotations

from pathlib import Path

import dataclasses
import math
from dataclasses import dataclass

from ..bus.interface import VEHICLE_THETA
from ..bus.run import RunOutcome, execute_bus
from ..bus.scenario import VERDICT_DELAY_S, verdict_start_s
from ..bus.system import RunOptions
from .verdict import Verdict, run_words, verdict

LINEAR_LIMIT_RAD = math.radians(1.0)


@dataclass(frozen=True)
class BusRun:
    """A finished bus run and what it says."""

    outcome: RunOutcome
    verdict: Verdict | None
    word: str                  # stable, unstable, jackknifed, undetermined, failed
    sentence: str


def judge(outcome: RunOutcome, opts: RunOptions) -> tuple[Verdict | None, str, str]:
    """The verdict of a finished run of ``opts`` and its words."""
    res = outcome.result
    v = None
    t_from = verdict_start_s(opts.gust_at_s)
    if opts.gust_n and opts.stop_s > t_from + VERDICT_DELAY_S and res.status in ("ok", "terminated"):
        data = outcome.data()
        v = verdict(data["time_s"], data[VEHICLE_THETA], t_from, amplitude_limit=LINEAR_LIMIT_RAD)
    word, sentence = run_words(res.status, res.reason, v, res.failed_at_s)
    return v, word, sentence


def run_with_verdict(opts: RunOptions, csv_path=None, observers=(), plot_path=None,
                     plot_title=None, units_row: bool = False) -> BusRun:
    """Co-simulate the default bus, judge θ(t), write CSV + sidecar (with the verdict) and plot."""
    outcome = execute_bus(opts, csv_path, observers, units_row)
    v, word, sentence = judge(outcome, opts)
    outcome.table = dataclasses.replace(outcome.table, extra={"verdict": {
        "word": word, "sentence": sentence, "mode": v.mode if v else None,
        "marginal": v.marginal if v else None,
        "growth_rate_per_s": v.growth_rate_per_s if v else None,
        "frequency_hz": v.frequency_hz if v else None}})
    if csv_path is not None:         # the plot says the verdict too
        title = f"{plot_title or Path(csv_path).name}\nverdict: {sentence}"
        outcome.write(csv_path, plot_path, title)
    return BusRun(outcome, v, word, sentence)
