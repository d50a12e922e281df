"""The FMI 3.0 twins of the native FMUs: their model description, build description and build.

Each native FMU (EhssPlantNative, EhssControllerNative, EhssSourceNative) is also built as an
FMI 3.0 Co-Simulation FMU from the same variable table and the same C sources (the plant, whose
table has ``[model_exchange]``, also as FMI 3.0 Model Exchange in the same archive): the model's
``model.c`` and core over ``fmu_common/c/fmi3_functions.c`` (the FMI 3.0 API over the same
model hooks, ``model.h``) instead of ``fmi2_functions.c``. Its model identifier (and file
name) is the native variant's with a ``3`` appended (:func:`fmi3_identifier`:
``EhssPlantNative3``, so that both twins can be loaded into one process on every platform),
its variables are the native variant's under the same names and value references, plus
FMI 3.0's independent variable ``time`` [s] (:data:`TIME_VALUE_REFERENCE`).

* :func:`model_description_xml3`: modelDescription.xml (FMI 3.0) from the table, with the
  same units, display units, starts and min/max as the FMI 2.0 writer
  (:mod:`fmu_common.model_description`) and the types Float64 (a table's Real) and Int32
  (Integer). With Model Exchange: ``<ModelExchange>`` beside ``<CoSimulation>``, the
  ``derivative`` attribute (the state's value reference) on every derivative row, the
  table's event indicators as Float64 locals (:func:`event_indicator_vr`, served by
  fmi3GetFloat64), and in ``<ModelStructure>`` ``<ContinuousStateDerivative>``,
  ``<InitialUnknown>`` (outputs, states and derivatives, as the FMI 2.0 writer lists them)
  and ``<EventIndicator>``; outputs then declare no ``dependencies``, as in FMI 2.0.
* :func:`build_description_xml`: ``sources/buildDescription.xml`` (FMI 3.0 lists the C
  sources there, not in modelDescription.xml).
* :func:`build_native3`: the archive, binaries under FMI 3.0's platform tuples
  (:data:`FMI3_FOLDERS`: ``x86_64-linux``, ``x86_64-windows``), byte for byte reproducible
  like every FMU of :mod:`fmu_common.build`.

Build time only.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

from fmu_common.build import (
    FMI3_HEADERS,
    NATIVE_COMMON3,
    NativeFmu,
    native_binaries,
    native_sources,
    write_fmu,
)
from fmu_common.fmu_docs import documentation_members
from fmu_common.model_description import (
    DIMENSIONLESS,
    _typed_attributes,
    default_experiment_element,
    fmu_variables,
    unit_definitions_element,
    variable_attributes,
)
from fmu_common.package_info import DEFAULT_EXPERIMENT, Experiment, PackageInfo, package_info
from fmu_common.platforms import NATIVE_PLATFORMS
from fmu_common.variables import Table, fmi3_identifier

__all__ = ["FMI3_CAPABILITIES", "FMI3_FOLDERS", "FMI3_ME_CAPABILITIES", "FMI3_TYPES",
           "TIME_VALUE_REFERENCE", "build_description_xml", "build_native3",
           "event_indicator_vr", "fmi3_identifier", "model_description_xml3"]

#: The folder under ``binaries/`` of each platform in an FMI 3.0 FMU (its platform tuple).
FMI3_FOLDERS: dict[str, str] = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}
#: FMI 3.0's type of a table's type.
FMI3_TYPES: dict[str, str] = {"Real": "Float64", "Integer": "Int32"}
#: The value reference of the independent variable ``time`` (``FMI3_TIME_VALUE_REFERENCE``
#: of fmu_common/c/fmi3_states.h, served by fmi3GetFloat64): far above the table's rows,
#: which are only ever appended.
TIME_VALUE_REFERENCE = 2147483647
#: The ``<CoSimulation>`` capabilities of every FMI 3.0 twin (fmu_common/c/fmi3_functions.c):
#: no event mode, no early return, no intermediate update, no derivatives.
FMI3_CAPABILITIES: dict[str, str] = {
    "needsExecutionTool": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
    "canHandleVariableCommunicationStepSize": "true", "hasEventMode": "false",
    "mightReturnEarlyFromDoStep": "false"}
#: The ``<ModelExchange>`` capabilities of an FMI 3.0 twin whose model has the Model Exchange
#: hooks (fmu_common/c/fmi3_functions.c).
FMI3_ME_CAPABILITIES: dict[str, str] = {
    "needsExecutionTool": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
    "needsCompletedIntegratorStep": "false"}


def event_indicator_vr(index: int) -> int:
    """The value reference of the event indicator ``index`` (0-based, the table's order) in
    an FMI 3.0 twin: counting down below :data:`TIME_VALUE_REFERENCE`
    (``FMI3_EVENT_INDICATOR_VR`` of fmu_common/c/fmi3_states.h)."""
    return TIME_VALUE_REFERENCE - 1 - index


def model_description_xml3(table: Table, token: str, *, model_identifier: str,
                           description: str, variant: str, generation_tool: str,
                           experiment: Experiment = DEFAULT_EXPERIMENT,
                           info: PackageInfo | None = None) -> bytes:
    """The modelDescription.xml (FMI 3.0 Co-Simulation, and Model Exchange for a table with
    ``[model_exchange]``) of the FMI 3.0 twin of the native ``variant`` of ``table``;
    ``token``: its instantiationToken."""
    info = info or package_info()
    variables = fmu_variables(table, variant)
    me = table.model_exchange
    vr_of = {f.var.name: f.vr for f in variables}
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": model_identifier, "instantiationToken": token,
        "description": description, "author": info.author, "version": info.version,
        "copyright": info.copyright, "license": info.license,
        "generationTool": generation_tool, "variableNamingConvention": "flat"})
    if me:
        SubElement(root, "ModelExchange", {"modelIdentifier": model_identifier,
                                           **FMI3_ME_CAPABILITIES})
    SubElement(root, "CoSimulation", {"modelIdentifier": model_identifier,
                                      **FMI3_CAPABILITIES})
    root.append(unit_definitions_element(
        {"s"} | {f.var.unit for f in variables
                 if f.var.type == "Real" and f.var.unit not in DIMENSIONLESS}))
    default_experiment_element(root, experiment)
    model_variables = SubElement(root, "ModelVariables")
    SubElement(model_variables, "Float64", {
        "name": "time", "valueReference": str(TIME_VALUE_REFERENCE),
        "description": "simulation time", "causality": "independent",
        "variability": "continuous", "unit": "s"})
    for f in variables:
        var = f.var
        attrs = variable_attributes(table, f)
        attrs.update(_typed_attributes(table, var))
        if me and var.derivative is not None:
            attrs["derivative"] = str(vr_of[var.derivative])
        SubElement(model_variables, FMI3_TYPES[var.type], attrs)
    indicators = [str(event_indicator_vr(i)) for i in range(len(table.event_indicators))
                  if me]
    for vr, indicator in zip(indicators, table.event_indicators, strict=False):
        SubElement(model_variables, "Float64", {
            "name": indicator.name, "valueReference": vr,
            "description": f"event indicator (Model Exchange): {indicator.description}",
            "causality": "local", "variability": "continuous", "initial": "calculated"})
    structure = SubElement(root, "ModelStructure")
    outputs = [str(f.vr) for f in variables if f.var.causality == "output"]
    derivatives = [str(f.vr) for f in variables if me and f.var.derivative is not None]
    states = {str(vr_of[f.var.derivative]) for f in variables
              if me and f.var.derivative is not None}
    for vr in outputs:
        SubElement(structure, "Output", {"valueReference": vr} if me
                   else {"valueReference": vr, "dependencies": ""})
    for vr in derivatives:
        SubElement(structure, "ContinuousStateDerivative", {"valueReference": vr})
    for vr in sorted(set(outputs) | set(derivatives) | states, key=int):
        SubElement(structure, "InitialUnknown", {"valueReference": vr})
    for vr in indicators:
        SubElement(structure, "EventIndicator", {"valueReference": vr})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_description_xml(model_identifier: str, c_files: Sequence[str]) -> bytes:
    """``sources/buildDescription.xml``: one build configuration, the C99 files ``c_files``
    (the headers sit beside them in ``sources/``)."""
    root = Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    files = SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in c_files:
        SubElement(files, "SourceFile", {"name": name})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_native3(spec: NativeFmu, variant: str, dest_dir: Path,
                  platforms: Sequence[str] = NATIVE_PLATFORMS,
                  resources: Mapping[str, bytes] | None = None,
                  keep_from: Sequence[Path] = ()) -> Path:
    """Compile and package the FMI 3.0 twin of the native ``variant`` of ``spec`` into
    ``dest_dir``: as :func:`fmu_common.build.build_native` does for FMI 2.0 (one binary per
    platform, the sources, ``resources``, the documentation and the licence; ``keep_from``
    the same), with ``fmi3_functions.c`` and the FMI 3.0 headers."""
    table = spec.table
    info = table.variants[variant]
    identifier = fmi3_identifier(info.model_identifier)
    token, sources = native_sources(spec, variant, identifier,
                                    (*NATIVE_COMMON3, *FMI3_HEADERS))
    c_files = sorted(n for n in sources if n.endswith(".c"))
    sources["buildDescription.xml"] = build_description_xml(identifier, c_files)
    xml = model_description_xml3(table, token, model_identifier=identifier,
                                 description=info.description, variant=variant,
                                 generation_tool=f"ehss-cosim {package_info().version}")
    members = {"modelDescription.xml": xml,
               **native_binaries(identifier, sources, platforms, keep_from, FMI3_FOLDERS),
               **{f"sources/{name}": data for name, data in sources.items()},
               **{f"resources/{name}": data for name, data in (resources or {}).items()},
               **documentation_members(table, variant, identifier, info.description,
                                       package_info(), DEFAULT_EXPERIMENT,
                                       needs_python=False, fmi_version="3.0")}
    return write_fmu(Path(dest_dir) / f"{identifier}.fmu", members)
