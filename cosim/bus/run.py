"""One path for every co-simulation: a :class:`RunPlan` (made once) → :func:`execute_plan` →
CSV, sidecar, plot (:meth:`RunOutcome.write`).

``buscosim run`` (the default bus or a system file), the Python API, the demo, the studies'
cases and the paper manoeuvres all run through :func:`execute_plan`; the verdict and the
checks of a bus run are added by :mod:`cosim.analysis.verdict_run` before the one write.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from .._version import __version__
from ..master import (
    CsvStream, DEFAULT_TIMEOUT_S, Execution, RunResult, System, SystemSpec, TraceTable,
    import_ssp, is_parquet, load_system, spec_as_dict, stop_waits, variable_unit,
    write_results)
from .metrics import GROWTH_RATE
from .plots import TracePlot
from .scenario import BUS_EVENTS
from .interface import JOINT, STANDARD_COLUMNS, standard_columns
from .system import RunOptions, bus_spec


@dataclass(repr=False)
class RunOutcome:
    """A finished run: the master's result, the system, the trace table, where it went."""

    result: RunResult
    system: System
    sidecar_path: Path | None = None
    notices: list = field(default_factory=list)
    table: TraceTable | None = None
    stream: CsvStream | None = None
    #: a bus run's verdict (:class:`cosim.analysis.verdict.Verdict`, None: not judged), its
    #: word and sentence as ``buscosim run`` says them, the joint's convention check
    #: (:class:`cosim.bus.conventions.JointProblem` or None) and the step check; set by
    #: :func:`cosim.analysis.verdict_run.run_with_verdict`
    verdict: object = None
    word: str | None = None
    sentence: str | None = None
    joint_check: object = None
    #: the step check made before the sidecar was written
    #: (:class:`cosim.analysis.step_check.StepCheck`; None: none asked or none possible)
    step_check: object = None
    #: the plot written with the run's files (None: none)
    plot_path: Path | None = None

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

    def __repr__(self) -> str:
        """What a print() or a console shows: the status, the verdict's sentence, the files
        (the system, the trace and the notices are in the attributes)."""
        where = f", sidecar={str(self.sidecar_path)!r}" if self.sidecar_path is not None else ""
        return (f"RunOutcome(status={self.status!r}, word={self.word!r}, "
                f"sentence={self.sentence or self.result.reason!r}{where})")

    def _repr_html_(self) -> str:
        """A notebook's summary: status, the verdict, σ and f, the joint and step checks,
        and the run's plot."""
        import html
        v = self.verdict
        rows = [("status", self.status), ("verdict", self.sentence or self.word or "—")]
        if v is not None and v.growth_rate_per_s is not None:
            rows.append((f"{GROWTH_RATE.symbol} [{GROWTH_RATE.unit}]",
                         f"{v.growth_rate_per_s:+.4f}"))
            if v.frequency_hz:
                rows.append(("f [Hz]", f"{v.frequency_hz:.4f}"))
        if self.joint_check is not None:
            rows.append(("joint check", self.joint_check.text))
        if self.step_check is not None:
            rows.append(("step check", self.step_check.sentence()))
        if self.result.reason:
            rows.append(("reason", self.result.reason))
        if self.sidecar_path is not None:
            rows.append(("sidecar", str(self.sidecar_path)))
        cells = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                        f"<td style='text-align:left'>{html.escape(str(x))}</td></tr>"
                        for k, x in rows)
        return f"<table>{cells}</table>" + self._plot_html()

    def _plot_html(self) -> str:
        """The run's plot as an inline PNG: the one written with its files, else drawn now
        (the same panels; nothing when the run recorded fewer than two rows)."""
        import base64
        if self.plot_path is not None and Path(self.plot_path).is_file():
            png = Path(self.plot_path).read_bytes()
        else:
            data = self.data()
            if len(data.get("time_s", ())) < 2:
                return ""
            import os
            import tempfile
            fd, tmp = tempfile.mkstemp(prefix="buscosim_repr_", suffix=".png")
            os.close(fd)
            try:
                sources = self.table.sources if self.table is not None else {}
                TracePlot({"run": data}, sources).save(tmp, self.sentence or self.status)
                png = Path(tmp).read_bytes()
            finally:
                os.unlink(tmp)
        return (f"<img alt='the run' style='max-width:720px' src='data:image/png;base64,"
                f"{base64.b64encode(png).decode('ascii')}'>")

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
            self.plot_path = Path(plot_path)
        return self.sidecar_path


