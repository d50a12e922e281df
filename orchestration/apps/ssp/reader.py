"""Read an SSP 1.0 package into a :class:`~orchestration.apps.ssp.model.SystemDescription`.

Supported: one flat system of FMU components, connections between component connectors,
parameter bindings on components (``.ssv`` files or inline ``ParameterValues``, with the
optional ``prefix``) and on the system (hierarchical names ``component.variable``, which
take precedence, as SSP 1.0 says). Not supported, and reported as user errors: nested
systems, parameter mappings, connections to system connectors, non-FMU components.
Linear transformations on connections are reported too (this project's master has none).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path, PurePosixPath

from orchestration.apps.ssp.model import (
    ALGORITHMS,
    SCALAR_TYPES,
    Component,
    Connection,
    Connector,
    ParameterValue,
    SystemDescription,
)
from orchestration.apps.ssp.xml_names import EHSS_NS, FMU_MIME, MASTER_ANNOTATION_TYPE, SSD_FILE, q
from orchestration.errors import UserInputError
from orchestration.master.model_description import MAX_FMU_UNZIPPED, MAX_MODEL_DESCRIPTION


def parse_value(ssp_type: str, text: str, where: str) -> ParameterValue:
    """The Python value of an ``ssv`` value attribute of type ``ssp_type``."""
    try:
        if ssp_type == "Real":
            return float(text)
        if ssp_type in ("Integer", "Enumeration"):
            return int(text)
        if ssp_type == "Boolean":
            if text in ("true", "1"):
                return True
            if text in ("false", "0"):
                return False
            raise ValueError(text)
        return text
    except ValueError:
        raise UserInputError(f"{where}: expected a {ssp_type} value, got {text!r}") from None


def _parse_xml(data: bytes, where: str) -> ET.Element:
    try:
        return ET.fromstring(data)
    except ET.ParseError as exc:
        raise UserInputError(f"{where}: not well-formed XML ({exc})") from None


def _parameter_set(root: ET.Element, where: str) -> dict[str, ParameterValue]:
    if root.tag != q("ssv", "ParameterSet"):
        raise UserInputError(f"{where}: expected an ssv:ParameterSet root element")
    values: dict[str, ParameterValue] = {}
    for p in root.iterfind(f"{q('ssv', 'Parameters')}/{q('ssv', 'Parameter')}"):
        name = p.get("name")
        if not name:
            raise UserInputError(f"{where}: ssv:Parameter without a name")
        for ssp_type in (*SCALAR_TYPES, "Enumeration"):
            el = p.find(q("ssv", ssp_type))
            if el is not None:
                values[name] = parse_value(ssp_type, el.get("value", ""), f"{where}: {name}")
                break
        else:
            raise UserInputError(f"{where}: parameter {name!r} has no Real, Integer, "
                                 "Boolean or String value")
    return values


def _bindings(element: ET.Element, zf: zipfile.ZipFile, ssp: Path,
              where: str) -> dict[str, ParameterValue]:
    """All parameter values bound to ``element``, later bindings winning."""
    values: dict[str, ParameterValue] = {}
    for b in element.iterfind(f"{q('ssd', 'ParameterBindings')}/{q('ssd', 'ParameterBinding')}"):
        if b.find(q("ssd", "ParameterMapping")) is not None:
            raise UserInputError(f"{where}: ParameterMapping is not supported")
        inline = b.find(f"{q('ssd', 'ParameterValues')}/{q('ssv', 'ParameterSet')}")
        source = b.get("source")
        if inline is not None:
            found = _parameter_set(inline, f"{ssp}: {where} ParameterValues")
        elif source:
            member = str(PurePosixPath(source))
            if member not in zf.namelist():
                raise UserInputError(f"{ssp}: {where} ParameterBinding source: no file "
                                     f"{source!r} in the package")
            found = _parameter_set(_parse_xml(zf.read(member), f"{ssp}: {member}"),
                                   f"{ssp}: {member}")
        else:
            raise UserInputError(f"{ssp}: {where} ParameterBinding: expected a source "
                                 "attribute or ParameterValues")
        prefix = b.get("prefix", "")
        for name, value in found.items():
            if name.startswith(prefix):
                values[name[len(prefix):]] = value
    return values


def _connectors(element: ET.Element) -> list[Connector]:
    out = []
    for c in element.iterfind(f"{q('ssd', 'Connectors')}/{q('ssd', 'Connector')}"):
        ssp_type, unit = "Real", None
        for t in SCALAR_TYPES:
            el = c.find(q("ssc", t))
            if el is not None:
                ssp_type, unit = t, el.get("unit")
                break
        out.append(Connector(c.get("name", ""), c.get("kind", ""), ssp_type, unit))
    return out


def _master_settings(root: ET.Element, system: SystemDescription, ssp: Path) -> None:
    exp = root.find(q("ssd", "DefaultExperiment"))
    if exp is None:
        return
    try:
        system.start_time = float(exp.get("startTime", system.start_time))
        system.stop_time = float(exp.get("stopTime", system.stop_time))
    except ValueError:
        raise UserInputError(f"{ssp}: DefaultExperiment: expected numeric startTime "
                             "and stopTime") from None
    for ann in exp.iterfind(f"{q('ssd', 'Annotations')}/{q('ssc', 'Annotation')}"):
        master = ann.find(f"{{{EHSS_NS}}}Master")
        if ann.get("type") != MASTER_ANNOTATION_TYPE or master is None:
            continue
        try:
            system.step_size = float(master.get("stepSize", system.step_size))
        except ValueError:
            raise UserInputError(f"{ssp}: {MASTER_ANNOTATION_TYPE} annotation stepSize: "
                                 "expected a number in s") from None
        algorithm = master.get("algorithm", system.algorithm)
        if algorithm not in ALGORITHMS:
            raise UserInputError(f"{ssp}: {MASTER_ANNOTATION_TYPE} annotation algorithm: "
                                 f"expected one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
        system.algorithm = algorithm
        system.order = master.get("order", "").split()
        system.parameter_set = master.get("parameterSet", system.parameter_set)


def read_ssp(ssp: Path, extract_dir: Path) -> SystemDescription:
    """Read the package ``ssp``, extracting its FMUs under ``extract_dir``.

    Every error in the package is a ``UserInputError`` naming the file and the element.
    """
    ssp = Path(ssp)
    if not ssp.is_file():
        raise UserInputError(f"{ssp}: no such SSP file")
    try:
        zf = zipfile.ZipFile(ssp)
    except zipfile.BadZipFile:
        raise UserInputError(f"{ssp}: not an SSP package (expected a zip archive)") from None
    with zf:
        if SSD_FILE not in zf.namelist():
            raise UserInputError(f"{ssp}: expected {SSD_FILE} at the root of the package")
        total = sum(m.file_size for m in zf.infolist())
        if total > MAX_FMU_UNZIPPED or zf.getinfo(SSD_FILE).file_size > MAX_MODEL_DESCRIPTION:
            raise UserInputError(f"{ssp}: the package's files are larger than the limit of "
                                 f"{MAX_FMU_UNZIPPED >> 30} GiB ({SSD_FILE}: "
                                 f"{MAX_MODEL_DESCRIPTION >> 20} MiB)")
        root = _parse_xml(zf.read(SSD_FILE), f"{ssp}: {SSD_FILE}")
        if root.tag != q("ssd", "SystemStructureDescription") or root.get("version") != "1.0":
            raise UserInputError(f"{ssp}: {SSD_FILE}: expected an SSP 1.0 "
                                 "ssd:SystemStructureDescription with version=\"1.0\"")
        sys_el = root.find(q("ssd", "System"))
        if sys_el is None:
            raise UserInputError(f"{ssp}: {SSD_FILE}: expected an ssd:System element")
        elements = sys_el.find(q("ssd", "Elements"))
        children = list(elements) if elements is not None else []
        components: list[Component] = []
        for el in children:
            if el.tag != q("ssd", "Component"):
                raise UserInputError(f"{ssp}: {SSD_FILE}: System/Elements: only ssd:Component "
                                     f"elements are supported, found {el.tag.split('}')[-1]}")
            name, source = el.get("name", ""), el.get("source", "")
            where = f"Component {name!r}"
            if not name or any(c.name == name for c in components):
                raise UserInputError(f"{ssp}: {where}: expected a name, unique in the system")
            if el.get("type", FMU_MIME) != FMU_MIME:
                raise UserInputError(f"{ssp}: {where} type: expected {FMU_MIME}")
            member = str(PurePosixPath(source))
            if member not in zf.namelist():
                raise UserInputError(f"{ssp}: {where} source: no file {source!r} in the package")
            fmu = Path(zf.extract(member, extract_dir))
            components.append(Component(name, fmu, _connectors(el),
                                        _bindings(el, zf, ssp, where)))
        names = {c.name for c in components}
        for name, value in _bindings(sys_el, zf, ssp, "System").items():
            comp_name, _, var = name.partition(".")
            if comp_name in names and var:
                next(c for c in components if c.name == comp_name).parameters[var] = value
        connections = []
        for cn in sys_el.iterfind(f"{q('ssd', 'Connections')}/{q('ssd', 'Connection')}"):
            a, b = cn.get("startElement"), cn.get("endElement")
            label = f"Connection {a}.{cn.get('startConnector')} -> {b}.{cn.get('endConnector')}"
            if a not in names or b not in names:
                raise UserInputError(f"{ssp}: {label}: expected startElement and endElement "
                                     f"among the components {sorted(names)}")
            if cn.find(q("ssc", "LinearTransformation")) is not None or \
                    cn.find(q("ssd", "LinearTransformation")) is not None:
                raise UserInputError(f"{ssp}: {label}: LinearTransformation is not supported")
            connections.append(Connection(a, cn.get("startConnector", ""), b,
                                          cn.get("endConnector", "")))
    system = SystemDescription(name=root.get("name", ssp.stem), components=components,
                               connections=connections)
    _master_settings(root, system, ssp)
    return system
