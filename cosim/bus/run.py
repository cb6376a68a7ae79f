"""One path for every bus co-simulation: system spec → System → Execution → CSV, sidecar, plot.

``buscosim run``, the demo, the comparison and the paper manoeuvres all run
through :func:`run_system` (a system file or the default bus system of
:func:`cosim.bus.system.default_system`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from .._version import __version__
from ..master import (
    CsvStream, DEFAULT_TIMEOUT_S, Execution, RunResult, System, SystemSpec, TraceTable,
    import_ssp, is_parquet, load_system, spec_as_dict, variable_unit, write_results)
from .plots import TracePlot
from .scenario import BUS_EVENTS
from .interface import JOINT, STANDARD_COLUMNS, standard_columns
from .system import RunOptions, bus_spec


@dataclass
class RunOutcome:
    """A finished run: the master's result, the system, the trace table, where it went."""

    result: RunResult
    system: System
    sidecar_path: Path | None = None
    notices: list = field(default_factory=list)
    table: TraceTable | None = None
    stream: CsvStream | None = None
    #: a bus run's verdict (:class:`cosim.analysis.verdict.Verdict`, None: not judged), its
    #: word and sentence as ``buscosim run`` says them, and the joint's convention check
    #: (:class:`cosim.bus.conventions.JointProblem` or None); set by
    #: :func:`cosim.analysis.verdict_run.run_with_verdict`
    verdict: object = None
    word: str | None = None
    sentence: str | None = None
    joint_check: object = None

    @property
    def status(self) -> str:
        return self.result.status

    @property
    def frame(self):
        """The trace as a pandas DataFrame (``time_s`` first); each column's unit in
        ``frame.attrs["units"]``."""
        import pandas as pd
        frame = pd.DataFrame({k: v for k, v in self.data().items()})
        frame.attrs["units"] = dict(self.table.units) if self.table is not None else {}
        return frame

    def _repr_html_(self) -> str:
        """A notebook's summary: status, the verdict's word, σ and f, the joint check."""
        import html
        v = self.verdict
        rows = [("status", self.status), ("verdict", self.sentence or self.word or "—")]
        if v is not None and v.growth_rate_per_s is not None:
            rows.append(("σ [1/s]", f"{v.growth_rate_per_s:+.4f}"))
            if v.frequency_hz:
                rows.append(("f [Hz]", f"{v.frequency_hz:.4f}"))
        if self.joint_check is not None:
            rows.append(("joint check", self.joint_check.text))
        if self.result.reason:
            rows.append(("reason", self.result.reason))
        if self.sidecar_path is not None:
            rows.append(("sidecar", str(self.sidecar_path)))
        cells = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                        f"<td style='text-align:left'>{html.escape(str(x))}</td></tr>"
                        for k, x in rows)
        return f"<table>{cells}</table>"

    def data(self) -> dict:
        """The CSV's columns (``time_s`` first) as numpy arrays."""
        if self.table is not None and self.table.columns is not None:
            return self.table.columns            # read column by column, on demand
        return self.result.recorder.as_dict()

    def write(self, csv_path, plot_path=None, plot_title=None) -> Path:
        """Write the CSV + sidecar (and the plot); return the sidecar's path.

        A CSV streamed during the run to the same path is completed, not written again.
        """
        stream = self.stream if self.stream is not None and \
            Path(self.stream.path) == Path(csv_path) else None
        self.stream = None
        self.sidecar_path = write_results(self.result, self.system, csv_path,
                                          spec_as_dict(self.system.spec), versions(), self.table,
                                          stream)
        if plot_path is not None:
            title = plot_title or f"{Path(csv_path).name}: status {self.status}"
            sources = self.table.sources if self.table is not None else {}
            TracePlot({"run": self.data()}, sources).save(plot_path, title)
        return self.sidecar_path


@dataclass(frozen=True)
class RunPlan:
    """A bus run described once (:func:`plan_bus`): its options, the joint bound to the
    standard interface (``ports``), the System loaded and validated and its Execution (the
    start notices known). Executed once by :func:`execute_bus` — also in a supervised child,
    which the fork hands it down to: nothing is bound, loaded or planned again."""

    opts: RunOptions
    system: System
    ports: dict
    notices: tuple
    execution: Execution


def plan_bus(opts: RunOptions) -> RunPlan:
    """The plan of the default bus run of ``opts`` (every problem raised here, before it runs)."""
    spec, notices, ports = bus_spec(opts)
    system = System(spec)
    return RunPlan(opts, system, ports, tuple(notices),
                   Execution(system, event_kinds=BUS_EVENTS))


def versions() -> dict:
    """Versions recorded in every sidecar besides the master's (fmpy, numpy, python)."""
    return {"buscosim": __version__}


