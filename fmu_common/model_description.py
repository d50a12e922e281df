"""modelDescription.xml from the variable table: the one writer of every FMU of the project.

:func:`model_description` writes the complete XML of an FMU (native variant or pythonfmu)
from its table, as FMI 2.0 intends:

* ``fmiModelDescription`` with the package's version, author, licence (SPDX id) and
  copyright (:mod:`fmu_common.package_info`); ``variableNamingConvention="flat"`` (every
  name is a plain identifier);
* ``<CoSimulation>`` with the capabilities of the binary, ``needsExecutionTool`` true for a
  pythonfmu FMU (it runs in a Python interpreter that the host must provide) and false for a
  native one; the native FMUs list their ``<SourceFiles>``;
* ``<UnitDefinitions>``: every unit used, with its SI ``<BaseUnit>`` exponents
  (:data:`UNIT_EXPONENTS`) and its ``<DisplayUnit>`` where one fits (:data:`DISPLAY_UNITS`:
  mm, mm/s, bar, L/min), which every variable of that unit names as its ``displayUnit``;
* ``<DefaultExperiment>`` (the paper's run unless the FMU has its own);
* ``<ModelVariables>`` in value-reference order: inputs with their start, parameters
  ``initial="exact"`` with their start and the ``min``/``max`` of the table's constant accept
  rules (:func:`parameter_bounds`), outputs and locals ``initial="calculated"`` without a
  start (their values are computed by the FMU at the end of initialisation and of every
  step); every start written with ``repr`` (round-trip exact);
* ``<ModelStructure>``: every output in ``<Outputs>`` with ``dependencies=""`` (no output
  depends directly on an input: outputs change only in a doStep or at the end of
  initialisation, tested) and in ``<InitialUnknowns>`` without ``dependencies`` (after
  initialisation an output may depend on every input and parameter).
* Model Exchange (a table with ``[model_exchange]``, native variants: ``model_exchange``
  given): ``<ModelExchange>`` beside ``<CoSimulation>`` in the same archive,
  ``numberOfEventIndicators`` from the table, the ``derivative`` attribute on every
  derivative row, ``<Derivatives>`` and ``<InitialUnknowns>`` (outputs, states and
  derivatives) as FMI 2.0 section 2.2.8 lists them. An ME output may depend directly on an
  input (the acceleration on F_ext), so ``<Outputs>`` then declares no ``dependencies``
  (every known), which is also true, if conservative, for the Co-Simulation interface.

For a pythonfmu FMU, :func:`pythonfmu_model_description` first checks pythonfmu's own XML
against the table (value references, names, causalities, types: what its binary serves)
and keeps its ``<CoSimulation>`` capabilities and ``<LogCategories>``. Build time only.
"""

from __future__ import annotations

import hashlib
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from xml.etree.ElementTree import Element, SubElement

from fmu_common.package_info import DEFAULT_EXPERIMENT, Experiment, PackageInfo, package_info
from fmu_common.variables import Table, Variable

__all__ = ["BASE_UNITS", "DIMENSIONLESS", "DISPLAY_UNITS", "UNIT_EXPONENTS", "FmuVariable",
           "display_unit", "fmu_variables", "initial_of", "model_description_xml", "model_guid",
           "parameter_bounds", "pythonfmu_model_description", "unit_definitions_element"]

#: FMI 2.0 ``<BaseUnit>`` attributes, in the order they are written.
BASE_UNITS: tuple[str, ...] = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

_V = {"kg": 1, "m": 2, "s": -3, "A": -1}  # volt = kg m^2 s^-3 A^-1


def _times(*parts: tuple[Mapping[str, int], int]) -> dict[str, int]:
    """Exponents of a product of powers of units (zero exponents dropped)."""
    out: dict[str, int] = {}
    for exponents, power in parts:
        for base, exponent in exponents.items():
            out[base] = out.get(base, 0) + exponent * power
    return {base: out[base] for base in BASE_UNITS if out.get(base)}


_M, _S = {"m": 1}, {"s": 1}

