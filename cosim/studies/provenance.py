"""Where a study's results come from: each FMU as given (path, sha256, GUID or instantiation
token, generation tool), joint maps and parameters, the vehicle FMU, the buscosim version, the
command line and the date — for reports, CSVs and ``inputs.json``, so that a supplier can
trace every number to the files it was computed from.
"""
from __future__ import annotations

import os
from pathlib import Path

from .._version import __version__
from ..bus.conventions import JointProblem, joint_problem
from ..master import atomic_write_text, invocation as master_invocation, json_text, load_model_info



def fmu_record(path) -> dict:
    """An FMU as given and what identifies its content."""
    info = load_model_info(path)
    return {"path": str(path), "sha256": info.sha256, "guid": info.guid,
            "generation_tool": info.generation_tool, "fmi_version": info.fmi_version,
            "model_name": info.model_name}


def invocation() -> dict:
    """The buscosim version, the command line and the UTC date (as in every sidecar)."""
    inv = master_invocation()
    return {"buscosim": __version__, "command": inv["command"], "date_utc": inv["created_utc"]}


def study_inputs(joints, vehicle_fmu) -> dict:
    """Every input of a comparison: each joint (label, FMU record, map, parameters), the
    vehicle FMU and the invocation."""
    return {"joints": [{"label": j.name, **fmu_record(j.fmu), "joint_map": j.joint_map,
                        "params": list(j.params)} for j in joints],
            "vehicle": fmu_record(vehicle_fmu), **invocation()}


def write_inputs(inputs: dict, out: Path) -> None:
    atomic_write_text(Path(out) / "inputs.json", json_text(inputs, indent=2) + "\n")


def relative(path, out) -> str:
    """``path`` relative to the output folder ``out`` when it lies inside, else as it is."""
    try:
        return os.path.relpath(Path(path).resolve(), Path(out).resolve()) \
            if Path(path).resolve().is_relative_to(Path(out).resolve()) else str(path)
    except (OSError, ValueError):
        return str(path)


def inputs_section(inputs: dict) -> list[str]:
    """The report's "Inputs" section (markdown lines)."""
    lines = ["## Inputs", "", "| design | FMU | sha256 | GUID / token | tool | joint map | "
             "parameters |", "|---|---|---|---|---|---|---|"]
    for j in inputs["joints"]:
        lines.append(f"| {j['label']} | `{j['path']}` | `{j['sha256'][:16]}…` | "
                     f"`{j['guid']}` | {j['generation_tool'] or '—'} | "
                     f"`{j['joint_map'] or '(none)'}` | "
                     f"{', '.join(j['params']) or '—'} |")
    v = inputs["vehicle"]
    return lines + ["", f"Vehicle FMU `{v['path']}` (sha256 `{v['sha256'][:16]}…`, "
                    f"{v['generation_tool'] or '—'}). buscosim {inputs['buscosim']}, "
                    f"{inputs['date_utc']}: `{inputs['command']}`. Everything: `inputs.json`.",
                    ""]


def torque_warnings(rows) -> list[JointProblem]:
    """The convention problem of each design in summary rows (its first identified load),
    each naming ``--joint-map-for LABEL``."""
    seen, out = set(), []
    for r in rows:
        if r["design"] in seen or r.get("c_eq_nms_per_rad") is None:
            continue
        seen.add(r["design"])
        found = joint_problem(r["design"], r["c_eq_nms_per_rad"], r["k_eq_nm_per_rad"],
                              r.get("joint_map") or "", f"--joint-map-for {r['design']}")
        if found:
            out.append(found)
    return out
