"""SSP 1.0 import and export, so the same system runs in libcosim, OMSimulator or fmpy.

Export writes ``SystemStructure.ssd`` (components, connectors, connections with
linear transformations — the unit conversions the master applies included —, start
values as inline parameter sets, default experiment) and the FMUs under
``resources/``. A component run as Model Exchange (or pinned to Co-Simulation) carries
``implementation="ModelExchange" | "CoSimulation"`` (SSP 1.0 §5.3.2), which import
reads back; scenario events (the gust, pulses, ramps…) travel as an annotation of the
default experiment (``org.buscosim.events``), which other tools skip. Import reads an ``.ssp`` with fmpy's reader (schema-validated) into a
:class:`~cosim.master.system.spec.SystemSpec`. FMI 2.0 and 3.0 FMUs may be mixed.
"""
from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from cosim.master.model import pythonfmu_rules as pythonfmu
from cosim.master.errors import ConfigError
from cosim.master.files import atomic_path
from .spec import Connection, Experiment, SystemSpec, split_name

NS = {"ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _value_element(value, var):
    """An ``ssv`` value typed from the model description (not from the TOML literal)."""
    kind = "Integer" if var.type == "Enumeration" else var.type
    if kind == "Boolean":
        return kind, {"value": str(bool(value)).lower()}
    if kind == "Integer":
        return kind, {"value": str(int(value))}
    if kind == "Real":
        return kind, {"value": repr(float(value))}
    return kind, {"value": str(value)}


#: the name of every component's parameter set: one name for the whole system, because a
#: master that applies one named set at initialization (ecos: ``init(parameter_set=…)``)
#: then applies every component's start values; a set per component (``<instance>_start``,
#: before) let it apply only one component's (docs/system-files.md)
START_VALUES_SET = "start_values"

_IMPLEMENTATION = {"model-exchange": "ModelExchange", "co-simulation": "CoSimulation"}


def _component(parent, name: str, info, starts: dict, used: set, pinned: bool) -> None:
    """A component with connectors for its connected variables and those given start values."""
    attrs = {"name": name, "source": f"resources/{name}.fmu",
             "type": "application/x-fmu-sharedlibrary"}
    if pinned or info.interface != info.interfaces[0]:
        attrs["implementation"] = _IMPLEMENTATION[info.interface]
    comp = ET.SubElement(parent, _q("ssd", "Component"), **attrs)
    shown = [v for v in info.variables.values() if v.name in used or v.name in starts]
    if shown:                # an empty <ssd:Connectors/> is invalid (SSP 1.0 schema: 1..n)
        conns = ET.SubElement(comp, _q("ssd", "Connectors"))
    for v in shown:
        kind = v.causality if v.causality in ("input", "output") else "parameter"
        c = ET.SubElement(conns, _q("ssd", "Connector"), name=v.name, kind=kind)
        ET.SubElement(c, _q("ssc", v.type if v.type != "Enumeration" else "Integer"))
    if starts:
        bindings = ET.SubElement(comp, _q("ssd", "ParameterBindings"))
        binding = ET.SubElement(bindings, _q("ssd", "ParameterBinding"))
        values = ET.SubElement(binding, _q("ssd", "ParameterValues"))
        pset = ET.SubElement(values, _q("ssv", "ParameterSet"), version="1.0",
                             name=START_VALUES_SET)
        params = ET.SubElement(pset, _q("ssv", "Parameters"))
        for pname, value in starts.items():
            p = ET.SubElement(params, _q("ssv", "Parameter"), name=pname)
            kind, attrs = _value_element(value, info.variables[pname])
            ET.SubElement(p, _q("ssv", kind), **attrs)


def ssd_xml(system, name: str = "bus") -> bytes:
    """SystemStructure.ssd of a validated :class:`~cosim.master.system.spec.System`."""
    spec = system.spec
    root = ET.Element(_q("ssd", "SystemStructureDescription"), version="1.0", name=name)
    sys_el = ET.SubElement(root, _q("ssd", "System"), name=name)
    elements = ET.SubElement(sys_el, _q("ssd", "Elements"))
    used: dict = {inst: set() for inst in system.infos}
    for c in spec.connections:
        for ref in (c.source, c.target):
            inst, var = split_name(ref, "variable")
            used[inst].add(var)
    for inst, info in system.infos.items():
        _component(elements, inst, info, dict(spec.components[inst][1]), used[inst],
                   inst in spec.interfaces)
    # an empty <ssd:Connections/> is invalid (SSP 1.0 schema: 1..n Connection)
    conns = ET.SubElement(sys_el, _q("ssd", "Connections")) if spec.connections else None
    for c in spec.connections:
        si, sv = split_name(c.source, "source")
        ti, tv = split_name(c.target, "target")
        el = ET.SubElement(conns, _q("ssd", "Connection"), startElement=si, startConnector=sv,
                           endElement=ti, endConnector=tv)
        scale, offset = getattr(system, "unit_links", {}).get((c.source, c.target),
                                                              (c.scale, c.offset))
        if scale != 1.0 or offset != 0.0:
            ET.SubElement(el, _q("ssc", "LinearTransformation"), factor=repr(scale),
                          offset=repr(offset))
    exp = spec.experiment
    de = ET.SubElement(root, _q("ssd", "DefaultExperiment"), startTime=repr(exp.start_s),
                       stopTime=repr(exp.stop_s))
    notes = ET.SubElement(de, _q("ssd", "Annotations"))     # of type ssc:TAnnotations
    _experiment_annotation(notes, spec)
    if spec.events:
        _events_annotation(notes, spec.events)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


#: the annotation of the default experiment that carries our scenario events (SSP 1.0 allows
#: tool-specific annotations there; other tools skip it, our import reads it back)
EVENTS_ANNOTATION = "org.buscosim.events"
_EVENTS_NS = "urn:buscosim:events:1"
ET.register_namespace("buscosim", _EVENTS_NS)


#: the annotation with the master settings SSP 1.0 has no element for (step, tolerance,
#: algorithm, stop-time telling, accepted problems); our import reads it back
EXPERIMENT_ANNOTATION = "org.buscosim.experiment"
_EXPERIMENT_NS = "urn:buscosim:experiment:1"
ET.register_namespace("buscosim-exp", _EXPERIMENT_NS)
#: OSP's annotation (libcosim reads its FixedStepAlgorithm baseStepSize as the step)
OSP_ANNOTATION = "com.opensimulationplatform"
_OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
ET.register_namespace("osp", _OSP_NS)
_EXPERIMENT_KEYS = ("step_s", "algorithm", "extrapolate", "decimation", "order", "tolerance",
                    "isolate", "step_timeout_s", "engine", "stop_time_defined")


def _experiment_annotation(notes, spec) -> None:
    import json
    exp = spec.experiment
    osp = ET.SubElement(notes, _q("ssc", "Annotation"), type=OSP_ANNOTATION)
    algo = ET.SubElement(osp, f"{{{_OSP_NS}}}Algorithm")
    ET.SubElement(algo, f"{{{_OSP_NS}}}FixedStepAlgorithm", baseStepSize=repr(exp.step_s))
    note = ET.SubElement(notes, _q("ssc", "Annotation"), type=EXPERIMENT_ANNOTATION)
    data = {"experiment": {k: getattr(exp, k) for k in _EXPERIMENT_KEYS},
            "components": {name: {"stop_time_defined": spec.stop_time_defined[name]}
                           for name in spec.stop_time_defined},
            "accept_problems": sorted(spec.accept_problems), "record": list(spec.record),
            # SSP 1.0 has no per-connection extrapolation: without it every connection
            # followed the experiment's setting after a round trip
            "connections": [{"source": c.source, "target": c.target,
                             "extrapolate": c.extrapolate}
                            for c in spec.connections if c.extrapolate is not None]}
    ET.SubElement(note, f"{{{_EXPERIMENT_NS}}}Settings").text = json.dumps(data, sort_keys=True)


def _annotation_json(raw, path, kind: str, tag: str, label=lambda el: ""):
    """(element, its JSON) of every ``tag`` in the annotations of type ``kind``; ConfigError
    naming the annotation (and ``label(element)``) when one is not JSON."""
    import json
    for note in raw.iter(_q("ssc", "Annotation")):
        if note.get("type") != kind:
            continue
        for el in note.iter(tag):
            try:
                yield el, json.loads(el.text or "{}")
            except ValueError as exc:
                raise ConfigError(f"{path}: {label(el)}the annotation {kind}: not JSON "
                                  f"({exc})") from None


def _read_experiment(raw, path) -> tuple[dict, str | None]:
    """(our settings, the OSP base step as text or None) from the default experiment."""
    ours = {}
    for _, data in _annotation_json(raw, path, EXPERIMENT_ANNOTATION,
                                    f"{{{_EXPERIMENT_NS}}}Settings"):
        ours = data
    osp_step = None
    for note in raw.iter(_q("ssc", "Annotation")):
        if note.get("type") == OSP_ANNOTATION:
            for el in note.iter():
                if el.tag.rsplit("}", 1)[-1] == "FixedStepAlgorithm":
                    osp_step = el.get("baseStepSize")
    return ours, osp_step


def _events_annotation(notes, events) -> None:
    import json
    note = ET.SubElement(notes, _q("ssc", "Annotation"), type=EVENTS_ANNOTATION)
    holder = ET.SubElement(note, f"{{{_EVENTS_NS}}}Events")
    for e in events:
        ET.SubElement(holder, f"{{{_EVENTS_NS}}}Event", type=e.kind).text = json.dumps(
            e.params, sort_keys=True)


def _read_events(raw, path) -> tuple:
    """The scenario events of our annotation in the default experiment (none without it)."""
    from .spec import Event
    return tuple(Event(el.get("type", ""), params) for el, params in _annotation_json(
        raw, path, EVENTS_ANNOTATION, f"{{{_EVENTS_NS}}}Event",
        lambda el: f"event {el.get('type')!r} in "))


def export_ssp(system, path, name: str = "bus") -> Path:
    """Write ``path`` (.ssp): the SSD plus every component's FMU under resources/."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("SystemStructure.ssd", ssd_xml(system, name))
            for inst, info in system.infos.items():
                zf.write(info.path, f"resources/{inst}.fmu")
    return path


def _convert(parameter):
    value = parameter.value
    if parameter.type == "Real":
        return float(value)
    if parameter.type in ("Integer", "Enumeration"):
        return int(value)
    if parameter.type == "Boolean":
        return str(value).lower() in ("true", "1")
    return value


_EXTRACTED: list = []


def _source_problem(name: str, source) -> str | None:
    """A component's ``source`` must name an FMU inside the archive (SSP 1.0 §5.3.2): a
    relative path with no ``..``, no scheme; an SSP may not run an FMU from elsewhere on the host."""
    from pathlib import PurePosixPath
    text = str(source or "")
    parts = PurePosixPath(text).parts
    if not text or text.startswith(("/", "\\")) or ":" in text or ".." in parts \
            or "\\" in text:
        return (f"component {name!r}: source {text!r} must be a relative path inside the SSP "
                "(e.g. resources/x.fmu); absolute paths, URIs and '..' are refused")
    return None


def import_ssp(path, step_s: float | None = None, extract_to=None) -> SystemSpec:
    """Read an ``.ssp`` (flat system of FMU components), or a bare ``.ssd`` beside its FMUs,
    into a SystemSpec.

    FMUs may lie anywhere inside the archive (``resources/``, its root, sub-folders: as other
    masters write them). The step is, in this order: ``step_s``; our experiment annotation;
    OSP's ``FixedStepAlgorithm baseStepSize``; 1 ms — the import's notes say which.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such SSP file")
    ssd_path, folder, origins = _unpack(path, extract_to)
    from fmpy.ssp.ssd import read_ssd
    try:
        ssd = read_ssd(str(ssd_path))
        with zipfile.ZipFile(ssd_path) as zf:
            raw = ET.fromstring(zf.read("SystemStructure.ssd"))
    except Exception as exc:
        raise ConfigError(f"{path}: not a valid SSP ({exc})") from None
    ours, osp_step = _read_experiment(raw, path)
    components, problems = _components(ssd, folder, origins, path)
    conns = _with_extrapolation(_connections(ssd, raw, problems), ours)
    if problems:
        raise ConfigError(f"{path}: " + "; ".join(problems))
    exp, notes = _ssp_experiment(raw, ours, osp_step, step_s)
    told = {n: bool(c["stop_time_defined"]) for n, c in (ours.get("components") or {}).items()
            if n in components and "stop_time_defined" in c}
    return SystemSpec(components, tuple(conns), exp, tuple(ours.get("record", ())),
                      _read_events(raw, path), folder, _interfaces(raw),
                      frozenset(ours.get("accept_problems", ())) & set(components), told,
                      notes=tuple(notes), origins={n: origins.get(Path(f).resolve(), f)
                                                   for n, (f, _) in components.items()})


def _unpack(path: Path, extract_to):
    """(an SSP zip holding SystemStructure.ssd, the folder its sources are relative to,
    {extracted FMU path: 'archive.ssp:member'}); every FMU of the archive is extracted."""
    if extract_to is None:            # removed at the end of the process (the run uses it)
        tmp = tempfile.TemporaryDirectory(prefix="buscosim_ssp_")
        _EXTRACTED.append(tmp)
        pythonfmu.on_hard_exit(tmp.cleanup)
        extract_to = tmp.name
    folder = Path(extract_to)
    folder.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".ssd":    # a bare SSD: its FMUs beside it, as the file says
        wrapped = folder / "_ssd.ssp"
        with zipfile.ZipFile(wrapped, "w") as zf:
            zf.write(path, "SystemStructure.ssd")
        return wrapped, path.parent, {}
    origins = {}
    try:
        with zipfile.ZipFile(path) as zf:
            for member in zf.namelist():
                if member.lower().endswith(".fmu") and not _source_problem("", member):
                    zf.extract(member, folder)
                    origins[(folder / member).resolve()] = f"{path.name}:{member}"
    except zipfile.BadZipFile:
        raise ConfigError(f"{path}: not a valid SSP (not a zip archive; a bare system "
                          "structure is read from a .ssd file)") from None
    return path, folder, origins


def _components(ssd, folder: Path, origins: dict, path: Path) -> tuple[dict, list]:
    from fmpy.ssp.ssd import Component
    components, problems = {}, []
    for el in ssd.system.elements:
        if not isinstance(el, Component):
            problems.append(f"element {el.name!r} is not an FMU component (nested systems "
                            "are not supported)")
            continue
        bad = _source_problem(el.name, el.source)
        if bad:
            problems.append(bad)
            continue
        if not (folder / el.source).is_file():
            inside = sorted(o.split(":", 1)[1] for o in origins.values())
            problems.append(f"component {el.name!r}: {path.name}:{el.source}: no such FMU in "
                            f"the archive" + (f" (it holds {', '.join(inside)})" if inside
                                              else ""))
            continue
        starts = {}
        for binding in el.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    starts[p.name.split(".")[-1] if p.name.startswith(el.name + ".")
                           else p.name] = _convert(p)
        components[el.name] = (str(folder / el.source), starts)
    return components, problems


def _connections(ssd, raw, problems: list) -> list:
    # fmpy looks for LinearTransformation in the ssd namespace; SSP 1.0 puts it in ssc
    transforms = {}
    for el in raw.iter(_q("ssd", "Connection")):
        lt = el.find(_q("ssc", "LinearTransformation"))
        if lt is not None:
            key = (el.get("startElement"), el.get("startConnector"), el.get("endElement"),
                   el.get("endConnector"))
            transforms[key] = (float(lt.get("factor", 1.0)), float(lt.get("offset", 0.0)))
    conns = []
    for c in ssd.system.connections:
        if c.startElement is None or c.endElement is None:
            problems.append(f"connection to the system boundary {c.startConnector} -> "
                            f"{c.endConnector} is not supported")
            continue
        scale, offset = transforms.get((c.startElement, c.startConnector, c.endElement,
                                        c.endConnector), (1.0, 0.0))
        conns.append(Connection(f"{c.startElement}.{c.startConnector}",
                                f"{c.endElement}.{c.endConnector}", scale, offset))
    return conns


def _with_extrapolation(conns: list, ours: dict) -> list:
    """The connections with the per-connection extrapolation of our annotation."""
    import dataclasses
    given = {(c.get("source"), c.get("target")): c.get("extrapolate")
             for c in ours.get("connections") or () if isinstance(c, dict)}
    return [dataclasses.replace(c, extrapolate=bool(given[(c.source, c.target)]))
            if given.get((c.source, c.target)) is not None else c for c in conns]


def _interfaces(raw) -> dict:
    wanted = {v: k for k, v in _IMPLEMENTATION.items()}
    return {el.get("name"): wanted[el.get("implementation")]
            for el in raw.iter(_q("ssd", "Component"))
            if el.get("implementation", "any") in wanted}


def _ssp_experiment(raw, ours: dict, osp_step, step_s) -> tuple[Experiment, list]:
    """The experiment of the SSD's default experiment and annotations, and where its step
    came from (a note)."""
    de = raw.find(_q("ssd", "DefaultExperiment"))
    start = float(de.get("startTime", 0.0)) if de is not None else 0.0
    stop = float(de.get("stopTime", 10.0)) if de is not None else 10.0
    settings = {k: v for k, v in (ours.get("experiment") or {}).items() if k in _EXPERIMENT_KEYS}
    notes = []
    if step_s is not None:
        settings["step_s"] = step_s
    elif "step_s" in settings:
        pass                                   # ours, as exported: no note needed
    elif osp_step is not None:
        # libcosim's fixed-step algorithm steps every slave from the same values, then
        # transfers them: Jacobi (the crane demo agrees with libcosim to 2e-9 so, not with
        # Gauss-Seidel)
        settings["step_s"] = float(osp_step)
        settings.setdefault("algorithm", "jacobi")
        notes.append(f"step {float(osp_step):g} s and Jacobi coupling from the SSP's OSP "
                     "annotation (FixedStepAlgorithm, libcosim's fixed-step master; "
                     "--algorithm to choose)")
    else:
        settings["step_s"] = 1e-3
        notes.append("the SSP states no communication step: 1 ms is used (--step to choose)")
    try:
        return Experiment(start, stop, **settings), notes
    except TypeError as exc:
        raise ConfigError(f"the annotation {EXPERIMENT_ANNOTATION}: {exc}") from None