#: SI base-unit exponents of every unit the project's FMUs use, by unit name.
UNIT_EXPONENTS: dict[str, dict[str, int]] = {
    "m": {"m": 1}, "m2": {"m": 2}, "m3": {"m": 3}, "kg": {"kg": 1}, "s": {"s": 1},
    "1/s": {"s": -1}, "1/s2": {"s": -2},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "m/s3": {"m": 1, "s": -3},
    "Pa/s": {"kg": 1, "m": -1, "s": -3},
    "m2/s5": {"m": 2, "s": -5}, "m3/s": {"m": 3, "s": -1},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2}, "N.s/m": {"kg": 1, "s": -1}, "kg/m3": {"kg": 1, "m": -3},
    "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1}, "rad/s": {"s": -1, "rad": 1},
    "V": dict(_V),
    "m/V": _times((_M, 1), (_V, -1)),
    "V/m": _times((_V, 1), (_M, -1)),
    "V/(m.s)": _times((_V, 1), (_M, -1), (_S, -1)),
    "V.s/m": _times((_V, 1), (_S, 1), (_M, -1)),
    "V.s2/m": _times((_V, 1), (_S, 2), (_M, -1)),
    "V.s3/m": _times((_V, 1), (_S, 3), (_M, -1)),
    "V.s/m3": _times((_V, 1), (_S, 1), (_M, -3)),
    "V.s3/m3": _times((_V, 1), (_S, 3), (_M, -3)),
    "V.s5/m3": _times((_V, 1), (_S, 5), (_M, -3)),
    "V.s7/m3": _times((_V, 1), (_S, 7), (_M, -3)),
}

#: The display unit of a unit: (name, factor), value in the display unit = factor * value
#: (FMI 2.0 ``<DisplayUnit>``, offset 0). The units a hydraulics engineer reads.
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "m": ("mm", 1000.0), "m/s": ("mm/s", 1000.0), "Pa": ("bar", 1e-05),
    "m3/s": ("L/min", 60000.0),
}

#: Units written without a ``unit`` attribute (dimensionless).
DIMENSIONLESS = ("", "1")


def display_unit(unit: str) -> str | None:
    """The display unit of ``unit`` (:data:`DISPLAY_UNITS`), or None."""
    entry = DISPLAY_UNITS.get(unit)
    return entry[0] if entry else None


def unit_definitions_element(used: Iterable[str]) -> Element:
    """``<UnitDefinitions>`` with one ``<Unit>`` (its ``<BaseUnit>`` and, where
    :data:`DISPLAY_UNITS` has one, its ``<DisplayUnit>``) per unit name, sorted by name.
    Raises KeyError for a name missing from :data:`UNIT_EXPONENTS`."""
    root = Element("UnitDefinitions")
    for name in sorted(set(used)):
        exponents = UNIT_EXPONENTS[name]
        unit = SubElement(root, "Unit", {"name": name})
        SubElement(unit, "BaseUnit", {base: str(exponents[base]) for base in BASE_UNITS
                                      if exponents.get(base)})
        if name in DISPLAY_UNITS:
            shown, factor = DISPLAY_UNITS[name]
            SubElement(unit, "DisplayUnit", {"name": shown, "factor": repr(factor)})
    return root


def model_guid(*parts: bytes) -> str:
    """A GUID that is a hash of ``parts`` (the table and the sources): stable across builds."""
    digest = hashlib.sha256()
    for part in parts:
        digest.update(len(part).to_bytes(8, "little") + part)
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16])) + "}"


@dataclass(frozen=True)
class FmuVariable:
    """A table row as one FMU declares it: its name and value reference there."""

    var: Variable
    name: str
    vr: int


def fmu_variables(table: Table, variant: str | None) -> tuple[FmuVariable, ...]:
    """The variables of the FMU ``variant`` of ``table`` (None: the table's own pythonfmu
    FMU), in value-reference order, under that FMU's names."""
    if variant is None:
        return tuple(FmuVariable(v, v.name, v.vr) for v in table.pythonfmu_variables())
    return tuple(FmuVariable(v, table.variant_name(v, variant), v.native_vr)
                 for v in table.native_variables() if v.native_vr is not None)


def initial_of(var: Variable) -> str | None:
    """The ``initial`` attribute of ``var``: exact for parameters, calculated for outputs
    and locals, none for inputs (FMI 2.0 allows none there)."""
    if var.causality == "parameter":
        return "exact"
    if var.causality in ("output", "local"):
        return "calculated"
    return None


