"""A general FMI co-simulation master: it knows no bus and imports nothing else of cosim.

FMI 2.0 and 3.0, Co-Simulation and Model Exchange, in this process or isolated in worker
processes. The master is a house of rooms over a small base; an arrow means "may import":

==============  ====================================================  ====================
room            what it holds                                         imports
==============  ====================================================  ====================
(base)          :mod:`.errors`, :mod:`.files` (atomic writes),        nothing of ours
                :mod:`.procstat` (what /proc says of a process)
``model/``      one FMU file before any instance: the archive, its    base
                model info, units, type families, PythonFMU's rules
``slaves/``     one FMU instance behind one contract                  model, base
                (:class:`.slaves.contract.Slave`): FMI 2.0, FMI 3.0,
                Model Exchange, the isolated slave and its worker,
                one factory
``system/``     what is connected: the system spec, connections,      model, base
                parameter assignments, SSP import and export
``execution/``  running a system: execution, algorithm, instances,    slaves, system,
                manipulators, observers, session, watchdog, the       model, base
                compiled stepping core, the pool of case processes
``results/``    the files a run writes: CSV pair, CSV stream, Parquet execution, system,
                                                                      model, base
``sandbox/``    confining a process that runs FMUs (Landlock,         base
                seccomp, the parent's watcher of refusals)
``supervision/`` a run's process watched, guarded and finished        every room
==============  ====================================================  ====================

Other layers import only the names below (``from cosim.master import Execution``), which
are loaded on first use so that ``import cosim.master`` stays light (the CLI imports it
before its signal handlers are in place); what only a command's process needs (the crash
guard, a dead child's post-mortem, the stop request, the FMU log sink) is
:mod:`cosim.master.process`, which only the CLI imports. ``tests/cosim/master/test_public_api.py``
freezes both lists; ``tests/test_layers.py`` holds the arrows.
"""
from __future__ import annotations

from .lazy import lazy_getattr

