"""``buscosim diff``: a run's trace against a reference trace, signal by signal, in a tube.

Signals are matched by column name. Where both files give a unit, the run's values are
converted to the reference's unit; units of different quantities are a configuration
error. A reference signal that the run lacks fails the comparison (it is named). A run
column the reference lacks is only named.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..master import ConfigError, unit_conversion
from .traces import Trace
from .tube import SignalDiff, Tolerance, common_span, judge, signal_tube


@dataclass(frozen=True)
class TraceDiff:
    """The comparison of two traces: one :class:`SignalDiff` per compared signal."""

    reference: Trace
    run: Trace
    tolerance: Tolerance
    signals: tuple
    missing: tuple          # in the reference, not in the run: a failure
    extra: tuple            # in the run only: named
    converted: tuple        # (signal, run unit, reference unit)
    tubes: dict = field(default_factory=dict, repr=False, compare=False)  # name -> Tube

    @property
    def passed(self) -> bool:
        return not self.missing and all(s.passed for s in self.signals)

    @property
    def failed(self) -> tuple:
        return tuple(s for s in self.signals if not s.passed)

    def as_dict(self) -> dict:
        tol = self.tolerance
        return {"reference": str(self.reference.path), "run": str(self.run.path),
                "tolerance": {"rel": tol.rel, "abs": tol.abs, "dt_s": tol.dt_s},
                "result": "pass" if self.passed else "fail",
                "signals": [s.as_dict() for s in self.signals]
                + [{"signal": m, "result": "missing"} for m in self.missing],
                "only_in_run": list(self.extra),
                "converted": [{"signal": s, "from": a, "to": b} for s, a, b in self.converted]}


def check_tolerance(tol: Tolerance) -> None:
    """Every bad field named at once."""
    problems = [f"{name} = {value!r} must be a finite number ≥ 0"
                for name, value in (("--rel", tol.rel), ("--abs", tol.abs), ("--dt", tol.dt_s))
                if not (value >= 0 and value < float("inf"))]
    if tol.rel == 0 and tol.abs == 0 and not problems:
        problems.append("--rel and --abs are both 0: the tube has no width; give one of them")
    if problems:
        raise ConfigError("diff: " + "; ".join(problems))


def diff_traces(ref: Trace, run: Trace, tol: Tolerance, signals=None) -> TraceDiff:
    """Compare ``run`` against ``ref``. ``signals``: names to compare (default: every
    reference signal); a name in neither file is a :class:`ConfigError`."""
    check_tolerance(tol)
    if common_span(ref.time_s, run.time_s) is None:
        raise ConfigError(f"diff: {ref.path} ({ref.time_s[0]:g} … {ref.time_s[-1]:g} s) and "
                          f"{run.path} ({run.time_s[0]:g} … {run.time_s[-1]:g} s) share no "
                          "time span")
    names = list(ref.columns) if signals is None else list(signals)
    unknown = [n for n in names if n not in ref.columns and n not in run.columns]
    if unknown:
        raise ConfigError(f"diff --signals: {', '.join(unknown)} in neither {ref.path} nor "
                          f"{run.path}; their columns: {', '.join(ref.columns)}")
    missing = tuple(n for n in names if n not in run.columns)
    extra = tuple(n for n in run.columns if n not in ref.columns) if signals is None else ()
    results, converted, tubes = [], [], {}
    for name in names:
        if name not in run.columns or name not in ref.columns:
            continue
        y_run, change = _in_reference_unit(name, ref, run)
        if change:
            converted.append(change)
        tubes[name] = signal_tube(name, (ref.time_s, ref.columns[name]), (run.time_s, y_run),
                                  tol)
        results.append(judge(name, ref.units.get(name, ""), tubes[name]))
    return TraceDiff(ref, run, tol, tuple(results), missing, extra, tuple(converted), tubes)


def _in_reference_unit(name: str, ref: Trace, run: Trace):
    """The run's column in the reference's unit, and (name, from, to) if converted."""
    a, b = run.units.get(name, ""), ref.units.get(name, "")
    y = run.columns[name]
    if not a or not b or a == b:
        return y, None
    try:
        scale, offset = unit_conversion(f"{a}->{b}")
    except ConfigError as exc:
        raise ConfigError(f"diff: signal '{name}' is in {a} in {run.path} and in {b} in "
                          f"{ref.path}: {str(exc).split(': ', 1)[-1]}; compare only the "
                          "others with --signals") from None
    return y * scale + offset, (name, a, b)