def _number(value: float, vtype: str) -> str:
    return repr(float(value)) if vtype == "Real" else str(int(value))


def parameter_bounds(table: Table, var: Variable) -> tuple[str | None, str | None]:
    """(min, max) as written into the XML: the unconditional constant accept rules of the
    table (the ones the FMU's validation enforces; a rule on another parameter or with a
    condition gives no bound, and neither does an enumeration: a set of values, not a
    bound). A strict rule ``> b`` on a Real is written as its closure ``min = b`` (the FMU
    still refuses b itself); on an Integer as ``min = b + 1``."""
    if var.causality != "parameter":
        return None, None
    lo: list[float] = []
    hi: list[float] = []
    integer = var.type == "Integer"
    for check in var.checks:
        if not check.is_numeric:
            continue
        strict = 1 if integer and check.op in (">", "<") else 0
        if check.op in (">", ">="):
            lo.append(check.number + strict)
        else:
            hi.append(check.number - strict)
    return (_number(max(lo), var.type) if lo else None,
            _number(min(hi), var.type) if hi else None)


def _typed_attributes(table: Table, var: Variable) -> dict[str, str]:
    """Attributes of the ``<Real>`` / ``<Integer>`` element of ``var``."""
    attrs: dict[str, str] = {}
    if var.causality in ("input", "parameter") and var.start is not None:
        attrs["start"] = _number(var.start, var.type)
    if var.type == "Real" and var.unit not in DIMENSIONLESS:
        attrs["unit"] = var.unit
        shown = display_unit(var.unit)
        if shown is not None:
            attrs["displayUnit"] = shown
    lo, hi = parameter_bounds(table, var)
    if lo is not None:
        attrs["min"] = lo
    if hi is not None:
        attrs["max"] = hi
    return attrs


def default_experiment_element(root: Element, experiment: Experiment) -> Element:
    """``<DefaultExperiment>`` under ``root``: start, stop and step of ``experiment`` (s);
    the same element in FMI 2.0 and 3.0."""
    return SubElement(root, "DefaultExperiment", {"startTime": repr(float(experiment.start)),
                                                  "stopTime": repr(float(experiment.stop)),
                                                  "stepSize": repr(float(experiment.step))})


def variable_attributes(table: Table, f: FmuVariable) -> dict[str, str]:
    """The attributes FMI 2.0's ScalarVariable and FMI 3.0's typed variables share: name,
    valueReference, description, causality, variability and (where declared) initial."""
    var = f.var
    attrs = {"name": f.name, "valueReference": str(f.vr),
             "description": table.full_description(var), "causality": var.causality,
             "variability": var.variability}
    initial = initial_of(var)
    if initial is not None:
        attrs["initial"] = initial
    return attrs