#: public name -> (module below cosim.master, attribute there)
_EXPORTS = {
    # base
    **{name: ("errors", name) for name in (
        "CosimError", "ConfigError", "FmuFileError", "UnsupportedFmuError",
        "SystemStructureError", "ModelError", "OutputError", "TerminationRequested",
        "BuscosimWarning")},
    "atomic_path": ("files", "atomic_path"),
    "atomic_write_text": ("files", "atomic_write_text"),
    "ensure_dir": ("files", "ensure_dir"),
    "json_text": ("files", "json_text"),
    "running": ("procstat", "running"),
    "warnings_in": ("execution.symptoms", "warnings_in"),
    "group_members": ("procstat", "group_members"),
    # model
    "ModelInfo": ("model.info", "ModelInfo"),
    "Variable": ("model.info", "Variable"),
    "load_model_info": ("model.info", "load_model_info"),
    "extracted": ("model.archive", "extracted"),
    "parse_quantity": ("model.units", "parse_quantity"),
    "parse_change": ("model.units", "parse_change"),
    "parse_range": ("model.units", "parse_range"),
    "unit_definition": ("model.units", "unit_definition"),
    "unit_conversion": ("model.units", "unit_conversion"),
    "exit_process": ("model.pythonfmu_rules", "exit_process"),
    # slaves
    "Slave": ("slaves.contract", "Slave"),
    "built_by_us": ("slaves.factory", "built_by_us"),
    "STEP_RESULTS": ("slaves.contract", "STEP_RESULTS"),
    "STATUS": ("slaves.base", "STATUS"),
    "make_slave": ("slaves.factory", "make_slave"),
    "slave_factory": ("slaves.factory", "slave_factory"),
    "start_value_setter": ("slaves.fmi2", "start_value_setter"),
    "DEFAULT_TIMEOUT_S": ("slaves.isolated", "DEFAULT_TIMEOUT_S"),
    # system
    "Connection": ("system.spec", "Connection"),
    "Event": ("system.spec", "Event"),
    "Experiment": ("system.spec", "Experiment"),
    "SystemSpec": ("system.spec", "SystemSpec"),
    "System": ("system.spec", "System"),
    "load_system": ("system.toml_file", "load_system"),
    "cannot_run_here": ("model.library", "cannot_run_here"),
    "compile_sources": ("model.compile", "compile_sources"),
    "fmu_platforms": ("model.library", "fmu_platforms"),
    "read_toml": ("system.toml_file", "read_toml"),
    "n_steps": ("system.spec", "n_steps"),
    "Assignment": ("system.assignments", "Assignment"),
    "convert": ("system.assignments", "convert"),
    "name_problems": ("system.assignments", "name_problems"),
    "parse_assignment": ("system.assignments", "parse_assignment"),
    "split_assignment": ("system.assignments", "split_assignment"),
    "typed_values": ("system.assignments", "typed_values"),
    "variable_unit": ("system.assignments", "variable_unit"),
    "import_ssp": ("system.ssp", "import_ssp"),
    "export_ssp": ("system.ssp", "export_ssp"),
    "EVENTS_ANNOTATION": ("system.ssp", "EVENTS_ANNOTATION"),
    # execution
    "Execution": ("execution.execution", "Execution"),
    "RunResult": ("execution.execution", "RunResult"),
    "loop_cpu_total": ("execution.cpu", "loop_cpu_total"),
    "stop_waits": ("execution.interrupt", "stop_waits"),
    "Session": ("execution.session", "Session"),
    "GENERIC_EVENTS": ("execution.manipulators", "GENERIC_EVENTS"),
    "Pulse": ("execution.manipulators", "Pulse"),
    "Sine": ("execution.manipulators", "Sine"),
    "StepChange": ("execution.manipulators", "StepChange"),
    "Observer": ("execution.observers", "Observer"),
    "ProgressObserver": ("execution.observers", "ProgressObserver"),
    "drive_for": ("execution.core.drive", "drive_for"),
    "needs_fresh_process": ("execution.case_pool", "needs_fresh_process"),
    "run_in_child": ("supervision.supervisor", "run_in_child"),
    "crash_guarded": ("supervision.crash_guard", "guarded"),
    "CRASH_SIGNAL_SLOT": ("supervision.crash_guard", "SIGNAL_SLOT"),
    "recover_crashes": ("execution.core.loop", "recover_crashes"),
    "cache_dir": ("clib", "cache_dir"),
    "remove_extractions": ("model.archive", "remove_extractions"),
    "adopt_inherited_extractions": ("model.archive", "adopt_inherited_extractions"),
    "die_with_parent": ("procstat", "die_with_parent"),
    "warm_up": ("supervision.supervisor", "warm_up"),
    "confinement_for": ("supervision.supervisor", "confinement_for"),
    "SandboxSettings": ("sandbox.policy", "SandboxSettings"),
    "sandbox_unavailable": ("sandbox.confine", "unavailable"),
    "sandbox_mode_of": ("sandbox.confine", "mode_of"),
    "is_sandbox_refusal": ("sandbox.watch", "is_refusal"),
    "SANDBOX_POSSIBLE_CAUSE": ("sandbox.confine", "POSSIBLE_CAUSE"),
    "run_cases": ("execution.case_pool", "run_cases"),
    # results
    "TraceTable": ("results.trace", "TraceTable"),
    "supervised": ("arena", "supervised"),
    "write_results": ("results.trace", "write_results"),
    "check_outputs": ("results.trace", "check_outputs"),
    "csv_row": ("results.trace", "csv_row"),
    "spec_as_dict": ("results.trace", "spec_as_dict"),
    "invocation": ("results.trace", "invocation"),
    "CsvStream": ("results.csv_stream", "CsvStream"),
    "is_parquet": ("results.parquet", "is_parquet"),
    "finish_dead_pair": ("supervision.dead_run", "finish_dead_pair"),
}

__all__ = sorted(_EXPORTS)


__getattr__ = lazy_getattr(__name__, globals(), _EXPORTS)


def __dir__():
    return sorted(set(globals()) | set(__all__))
