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


_IMPLEMENTATION = {"model-exchange": "ModelExchange", "co-simulation": "CoSimulation"}


def _component(parent, name: str, info, starts: dict, used: set, pinned: bool) -> None:
    """A component with connectors for its connected variables and those given start values."""
    attrs = {"name": name, "source": f"resources/{name}.fmu",
             "type": "application/x-fmu-sharedlibrary"}
    if pinned or info.interface != info.interfaces[0]:
        attrs["implementation"] = _IMPLEMENTATION[info.interface]
    comp = ET.SubElement(parent, _q("ssd", "Component"), **attrs)
    conns = ET.SubElement(comp, _q("ssd", "Connectors"))
    for v in info.variables.values():
        if v.name in used or v.name in starts:
            kind = v.causality if v.causality in ("input", "output") else "parameter"
            c = ET.SubElement(conns, _q("ssd", "Connector"), name=v.name, kind=kind)
            ET.SubElement(c, _q("ssc", v.type if v.type != "Enumeration" else "Integer"))
    if starts:
        bindings = ET.SubElement(comp, _q("ssd", "ParameterBindings"))
        binding = ET.SubElement(bindings, _q("ssd", "ParameterBinding"))
        values = ET.SubElement(binding, _q("ssd", "ParameterValues"))
        pset = ET.SubElement(values, _q("ssv", "ParameterSet"), version="1.0", name=f"{name}_start")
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
    conns = ET.SubElement(sys_el, _q("ssd", "Connections"))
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
    if spec.events:
        _events_annotation(de, spec.events)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


#: the annotation of the default experiment that carries our scenario events (SSP 1.0 allows
#: tool-specific annotations there; other tools skip it, our import reads it back)
EVENTS_ANNOTATION = "org.buscosim.events"
_EVENTS_NS = "urn:buscosim:events:1"
ET.register_namespace("buscosim", _EVENTS_NS)


def _events_annotation(parent, events) -> None:
    import json
    notes = ET.SubElement(parent, _q("ssd", "Annotations"))     # of type ssc:TAnnotations
    note = ET.SubElement(notes, _q("ssc", "Annotation"), type=EVENTS_ANNOTATION)
    holder = ET.SubElement(note, f"{{{_EVENTS_NS}}}Events")
    for e in events:
        ET.SubElement(holder, f"{{{_EVENTS_NS}}}Event", type=e.kind).text = json.dumps(
            e.params, sort_keys=True)


def _read_events(raw, path) -> tuple:
    """The scenario events of our annotation in the default experiment (none without it)."""
    import json

    from .spec import Event
    events = []
    for note in raw.iter(_q("ssc", "Annotation")):
        if note.get("type") != EVENTS_ANNOTATION:
            continue
        for el in note.iter(f"{{{_EVENTS_NS}}}Event"):
            try:
                params = json.loads(el.text or "{}")
            except ValueError as exc:
                raise ConfigError(f"{path}: event {el.get('type')!r} in the annotation "
                                  f"{EVENTS_ANNOTATION}: not JSON ({exc})") from None
            events.append(Event(el.get("type", ""), params))
    return tuple(events)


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


def import_ssp(path, step_s: float = 1e-3, extract_to=None) -> SystemSpec:
    """Read an ``.ssp`` (flat system of FMU components) into a SystemSpec."""
    from fmpy.ssp.ssd import Component, read_ssd
    path = Path(path)
    try:
        ssd = read_ssd(str(path))
    except Exception as exc:
        raise ConfigError(f"{path}: not a valid SSP ({exc})") from None
    if extract_to is None:            # removed at the end of the process (the run uses it)
        tmp = tempfile.TemporaryDirectory(prefix="buscosim_ssp_")
        _EXTRACTED.append(tmp)
        pythonfmu.on_hard_exit(tmp.cleanup)
        extract_to = tmp.name
    folder = Path(extract_to)
    with zipfile.ZipFile(path) as zf:
        for member in zf.namelist():
            if member.startswith("resources/") and member.endswith(".fmu"):
                zf.extract(member, folder)
    with zipfile.ZipFile(path) as zf:
        raw = ET.fromstring(zf.read("SystemStructure.ssd"))
    interfaces, wanted = {}, {v: k for k, v in _IMPLEMENTATION.items()}
    for el in raw.iter(_q("ssd", "Component")):
        impl = el.get("implementation", "any")
        if impl in wanted:
            interfaces[el.get("name")] = wanted[impl]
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
        starts = {}
        for binding in el.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    starts[p.name.split(".")[-1] if p.name.startswith(el.name + ".")
                           else p.name] = _convert(p)
        components[el.name] = (str(folder / el.source), starts)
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
    if problems:
        raise ConfigError(f"{path}: " + "; ".join(problems))
    de = raw.find(_q("ssd", "DefaultExperiment"))
    start = float(de.get("startTime", 0.0)) if de is not None else 0.0
    stop = float(de.get("stopTime", 10.0)) if de is not None else 10.0
    return SystemSpec(components, tuple(conns), Experiment(start, stop, step_s), base=folder,
                      interfaces=interfaces, events=_read_events(raw, path))
