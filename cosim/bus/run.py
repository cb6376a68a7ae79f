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
from ..master.output import spec_as_dict, write_results
from ..master.ssp import import_ssp
from ..master.system import System, SystemSpec, load_system
from .plots import TracePlot
from .scenario import BUS_EVENTS
from .system import RunOptions, default_system


@dataclass
class RunOutcome:
    """A finished run: the master's result, the system, where the outputs went, notices."""

    result: RunResult
    system: System
    sidecar_path: Path | None = None
    notices: list = field(default_factory=list)

    @property
    def status(self) -> str:
        return self.result.status

    def data(self) -> dict:
        """Recorded columns (``time_s`` first) as numpy arrays."""
        return self.result.recorder.as_dict()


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


def run_system(system: System, csv_path=None, observers=(), plot_path=None, plot_title=None,
               notices=()) -> RunOutcome:
    """Run a validated system with the bus events; write the CSV + sidecar and the plot if asked.

    ``plot_title`` defaults to the CSV name and the run's status. ``notices``
    (e.g. of the joint binding) are kept with the run's own.
    """
    result = Execution(system, observers=observers, event_kinds=BUS_EVENTS).run()
    outcome = RunOutcome(result, system, notices=list(notices) + result.notices)
    if csv_path is not None:
        outcome.sidecar_path = write_results(result, system, csv_path,
                                             spec_as_dict(system.spec), versions())
    if plot_path is not None:
        title = plot_title or f"{Path(csv_path or 'run').name}: status {result.status}"
        TracePlot({"run": result.recorder.as_dict()}).save(plot_path, title)
    return outcome


def run_bus(opts: RunOptions, csv_path=None, observers=(), plot_path=None,
            plot_title=None) -> RunOutcome:
    """Co-simulate the default bus system of ``opts``; see :func:`run_system`."""
    spec, notices = default_system(opts)
    return run_system(System(spec), csv_path, observers, plot_path, plot_title, notices)