def model_description_xml(table: Table, guid: str, *, model_identifier: str, description: str,
                      variant: str | None, cosimulation: Mapping[str, str],
                      generation_tool: str, experiment: Experiment = DEFAULT_EXPERIMENT,
                      log_categories: Sequence[tuple[str, str]] = (),
                      source_files: Sequence[str] = (),
                      info: PackageInfo | None = None,
                      model_exchange: Mapping[str, str] | None = None) -> bytes:
    """The complete modelDescription.xml of the FMU ``variant`` of ``table`` (None: its
    pythonfmu FMU). ``cosimulation``: the ``<CoSimulation>`` attributes after
    ``modelIdentifier`` (the binary's capabilities); ``model_exchange``: the
    ``<ModelExchange>`` attributes after ``modelIdentifier`` (None: Co-Simulation only);
    ``source_files``: the C files in ``sources/``; ``log_categories``: (name, description)
    pairs."""
    info = info or package_info()
    variables = fmu_variables(table, variant)
    me = model_exchange is not None
    index_of = {f.var.name: i for i, f in enumerate(variables, start=1)}
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": model_identifier, "guid": guid,
        "description": description, "author": info.author, "version": info.version,
        "copyright": info.copyright, "license": info.license,
        "generationTool": generation_tool, "variableNamingConvention": "flat",
        "numberOfEventIndicators": str(len(table.event_indicators) if me else 0)})
    interfaces = [("CoSimulation", cosimulation)]
    if model_exchange is not None:
        interfaces.insert(0, ("ModelExchange", model_exchange))
    for tag, capabilities in interfaces:
        element = SubElement(root, tag, {"modelIdentifier": model_identifier, **capabilities})
        if source_files:
            files = SubElement(element, "SourceFiles")
            for name in source_files:
                SubElement(files, "File", {"name": name})
    root.append(unit_definitions_element(
        {f.var.unit for f in variables
         if f.var.type == "Real" and f.var.unit not in DIMENSIONLESS}))
    if log_categories:
        categories = SubElement(root, "LogCategories")
        for name, text in log_categories:
            SubElement(categories, "Category", {"name": name, "description": text})
    default_experiment_element(root, experiment)
    model_variables = SubElement(root, "ModelVariables")
    for f in variables:
        var = f.var
        element = SubElement(model_variables, "ScalarVariable", variable_attributes(table, f))
        typed = _typed_attributes(table, var)
        if me and var.derivative is not None:
            typed["derivative"] = str(index_of[var.derivative])
        SubElement(element, var.type, typed)
    structure = SubElement(root, "ModelStructure")
    outputs = [str(index) for index, f in enumerate(variables, start=1)
               if f.var.causality == "output"]
    derivatives = [str(index) for index, f in enumerate(variables, start=1)
                   if me and f.var.derivative is not None]
    states = {str(index_of[f.var.derivative]) for f in variables
              if me and f.var.derivative is not None}
    initial = sorted(set(outputs) | set(derivatives) | states, key=int)
    if outputs:
        listed = SubElement(structure, "Outputs")
        for index in outputs:
            SubElement(listed, "Unknown", {"index": index} if me
                       else {"index": index, "dependencies": ""})
    if derivatives:
        listed = SubElement(structure, "Derivatives")
        for index in derivatives:
            SubElement(listed, "Unknown", {"index": index})
    if initial:
        initial_unknowns = SubElement(structure, "InitialUnknowns")
        for index in initial:
            SubElement(initial_unknowns, "Unknown", {"index": index})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def pythonfmu_model_description(xml: bytes, table: Table, guid: str,
                                experiment: Experiment = DEFAULT_EXPERIMENT) -> bytes:
    """The modelDescription.xml of a pythonfmu FMU, written from ``table`` by
    :func:`model_description` after checking pythonfmu's own ``xml`` against it.

    Every ScalarVariable pythonfmu wrote must be the table row of its value reference (same
    name, causality and type: pythonfmu numbers them in registration order, and its binary
    serves them so). Kept from pythonfmu's XML: the ``<CoSimulation>`` capabilities (with
    ``needsExecutionTool="true"``), ``<LogCategories>`` and the generation tool (named
    after the project's). RuntimeError on a mismatch.
    """
    root = ET.fromstring(xml)
    scalars = list(root.iter("ScalarVariable"))
    rows = table.pythonfmu_variables()
    if len(scalars) != len(rows):
        raise RuntimeError(f"{table.model_identifier}: pythonfmu wrote {len(scalars)} "
                           f"variables, the table has {len(rows)}")
    for element, var in zip(scalars, rows, strict=True):
        got = (int(element.get("valueReference", "-1")), element.get("name"),
               element.get("causality"), element[0].tag)
        want = (var.vr, var.name, var.causality, var.type)
        if got != want:
            raise RuntimeError(f"{table.model_identifier}: variable {got} of pythonfmu's "
                               f"model description is {want} in {table.path}")
    cosim = root.find("CoSimulation")
    if cosim is None:
        raise RuntimeError(f"{table.model_identifier}: pythonfmu wrote no <CoSimulation>")
    capabilities = {k: v for k, v in cosim.attrib.items() if k != "modelIdentifier"}
    capabilities["needsExecutionTool"] = "true"
    categories = [(c.get("name", ""), c.get("description", ""))
                  for c in root.iter("Category")]
    info = package_info()
    return model_description_xml(
        table, guid, model_identifier=cosim.get("modelIdentifier", table.model_identifier),
        description=table.description, variant=None,
        cosimulation=capabilities, experiment=experiment, log_categories=categories,
        generation_tool=f"ehss-cosim {info.version} with {root.get('generationTool')}",
        info=info)
