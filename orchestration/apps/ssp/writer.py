"""Write an SSP 1.0 package (``.ssp``) from a
:class:`~orchestration.apps.ssp.model.SystemDescription`.

Layout of the package::

    SystemStructure.ssd          system, components, connections, default experiment
    resources/<Model>.fmu        each FMU once (components may share one)
    resources/<component>.ssv    each component's parameter values, one ParameterSet

Parameter bindings are component-level with names relative to the component (SSP 1.0
section on ParameterBinding), which ecos applies by the set's name and fmpy reads with
``fmpy.ssp.ssd.read_ssv``. The master settings (step size, Jacobi or Gauss-Seidel, order)
go into a ``DefaultExperiment`` annotation, since SSP 1.0 has no element for them. A
second annotation there gives libcosim its algorithm (``com.opensimulationplatform``): fixed
step at the package's step size with no worker threads, since the project's FMUs take
about a microsecond per step and a thread pool's hand-over costs more than that
(docs/hosts.md; ``benchmarks/bench_native.py`` measures both).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from orchestration.apps.ssp.model import ParameterValue, SystemDescription
from orchestration.apps.ssp.xml_names import (
    EHSS_NS,
    FMU_MIME,
    MASTER_ANNOTATION_TYPE,
    OSP_ANNOTATION_TYPE,
    OSP_NS,
    SSD_FILE,
    SSV_MIME,
    q,
)
from orchestration.files import atomic_path


def format_value(value: ParameterValue) -> tuple[str, str]:
    """``(ssp_type, text)`` of a parameter value; floats as ``repr`` so they round-trip."""
    if isinstance(value, bool):
        return "Boolean", "true" if value else "false"
    if isinstance(value, int):
        return "Integer", str(value)
    if isinstance(value, float):
        return "Real", repr(value)
    if isinstance(value, str):
        return "String", value
    raise TypeError(f"unsupported parameter value {value!r}")


def _ssv_document(set_name: str, parameters: dict[str, ParameterValue]) -> ET.Element:
    root = ET.Element(q("ssv", "ParameterSet"), {"version": "1.0", "name": set_name})
    params = ET.SubElement(root, q("ssv", "Parameters"))
    for name, value in parameters.items():
        p = ET.SubElement(params, q("ssv", "Parameter"), {"name": name})
        ssp_type, text = format_value(value)
        ET.SubElement(p, q("ssv", ssp_type), {"value": text})
    return root


def _ssd_document(system: SystemDescription, fmu_paths: dict[str, str],
                  ssv_paths: dict[str, str]) -> ET.Element:
    root = ET.Element(q("ssd", "SystemStructureDescription"),
                      {"version": "1.0", "name": system.name})
    sys_el = ET.SubElement(root, q("ssd", "System"), {"name": system.name})
    elements = ET.SubElement(sys_el, q("ssd", "Elements"))
    for comp in system.components:
        c = ET.SubElement(elements, q("ssd", "Component"),
                          {"name": comp.name, "type": FMU_MIME, "source": fmu_paths[comp.name]})
        if comp.connectors:
            conns = ET.SubElement(c, q("ssd", "Connectors"))
            for conn in comp.connectors:
                k = ET.SubElement(conns, q("ssd", "Connector"),
                                  {"name": conn.name, "kind": conn.kind})
                attrs = {"unit": conn.unit} if conn.unit and conn.type == "Real" else {}
                ET.SubElement(k, q("ssc", conn.type), attrs)
        if comp.name in ssv_paths:
            bindings = ET.SubElement(c, q("ssd", "ParameterBindings"))
            ET.SubElement(bindings, q("ssd", "ParameterBinding"),
                          {"type": SSV_MIME, "source": ssv_paths[comp.name]})
    if system.connections:
        connections = ET.SubElement(sys_el, q("ssd", "Connections"))
        for cn in system.connections:
            el = ET.SubElement(connections, q("ssd", "Connection"), {
                "startElement": cn.start_element, "startConnector": cn.start_connector,
                "endElement": cn.end_element, "endConnector": cn.end_connector})
            if cn.factor != 1.0 or cn.offset != 0.0:
                ET.SubElement(el, q("ssc", "LinearTransformation"), {
                    "factor": repr(float(cn.factor)), "offset": repr(float(cn.offset))})
    experiment = ET.SubElement(root, q("ssd", "DefaultExperiment"), {
        "startTime": repr(float(system.start_time)),
        "stopTime": repr(float(system.stop_time))})
    annotations = ET.SubElement(experiment, q("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, q("ssc", "Annotation"),
                               {"type": MASTER_ANNOTATION_TYPE})
    ET.SubElement(annotation, f"{{{EHSS_NS}}}Master", {
        "stepSize": repr(float(system.step_size)),
        "algorithm": system.algorithm,
        "order": " ".join(system.order or [c.name for c in system.components]),
        "parameterSet": system.parameter_set})
    osp = ET.SubElement(annotations, q("ssc", "Annotation"), {"type": OSP_ANNOTATION_TYPE})
    ET.SubElement(ET.SubElement(osp, f"{{{OSP_NS}}}Algorithm"), f"{{{OSP_NS}}}FixedStepAlgorithm",
                  {"baseStepSize": repr(float(system.step_size)), "numWorkerThreads": "0"})
    return root


def _xml_bytes(root: ET.Element) -> bytes:
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def write_ssp(system: SystemDescription, dest: Path) -> Path:
    """Write ``system`` as an SSP package at ``dest`` (a ``.ssp`` file) and return ``dest``.

    Each distinct FMU file goes once into ``resources/`` under its own file name; two
    different files with one name are an error (``ValueError``).
    """
    fmu_paths: dict[str, str] = {}
    archive_of_file: dict[Path, str] = {}
    for comp in system.components:
        src = Path(comp.fmu).resolve()
        if src not in archive_of_file:
            arcname = f"resources/{src.name}"
            if arcname in archive_of_file.values():
                raise ValueError(f"two different FMU files named {src.name}")
            archive_of_file[src] = arcname
        fmu_paths[comp.name] = archive_of_file[src]
    ssv_paths = {c.name: f"resources/{c.name}.ssv" for c in system.components if c.parameters}

    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(dest) as tmp, zipfile.ZipFile(tmp, "w",
                                                   compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(SSD_FILE, _xml_bytes(_ssd_document(system, fmu_paths, ssv_paths)))
        for src, arcname in archive_of_file.items():
            zf.write(src, arcname, compress_type=zipfile.ZIP_STORED)
        for comp in system.components:
            if comp.parameters:
                doc = _ssv_document(system.parameter_set, comp.parameters)
                zf.writestr(ssv_paths[comp.name], _xml_bytes(doc))
    return dest