@dataclass(frozen=True)
class RunPlan:
    """A run described once: the System loaded and validated, its Execution (the start
    notices known), and for a bus run (:func:`plan_bus`) its options and the joint bound to
    the standard interface (``ports``); a system file's run (:func:`plan_system`) has
    neither. Executed once by :func:`execute_plan` — also in a supervised child, which the
    fork hands it down to: nothing is bound, loaded or planned again."""

    system: System
    notices: tuple
    execution: Execution
    opts: RunOptions | None = None
    ports: dict | None = None


def plan_bus(opts: RunOptions) -> RunPlan:
    """The plan of the default bus run of ``opts`` (every problem raised here, before it runs)."""
    spec, notices, ports = bus_spec(opts)
    return plan_system(System(spec), notices, opts, ports)


def plan_system(system: System, notices=(), opts: RunOptions | None = None,
                ports: dict | None = None) -> RunPlan:
    """The plan of a validated system (a system file's; ``opts``, ``ports``: a bus run's)."""
    return RunPlan(system, tuple(notices), Execution(system, event_kinds=BUS_EVENTS), opts,
                   ports)


def versions() -> dict:
    """Versions recorded in every sidecar besides the master's (fmpy, numpy, python)."""
    return {"buscosim": __version__}


def system_from_file(path) -> SystemSpec:
    """A system TOML file, or an SSP 1.0 file (``.ssp``, or a bare ``.ssd`` beside its FMUs;
    the step from its annotations, else 1 ms, said in the system's notes)."""
    if Path(path).suffix.lower() in (".ssp", ".ssd"):
        return import_ssp(path)
    return load_system(path)


def execute_plan(plan: RunPlan, csv_path=None, observers=(),
                 units_row: bool = False) -> RunOutcome:
    """Run a plan; the CSV (if a path is given) is written while it runs (a fast Ctrl-C
    loses nothing) and completed by :meth:`RunOutcome.write`; every column's unit and
    source in the outcome's table, a bus run's standard joint columns among them."""
    system = plan.system
    table, derived = trace_table(system, plan.ports, units_row)
    stream = CsvStream(csv_path, table.units, units_row, derived) \
        if csv_path and not is_parquet(csv_path) else None
    timeout_s = system.spec.experiment.step_timeout_s
    plan.execution.extra_observers.extend(list(observers) + ([stream] if stream else []))
    try:
        result = plan.execution.run(watch_s=DEFAULT_TIMEOUT_S if timeout_s is None
                                    else timeout_s)
    except BaseException:
        if stream is not None:
            stream.discard()
        raise
    notices = list(plan.notices) + (stream.notices if stream else []) + result.notices
    table = dataclasses.replace(table, columns=result.recorder.as_dict().with_derived(derived))
    return RunOutcome(result, system, notices=notices, table=table, stream=stream)


def trace_table(system: System, ports: dict | None = None, units_row: bool = False) -> tuple:
    """Every recorded column's unit and source (the FMUs' declared units), known before the
    run, and a bus run's derived standard joint columns (``ports``: the joint's; None: a
    system file, none): (TraceTable without columns, {label: (recorded, scale)})."""
    labels = ["time_s"] + system.recorded()
    derived, sources = standard_columns(labels, ports) if ports is not None else ({}, {})
    units = {"time_s": "s"}
    for label in labels + list(derived):
        inst, _, var = label.partition(".")
        info = system.infos.get(inst)
        if info is not None and var in info.variables:
            units[label] = variable_unit(info.variables[var])
            sources.setdefault(label, f"FMU variable {label}")
    if ports is not None:
        units.update({f"{JOINT}.{k}": u for k, u in STANDARD_COLUMNS.items()})
    return TraceTable(None, units, sources, units_row), derived


def run_plan(plan: RunPlan, csv_path=None, observers=(), plot_path=None,
             plot_title=None) -> RunOutcome:
    """Run a plan; write the CSV + sidecar and the plot if asked (``plot_title`` defaults to
    the CSV name and the run's status)."""
    with stop_waits():      # a signal waits until the run's files are written whole
        outcome = execute_plan(plan, csv_path, observers)
        if csv_path is not None:
            outcome.write(csv_path, plot_path, plot_title)
    return outcome


def run_system(system: System, csv_path=None, observers=(), plot_path=None, plot_title=None,
               notices=()) -> RunOutcome:
    """Run a validated system file's system (``notices``: kept with the run's own)."""
    return run_plan(plan_system(system, notices), csv_path, observers, plot_path, plot_title)


def run_bus(opts: RunOptions, csv_path=None, observers=(), plot_path=None,
            plot_title=None) -> RunOutcome:
    """Co-simulate the default bus system of ``opts``; the CSV carries the standard columns."""
    return run_plan(plan_bus(opts), csv_path, observers, plot_path, plot_title)
