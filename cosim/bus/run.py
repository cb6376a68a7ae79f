"""One path for every bus co-simulation: system spec → System → Execution → CSV, sidecar, plot.

``buscosim run``, the demo, the comparison and the paper manoeuvres all run
through :func:`run_system` (a system file or the default bus system of
:func:`cosim.bus.system.default_system`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .._version import __version__
from ..master.execution import Execution, RunResult
from ..master.assign import variable_unit
from ..master.output import TraceTable, spec_as_dict, write_results
from ..master.ssp import import_ssp
from ..master.system import System, SystemSpec, load_system
from .plots import TracePlot
from .scenario import BUS_EVENTS
from .interface import JOINT, STANDARD_COLUMNS, standard_columns
from .system import RunOptions, default_system, joint_ports


@dataclass
class RunOutcome:
    """A finished run: the master's result, the system, the trace table, where it went."""

    result: RunResult
    system: System
    sidecar_path: Path | None = None
    notices: list = field(default_factory=list)
    table: TraceTable | None = None

    @property
    def status(self) -> str:
        return self.result.status

    def data(self) -> dict:
        """The CSV's columns (``time_s`` first) as numpy arrays."""
        if self.table is not None and self.table.columns is not None:
            return self.table.columns            # read column by column, on demand
        return self.result.recorder.as_dict()

    def write(self, csv_path, plot_path=None, plot_title=None) -> Path:
        """Write the CSV + sidecar (and the plot); return the sidecar's path."""
        self.sidecar_path = write_results(self.result, self.system, csv_path,
                                          spec_as_dict(self.system.spec), versions(), self.table)
        if plot_path is not None:
            title = plot_title or f"{Path(csv_path).name}: status {self.status}"
            TracePlot({"run": self.data()}).save(plot_path, title)
        return self.sidecar_path


def versions() -> dict:
    """Versions recorded in every sidecar besides the master's (fmpy, numpy, python)."""
    return {"buscosim": __version__}


def system_from_file(path, step_s: float = 1e-3) -> SystemSpec:
    """A system TOML file, or an SSP 1.0 file (``.ssp``, run at ``step_s``)."""
    if Path(path).suffix.lower() == ".ssp":
        return import_ssp(path, step_s)
    return load_system(path)


def validate(system: System) -> None:
    """Every check a run makes before instantiating anything (events included), for --dry-run."""
    Execution(system, event_kinds=BUS_EVENTS)


def execute(system: System, observers=(), notices=()) -> RunOutcome:
    """Run a validated system with the bus events; nothing is written yet."""
    result = Execution(system, observers=observers, event_kinds=BUS_EVENTS).run()
    return RunOutcome(result, system, notices=list(notices) + result.notices)


def run_system(system: System, csv_path=None, observers=(), plot_path=None, plot_title=None,
               notices=()) -> RunOutcome:
    """Run a validated system; write the CSV + sidecar and the plot if asked.

    ``plot_title`` defaults to the CSV name and the run's status. ``notices``
    (e.g. of the joint binding) are kept with the run's own.
    """
    outcome = execute(system, observers, notices)
    if csv_path is not None:
        outcome.write(csv_path, plot_path, plot_title)
    return outcome


def bus_table(outcome: RunOutcome, opts: RunOptions, units_row: bool = False) -> TraceTable:
    """The bus CSV's columns: the recorded ones plus the standard joint columns, with units."""
    data = outcome.result.recorder.as_dict()
    derived, sources = standard_columns(list(data), joint_ports(opts))
    columns = data.with_derived(derived)
    units = {"time_s": "s"}
    for label in columns:
        inst, _, var = label.partition(".")
        info = outcome.system.infos.get(inst)
        if info is not None and var in info.variables:
            units[label] = variable_unit(info.variables[var])
            sources.setdefault(label, f"FMU variable {label}")
    units.update({f"{JOINT}.{k}": u for k, u in STANDARD_COLUMNS.items()})
    return TraceTable(columns, units, sources, units_row)


def run_bus(opts: RunOptions, csv_path=None, observers=(), plot_path=None, plot_title=None,
            units_row: bool = False) -> RunOutcome:
    """Co-simulate the default bus system of ``opts``; the CSV carries the standard columns."""
    spec, notices = default_system(opts)
    outcome = execute(System(spec), observers, notices)
    outcome.table = bus_table(outcome, opts, units_row)
    if csv_path is not None:
        outcome.write(csv_path, plot_path, plot_title)
    return outcome
