"""A study's case as it travels to a worker: one typed, frozen payload for every study.

Each FMU is named once, with its content: the joint's (:class:`CaseJoint`: its label, FMU,
map and parameters) and the vehicle's (:class:`Fmu`), so that a worker that received copies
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
class CaseJoint:
    """The joint of a case: its label, FMU, joint map and ``NAME=VALUE`` parameters."""

    name: str
    fmu: Fmu
    joint_map: str = ""
    params: tuple = ()

    @property
    def spec(self):
        """The joint as the analysis drives it (:class:`cosim.bus.jointdrive.JointSpec`)."""
        from ..bus.jointdrive import JointSpec
        return JointSpec(self.fmu.path, self.joint_map, tuple(self.params),
                         f"--param {self.name}")


@dataclass(frozen=True)
class Case:
    """One task's payload: ``analysis`` names what :func:`cosim.studies.point.evaluate`
    runs; ``inputs``: its own values (JSON); ``trace``: the file its trace is written to
    (None: it goes back with the result, from a cluster); ``reads``: files it reads besides
    its FMUs; ``sandbox``: the engine's settings (:class:`cosim.master.SandboxSettings` as
    a dict), set by the engine."""

    analysis: str
    joint: CaseJoint | None = None
    vehicle: Fmu | None = None
    inputs: dict = field(default_factory=dict)
    trace: str | None = None
    reads: tuple = ()
    sandbox: dict | None = None

    def fmus(self) -> list[Fmu]:
        """The case's FMUs: its joint's and its vehicle's."""
        return [f for f in (self.joint and self.joint.fmu, self.vehicle) if f is not None]

    def shipped(self) -> dict:
        """path -> sha256 of the FMUs that go to a cluster's workers by content."""
        return {f.path: f.sha256 for f in self.fmus() if f.sha256}

    def resolved(self, paths: dict) -> "Case":
        """The case with each FMU's path that of its copy here (``paths``: sha256 -> path of
        the copies shipped with it); unchanged for FMUs not shipped."""
        def moved(f):
            return f if f is None or f.sha256 not in paths else \
                dataclasses.replace(f, path=paths[f.sha256])
        joint = self.joint and dataclasses.replace(self.joint, fmu=moved(self.joint.fmu))
        return dataclasses.replace(self, joint=joint, vehicle=moved(self.vehicle))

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
                   CaseJoint(joint["name"], Fmu(**joint["fmu"]), joint.get("joint_map", ""),
                             tuple(joint.get("params", ()))) if joint else None,
                   Fmu(**vehicle) if vehicle else None, dict(d.get("inputs") or {}),
                   d.get("trace"), tuple(d.get("reads") or ()), d.get("sandbox"))


def case_joint(joint, sha256: str | None = None) -> CaseJoint:
    """A study's :class:`cosim.studies.kernel.Joint` as a case's joint."""
    return CaseJoint(joint.name, Fmu(joint.fmu, sha256), joint.joint_map, tuple(joint.params))
