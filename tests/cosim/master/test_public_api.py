"""cosim.master's public API: the names other layers may import, loaded on first use.

The list is frozen here on purpose: a name added to or removed from the API is a
decision, made in this file and in ``cosim/master/__init__.py`` together.
"""
import subprocess
import sys

import pytest

import cosim.master as master

API = {
    "Assignment", "ConfigError", "Connection", "CosimError", "CsvStream",
    "DEFAULT_TIMEOUT_S", "EVENTS_ANNOTATION", "Event", "Execution", "Experiment",
    "FmuFileError", "GENERIC_EVENTS", "ModelError", "ModelInfo",
    "Observer", "OutputError", "ProgressObserver", "Pulse", "RunResult", "STATUS", "STEP_RESULTS", "Session", "Sine", "Slave",
    "StepChange", "System", "SystemSpec", "SystemStructureError", "TerminationRequested",
    "TraceTable", "UnsupportedFmuError", "Variable", "atomic_path",
    "atomic_write_text", "cache_dir", "cannot_run_here", "check_outputs", "compile_sources", "convert", "csv_row", "drive_for", "ensure_dir",
    "exit_process", "export_ssp", "extracted", "finish_dead_pair", "fmu_platforms", "import_ssp", "invocation", "is_parquet",
    "json_text",
    "load_model_info", "load_system", "make_slave", "n_steps", "name_problems",
    "needs_fresh_process", "parse_assignment", "parse_change", "parse_quantity",
    "parse_range", "read_toml", "remove_extractions", "run_cases", "run_in_child", "running", "slave_factory", "spec_as_dict",
    "split_assignment", "built_by_us", "supervised", "BuscosimWarning", "start_value_setter", "typed_values", "unit_conversion", "unit_definition", "warm_up",
    "variable_unit", "write_results", "group_members", "warnings_in",
    "SandboxSettings", "confinement_for",     "sandbox_mode_of", "sandbox_unavailable", "is_sandbox_refusal", "SANDBOX_POSSIBLE_CAUSE",
    "loop_cpu_total", "adopt_inherited_extractions", "die_with_parent",
    # a finished run's verdict and files made whole before a signal ends the command
    "stop_waits",
    # the guard of an in-process run: the CLI's --isolate never and the API's isolate="never"
    "crash_guarded", "CRASH_SIGNAL_SLOT",
    # the API's isolate="never": a crash in the core's stepping fails the run, not the caller
    "recover_crashes",
}


#: what only a command's process needs (cosim.master.process; only the CLI imports it)
PROCESS = {"ACCEPT_ENV", "send_fmu_log_to", "request_stop", "stop_requested", "clear_stop_request", "abandoned_calls", "ChildEnd", "call_in_arena", "crash_state"}


def test_the_public_names_are_the_frozen_list():
    assert set(master.__all__) == API
    from cosim.master import process
    assert set(process.__all__) == PROCESS and not PROCESS & API
    for name in PROCESS:
        assert getattr(process, name) is not None


@pytest.mark.parametrize("name", sorted(API))
def test_every_public_name_resolves(name):
    value = getattr(master, name)
    assert value is not None
    assert name in dir(master)


def test_an_unknown_name_is_an_attribute_error_naming_it():
    with pytest.raises(AttributeError, match="'no_such_name'"):
        master.no_such_name            # noqa: B018
    with pytest.raises(ImportError):
        exec("from cosim.master import no_such_name", {})


def test_importing_the_master_loads_no_room():
    """``import cosim.master`` stays light: the CLI imports it before its signal handlers."""
    code = ("import sys, cosim.master; "
            "print(sorted(m for m in sys.modules if m.startswith('cosim.master.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "['cosim.master.lazy']"      # the loader of the names, nothing else
