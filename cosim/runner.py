"""The default bus system (vehicle + joint), and writing a run's traces, sidecar and plot."""
from __future__ import annotations

import dataclasses
import io
import json
import platform
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__
from .errors import ConfigError
from .jointdrive import OPTIONAL_INPUTS, OPTIONAL_OUTPUTS, bind_joint, parse_joint_map
from .fmu import load_model_info
from .output import atomic_path, atomic_write_text
from .system import Connection, Event, Experiment, SystemSpec

VEHICLE_RECORD = ("theta_rad", "theta_dot_radps", "speed_mps", "v_mps", "yaw_rate_radps",
                  "trailer_yaw_rate_radps", "psi_rad", "x_m", "y_m", "ay_front_mps2",
                  "ay_trailer_mps2", "alpha1_rad", "alpha2_rad", "alpha3_rad", "fy1_n", "fy2_n",
                  "fy3_n", "traction_n", "gust_force_n")


@dataclass(frozen=True)
class RunOptions:
    """Options of ``buscosim run`` without ``--system`` (SI units)."""

    joint_fmu: str = "fmus/joint_A.fmu"
    vehicle_fmu: str = "fmus/vehicle.fmu"
    joint_map: str = ""
    load: str = "empty"
    speed_mps: float = 40 / 3.6
    stop_s: float = 60.0
    step_s: float = 1e-3
    gust_n: float = 1000.0
    gust_at_s: float = 5.0
    gust_duration_s: float = 0.2
    params: tuple = ()            # ("joint.c_nms_per_rad=5e3", ...)
    algorithm: str = "gauss-seidel"
    extrapolate: bool = False


def parse_value(text: str):
    """Number if it reads as one, else the string (e.g. a load case)."""
    try:
        return float(text)
    except ValueError:
        return text


def default_system(opts: RunOptions) -> tuple[SystemSpec, list[str]]:
    """Vehicle + joint system; returns (spec, notices about skipped optional joint variables)."""
    joint_info = load_model_info(opts.joint_fmu)
    ports, notices = bind_joint(joint_info, parse_joint_map(opts.joint_map))
    # the joint builds its own path from θ_k, s_k: never extrapolate those (cosim.algorithm)
    conns = [Connection(f"vehicle.{std}", f"joint.{ports[std].variable}", 1.0 / ports[std].scale,
                        extrapolate=False)
             for std in ("theta_rad", "theta_dot_radps") + OPTIONAL_INPUTS if std in ports]
    torque = ports["torque_nm"]
    conns.append(Connection(f"joint.{torque.variable}", "vehicle.joint_torque_nm", torque.scale))
    starts = {"vehicle": {"load_case": opts.load, "speed0_mps": opts.speed_mps}, "joint": {}}
    for item in opts.params:
        ref, sep, value = str(item).partition("=")
        inst, dot, name = ref.strip().partition(".")
        if not sep or not dot or inst not in starts:
            raise ConfigError(f"--param {item!r}: expected vehicle.NAME=VALUE or joint.NAME=VALUE")
        starts[inst][name.strip()] = parse_value(value.strip())
    record = [f"vehicle.{v}" for v in VEHICLE_RECORD]
    record += [f"joint.{ports[s].variable}" for s in ("torque_nm",) + OPTIONAL_OUTPUTS if s in ports]
    spec = SystemSpec(
        components={"vehicle": (opts.vehicle_fmu, starts["vehicle"]),
                    "joint": (opts.joint_fmu, starts["joint"])},
        connections=tuple(conns),
        experiment=Experiment(0.0, opts.stop_s, opts.step_s, opts.algorithm, opts.extrapolate),
        record=tuple(record),
        events=(Event("gust", {"start_s": opts.gust_at_s, "duration_s": opts.gust_duration_s,
                               "force_n": opts.gust_n}),) if opts.gust_n else (),
    )
    return spec, notices


def csv_text(result) -> str:
    """``time_s`` then the recorded columns; %.12g keeps the file deterministic and compact."""
    data = result.recorder.as_dict()
    labels = list(data)
    table = np.column_stack([data[k] for k in labels])
    buf = io.StringIO()
    buf.write(",".join(labels) + "\n")
    np.savetxt(buf, table, fmt="%.12g", delimiter=",")
    return buf.getvalue()


def sidecar(result, system, config: dict) -> dict:
    """Configuration, FMU checksums, versions and status of a run."""
    import fmpy
    return {
        "status": result.status,
        "failed_at_s": result.failed_at_s,
        "reason": result.reason,
        "steps_done": result.steps_done,
        "notices": result.notices,
        "configuration": config,
        "fmus": {name: {"path": str(info.path), "sha256": info.sha256,
                        "generation_tool": info.generation_tool}
                 for name, info in system.infos.items()},
        "versions": {"buscosim": __version__, "fmpy": fmpy.__version__,
                     "numpy": np.__version__, "python": platform.python_version()},
    }


def spec_as_dict(spec: SystemSpec) -> dict:
    return {"components": {k: {"fmu": str(v[0]), "start": v[1]} for k, v in spec.components.items()},
            "connections": [dataclasses.asdict(c) for c in spec.connections],
            "experiment": dataclasses.asdict(spec.experiment),
            "record": list(spec.record),
            "events": [{"type": e.kind, **e.params} for e in spec.events]}


def write_results(result, system, csv_path, config: dict) -> Path:
    """Write the CSV and its sidecar ``<stem>.json`` atomically; return the sidecar path."""
    csv_path = Path(csv_path)
    side = csv_path.with_suffix(".json")
    atomic_write_text(csv_path, csv_text(result))
    atomic_write_text(side, json.dumps(sidecar(result, system, config), indent=2, default=str) + "\n")
    return side


@dataclass
class TracePlot:
    """A figure of the main traces of one or more runs (label -> recorder dict)."""

    runs: dict = field(default_factory=dict)

    def save(self, path, title: str) -> None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        panels = (("vehicle.theta_rad", "θ [deg]", np.degrees),
                  ("vehicle.yaw_rate_radps", "yaw rate [deg/s]", np.degrees),
                  ("vehicle.ay_trailer_mps2", "a_y trailer [m/s²]", None),
                  ("joint_torque", "joint torque [kN m]", lambda x: x / 1e3))
        fig, axes = plt.subplots(len(panels), 1, figsize=(9, 9), sharex=True, dpi=100)
        for label, data in self.runs.items():
            for ax, (key, ylabel, fn) in zip(axes, panels):
                col = _find(data, key)
                if col is None:
                    continue
                y = data[col] if fn is None else fn(data[col])
                ax.plot(data["time_s"], y, label=label, lw=1)
                ax.set_ylabel(ylabel)
                ax.grid(alpha=0.3)
        axes[0].set_title(title, fontsize=10)
        axes[-1].set_xlabel("time [s]")
        if len(self.runs) > 1:
            axes[0].legend(fontsize=7)
        fig.tight_layout()
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png")
        plt.close(fig)


def _find(data: dict, key: str):
    if key in data:
        return key
    if key == "joint_torque":
        return next((k for k in data if k.startswith("joint.")), None)
    return None
