"""A study's case as it travels to a worker: one typed, frozen payload for every study.

Each FMU is named once, with its content: the joint's (:class:`Joint`: its label, FMU,
map and parameters, the study's own joint) and the vehicle's (:class:`Fmu`), so that a worker that received copies
by content (a Dask cluster) and one that shares our files (local workers) read the same
field (it was ``joint_fmu``, ``joint["fmu"]`` or ``fmu_paths[joint_sha]`` by study). The
analysis's own inputs (a load, a speed, a grid of gusts …) are ``inputs``; the files the
case reads and the folder it writes are named, not found by walking its values.

A case crosses processes pickled (local workers, Dask) or as JSON (:meth:`Case.as_dict`,
:meth:`Case.from_dict`: the isolated point process of ``--point-timeout``).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Fmu:
    """An FMU of a case: its path here, and its sha256 (None: not shipped by content)."""

    path: str
    sha256: str | None = None


@dataclass(frozen=True)
class Joint:
    """A study's joint: its label (the FMU's shortest unique path), FMU, joint map and
    ``NAME=VALUE`` parameters; ``sha256``: the FMU's content, in a case that ships it to a
    cluster's workers (None: not shipped)."""

    name: str
    fmu: str
    joint_map: str = ""
    params: tuple = ()
    sha256: str | None = None

    @property
    def spec(self):
        """The joint as the analysis drives it (:class:`cosim.bus.jointdrive.JointSpec`)."""
        from ..bus.jointdrive import JointSpec
        return JointSpec(self.fmu, self.joint_map, tuple(self.params), f"--param {self.name}")


@dataclass(frozen=True)
class Case:
    """One task's payload: ``analysis`` names what :func:`cosim.studies.point.evaluate`
    runs; ``inputs``: its own values (JSON); ``trace``: the file its trace is written to
    (None: it goes back with the result, from a cluster); ``reads``: files it reads besides
    its FMUs; ``sandbox``: the engine's settings (:class:`cosim.master.SandboxSettings` as
    a dict), set by the engine."""

    analysis: str
    joint: Joint | None = None
    vehicle: Fmu | None = None
    inputs: dict = field(default_factory=dict)
    trace: str | None = None
    reads: tuple = ()
    sandbox: dict | None = None

    def fmus(self) -> list[Fmu]:
        """The case's FMUs: its joint's and its vehicle's."""
        joint = self.joint and Fmu(self.joint.fmu, self.joint.sha256)
        return [f for f in (joint, self.vehicle) if f is not None]

    def shipped(self) -> dict:
        """path -> sha256 of the FMUs that go to a cluster's workers by content."""
        return {f.path: f.sha256 for f in self.fmus() if f.sha256}

    def resolved(self, paths: dict) -> "Case":
        """The case with each FMU's path that of its copy here (``paths``: sha256 -> path of
        the copies shipped with it); unchanged for FMUs not shipped."""
        joint, vehicle = self.joint, self.vehicle
        if joint is not None and joint.sha256 in paths:
            joint = dataclasses.replace(joint, fmu=paths[joint.sha256])
        if vehicle is not None and vehicle.sha256 in paths:
            vehicle = dataclasses.replace(vehicle, path=paths[vehicle.sha256])
        return dataclasses.replace(self, joint=joint, vehicle=vehicle)

    def files_read(self) -> list[str]:
        """Every file the case reads: its FMUs, its ``reads``, a joint map given as a file."""
        found = [f.path for f in self.fmus()] + list(self.reads)
        if self.joint and self.joint.joint_map and Path(self.joint.joint_map).is_file():
            found.append(self.joint.joint_map)
        return [str(Path(p).resolve()) for p in dict.fromkeys(found)]

    def as_dict(self) -> dict:
        """JSON values (the isolated point's stdin)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "Case":
        joint = d.get("joint")
        vehicle = d.get("vehicle")
        return cls(d["analysis"],
                   Joint(**dict(joint, params=tuple(joint.get("params", ())))) if joint
                   else None,
                   Fmu(**vehicle) if vehicle else None, dict(d.get("inputs") or {}),
                   d.get("trace"), tuple(d.get("reads") or ()), d.get("sandbox"))