def system_from_file(path) -> SystemSpec:
    """A system TOML file, or an SSP 1.0 file (``.ssp``, or a bare ``.ssd`` beside its FMUs;
    the step from its annotations, else 1 ms, said in the system's notes)."""
    if Path(path).suffix.lower() in (".ssp", ".ssd"):
        return import_ssp(path)
    return load_system(path)


def validate(system: System) -> list[str]:
    """Every check a run makes before instantiating anything (events included), for --dry-run;
    the notices the run would give before its first step."""
    return Execution(system, event_kinds=BUS_EVENTS).start_notices()


def execute(system: System, observers=(), notices=(), execution=None) -> RunOutcome:
    """Run a validated system with the bus events (on ``execution``, the system's planned
    one, if given); nothing is written yet."""
    timeout_s = system.spec.experiment.step_timeout_s
    if execution is None:
        execution = Execution(system, observers=observers, event_kinds=BUS_EVENTS)
    else:
        execution.extra_observers.extend(observers)
    result = execution.run(watch_s=DEFAULT_TIMEOUT_S if timeout_s is None else timeout_s)
    return RunOutcome(result, system, notices=list(notices) + result.notices)


def run_system(system: System, csv_path=None, observers=(), plot_path=None, plot_title=None,
               notices=()) -> RunOutcome:
    """Run a validated system; write the CSV + sidecar and the plot if asked.

    ``plot_title`` defaults to the CSV name and the run's status. ``notices``
    (e.g. of the joint binding) are kept with the run's own.
    """
    outcome = execute_system(system, csv_path, observers, notices)
    if csv_path is not None:
        outcome.write(csv_path, plot_path, plot_title)
    return outcome


def execute_system(system: System, csv_path=None, observers=(), notices=()) -> RunOutcome:
    """Run a validated system, its CSV streamed while it runs (completed by
    :meth:`RunOutcome.write`); every recorded column's unit and source in the table."""
    table = system_table(system)
    stream = CsvStream(csv_path, table.units) if csv_path is not None and \
        not is_parquet(csv_path) else None
    try:                          # the CSV is written while the run records (fast Ctrl-C)
        outcome = execute(system, list(observers) + ([stream] if stream else []),
                          list(notices) + (stream.notices if stream else []))
    except BaseException:
        if stream is not None:
            stream.discard()
        raise
    outcome.table, outcome.stream = table, stream
    return outcome


def system_table(system: System) -> TraceTable:
    """Units and sources of a system's recorded columns (the FMUs' declared units)."""
    units, sources = {"time_s": "s"}, {}
    for label in system.recorded():
        inst, _, var = label.partition(".")
        info = system.infos.get(inst)
        if info is not None and var in info.variables:
            units[label] = variable_unit(info.variables[var])
            sources[label] = f"FMU variable {label}"
    return TraceTable(None, units, sources)


def bus_table(system: System, ports: dict, units_row: bool = False) -> tuple:
    """The bus CSV's derived standard joint columns and every column's unit and source
    (known before the run; ``ports``: the joint's): (TraceTable without columns,
    {label: (recorded, scale)})."""
    labels = ["time_s"] + system.recorded()
    derived, sources = standard_columns(labels, ports)
    units = {"time_s": "s"}
    for label in labels + list(derived):
        inst, _, var = label.partition(".")
        info = system.infos.get(inst)
        if info is not None and var in info.variables:
            units[label] = variable_unit(info.variables[var])
            sources.setdefault(label, f"FMU variable {label}")
    units.update({f"{JOINT}.{k}": u for k, u in STANDARD_COLUMNS.items()})
    return TraceTable(None, units, sources, units_row), derived


def execute_bus(opts: RunOptions, csv_path=None, observers=(), units_row: bool = False,
                plan: RunPlan | None = None):
    """Run the default bus system of ``opts`` (``plan``: its plan, made before; else made
    here); the CSV (if a path is given) is written while it runs and completed by
    :meth:`RunOutcome.write`."""
    plan = plan or plan_bus(opts)
    system = plan.system
    table, derived = bus_table(system, plan.ports, units_row)
    stream = CsvStream(csv_path, table.units, units_row, derived) \
        if csv_path and not is_parquet(csv_path) else None
    try:
        outcome = execute(system, list(observers) + ([stream] if stream else []),
                          list(plan.notices) + (stream.notices if stream else []),
                          plan.execution)
    except BaseException:
        if stream is not None:
            stream.discard()
        raise
    outcome.table = dataclasses.replace(
        table, columns=outcome.result.recorder.as_dict().with_derived(derived))
    outcome.stream = stream
    return outcome


def run_bus(opts: RunOptions, csv_path=None, observers=(), plot_path=None, plot_title=None,
            units_row: bool = False) -> RunOutcome:
    """Co-simulate the default bus system of ``opts``; the CSV carries the standard columns."""
    outcome = execute_bus(opts, csv_path, observers, units_row)
    if csv_path is not None:
        outcome.write(csv_path, plot_path, plot_title)
    return outcome
