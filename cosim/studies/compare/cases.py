"""The cases of a joint comparison: the joints (checked), loads, speeds, constants, outcomes.

Shared by :mod:`cosim.studies.compare` (runs) and :mod:`cosim.studies.compare.report`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from vehicle_model.params import LOAD_CASES, TYRES

from ...bus.scenario import GUST_AT_S, verdict_start_s
from ...bus.system import DEFAULT_VEHICLE_FMU
from ...master import SandboxSettings
from ...master import ConfigError, CosimError, parse_assignment
from ..defaults import TRACE_DECIMATION
from ..case import Joint
from ..kernel import MIN_STOP_S, unique_labels


__all__ = ["CompareStudy", "make_joints"]


@dataclass(frozen=True)
class CompareStudy:
    """Everything a comparison runs: joints × loads × speeds, each a gust co-simulation."""

    joints: tuple
    loads: tuple = ("empty", "full", "front_empty_trailer_full")
    speeds_kmh: tuple = (30.0, 40.0, 50.0, 60.0, 80.0)
    vehicle_fmu: str = DEFAULT_VEHICLE_FMU
    stop_s: float = 30.0
    jobs: int | None = None
    postcritical: bool = False     # add limit cycles and safe gusts (cosim.studies.compare.post)
    scheduler: str | None = None   # a Dask cluster's address (else local workers)
    decimation: int = TRACE_DECIMATION    # the metrics are those of the trace as written
    step_check: bool = False       # each gust case also at h/2 (cosim.analysis.step_check)
    tyre: str = "linear"           # the post-critical section's tyre (cycles and l1)
    mu: float = 0.8                # its friction coefficient (magic tyre)
    refs: tuple = ()               # suppliers' own traces of cases (compare.refs.SupplierTrace)
    sandbox: SandboxSettings = SandboxSettings()   # of every case's process (--sandbox)

    def __post_init__(self):
        problems = []
        bad = [x for x in self.loads if x not in LOAD_CASES]
        if bad or not self.loads:
            problems.append(f"--loads: unknown {bad}; valid: {sorted(LOAD_CASES)}")
        if not self.speeds_kmh or not all(v > 0 for v in self.speeds_kmh):
            problems.append(f"--speeds-kmh {list(self.speeds_kmh)}: give speeds > 0 km/h")
        if isinstance(self.decimation, bool) or not isinstance(self.decimation, int) \
                or self.decimation < 1:
            problems.append(f"--decimation {self.decimation!r}: give an integer >= 1 "
                            "(1: every step)")
        if self.tyre not in TYRES:
            problems.append(f"--tyre {self.tyre!r}: valid: {', '.join(TYRES)}")
        if not self.mu > 0:
            problems.append(f"--mu {self.mu!r}: the friction coefficient must be > 0")
        if not self.stop_s > verdict_start_s():
            problems.append(f"--stop-time {self.stop_s:g} s: the verdict uses θ after "
                            f"{verdict_start_s():g} s (gust at {GUST_AT_S:g} s + 3 s); use ≥ "
                            f"{MIN_STOP_S:g} s, 30 s resolves growth rates of ±0.01 1/s")
        if problems:
            raise ConfigError("; ".join(problems))

    @property
    def n_cases(self) -> int:
        return len(self.joints) * (1 + len(self.loads) * len(self.speeds_kmh))


def make_joints(fmus, joint_maps=(), params=(), labels=()) -> tuple:
    """Joints labelled by their shortest unique path suffix (or ``LABEL=PATH`` of ``labels``)
    from FMU paths, ``LABEL=MAP`` and ``LABEL.PARAM=VALUE`` texts.

    Every FMU is loaded and bound and every parameter checked before anything
    runs; all problems are reported at once.
    """
    problems = []
    given: dict = {}               # path -> its labels, in the order given
    for item in labels:
        name, sep, path = item.partition("=")
        if not sep or not name.strip() or not path.strip():
            problems.append(f"--label {item!r}: expected LABEL=PATH")
        else:
            given.setdefault(str(Path(path.strip())), []).append(name.strip())
    paths = list(dict.fromkeys([str(Path(f)) for f in fmus] + list(given)))
    if not paths and not problems:
        problems.append("no joint FMU: give FMU paths (or --label LABEL=PATH)")
    auto = unique_labels(paths)
    # one FMU under several labels is one joint per label (cold and hot oil: --param per label)
    named = [(n, f) for f, a in zip(paths, auto) for n in given.get(f, [a])]
    fmus, names = [f for _, f in named], [n for n, _ in named]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        problems.append(f"labels {dupes} name more than one joint; give each FMU (or each "
                        "parameter set of one FMU) its own --label LABEL=PATH")
    maps = {}
    for item in joint_maps:
        name, sep, mapping = item.partition("=")
        if not sep:
            problems.append(f"--joint-map-for {item!r}: expected LABEL=MAP")
        maps[name.strip()] = mapping
    per_joint: dict = {}
    for item in params:
        # a label may contain dots (a folder name): the longest label that prefixes the item
        label = max((n for n in names if str(item).startswith(n + ".")), key=len, default=None)
        try:
            a = parse_assignment(item[len(label) + 1:] if label else item, "--param",
                                 default_instance=label)
        except ConfigError as exc:
            problems.append(f"{exc} (LABEL.PARAMETER=VALUE with the FMU's label)")
            continue
        per_joint.setdefault(a.instance, []).append(f"{a.name}={a.text}")
    unknown = (set(maps) | set(per_joint)) - set(names)
    if unknown:
        problems.append(f"--joint-map-for/--param names {sorted(unknown)} match no FMU; "
                        f"labels are {names}")
    if problems:
        raise ConfigError("; ".join(problems))
    joints = tuple(Joint(n, str(f), maps.get(n, ""), tuple(per_joint.get(n, ())))
                   for n, f in zip(names, fmus))
    for j in joints:              # binds the joint map, types the parameters; nothing starts
        try:
            j.spec.driver()
        except CosimError as exc:
            problems.append(_for_label(j, str(exc)))
    if problems:
        raise ConfigError("; ".join(problems))
    return joints


def _for_label(joint, text: str) -> str:
    """A joint's problem as `compare` says it: the label and path, and this command's options
    (``--joint-map-for LABEL=…``, ``--param LABEL.NAME=…``)."""
    text = text.replace("map it with --joint-map ", f"map it with --joint-map-for {joint.name}=")
    text = text.replace("--joint-map: ", f"--joint-map-for {joint.name}: ")
    return f"{joint.name} ({joint.fmu}): {text}" + (
        f" (set it as --param {joint.name}.NAME=VALUE)" if "unknown parameter" in text else "")
