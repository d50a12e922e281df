"""Every FMU's modelDescription.xml follows FMI 2.0 as the standard intends, and carries
its documentation and licence.

* The rules that matter to a host (tests/support/fmi2_rules.py) hold on every delivered
  FMU (``fmus/``: tests/test_deliverables.py holds it equal to a fresh build) and on the
  SSP's generated source FMU; fmpy's reader (schema and model structure) and ``fmpy
  validate`` find nothing.
* Each rule catches its fault: a good XML mutated once per rule gives that rule's message.
* The XML says what the table says (starts round-trip exact, min/max of the constant
  accept rules, display units, the package's version, licence and default experiment, the
  Model Exchange states, derivatives and event indicators of the native plant), and the
  Co-Simulation behaviour behind ``dependencies=""`` holds: setting an input between steps
  changes no output, in the pythonfmu and the native FMUs (the native plant declares no
  dependencies, as its Model Exchange outputs may depend directly on an input).
* ``documentation/index.html`` holds the equations and every variable; the licence is the
  repository's ``LICENSE``.
"""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable
from html.parser import HTMLParser
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from controller_fmu.build import table as controller_table
from fmu_common.fmu_docs import LICENSE_MEMBER, PYTHONFMU_LICENSE_MEMBER
from fmu_common.model_description import DISPLAY_UNITS, fmu_variables, parameter_bounds
from fmu_common.package_info import DEFAULT_EXPERIMENT, generated_files, package_info
from fmu_common.variables import Table
from orchestration.apps.ssp.source_fmu.native import table as source_table
from orchestration.master.fmi import logging_callbacks, release
from plant_fmu.build import table as plant_table
from support.fmi2_rules import problems

ROOT = Path(__file__).resolve().parents[1]
FMU_DIR = ROOT / "fmus"
#: Every delivered FMU: (file, its table, its variant, a pythonfmu FMU?).
DELIVERED: dict[str, tuple[Callable[[], Table], str | None, bool]] = {
    "EhssPlant.fmu": (plant_table, None, True),
    "EhssController.fmu": (controller_table, None, True),
    "EhssPlantNative.fmu": (plant_table, "native", False),
    "AcmeServoCylinder.fmu": (plant_table, "vendor", False),
    "EhssControllerNative.fmu": (controller_table, "native", False),
    "EhssSourceNative.fmu": (source_table, "native", False),
}


def _member(fmu: Path, name: str) -> bytes:
    with zipfile.ZipFile(fmu) as zf:
        return zf.read(name)


def _xml(name: str) -> bytes:
    return _member(FMU_DIR / name, "modelDescription.xml")


@pytest.fixture(scope="module")
def source_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The SSP's generated pythonfmu source ``EhssSource.fmu`` for a short table."""
    from orchestration.apps.ssp.source_fmu import build_source_fmu
    from orchestration.apps.ssp.source_table import SignalTable

    signals = SignalTable(t0=0.0, h=0.001, columns={"x_ref": [0.035, 0.036, 0.037],
                                                     "F_ext": [0.0, 1.0, 2.0]},
                          units={"x_ref": "m", "F_ext": "N"},
                          descriptions={"x_ref": "desired position", "F_ext": "load"})
    return build_source_fmu(signals, tmp_path_factory.mktemp("source"))


# -- the rules hold on every FMU -----------------------------------------------------------

@pytest.mark.parametrize("name", sorted(DELIVERED))
def test_delivered_fmu_follows_the_rules(name: str) -> None:
    assert problems(_xml(name)) == []
    read_model_description(str(FMU_DIR / name), validate=True,
                           validate_variable_names=True, validate_model_structure=True)
    assert validate_fmu(str(FMU_DIR / name)) == []


def test_generated_source_fmu_follows_the_rules(source_fmu: Path) -> None:
    xml = _member(source_fmu, "modelDescription.xml")
    assert problems(xml) == []
    assert validate_fmu(str(source_fmu)) == []
    root = ET.fromstring(xml)
    assert root.find("CoSimulation").get("needsExecutionTool") == "true"
    assert dict(root.find("DefaultExperiment").attrib) == {
        "startTime": "0.0", "stopTime": "0.002", "stepSize": "0.001"}
    assert [sv.get("initial") for sv in root.iter("ScalarVariable")] == ["calculated"] * 2
    html = _member(source_fmu, "documentation/index.html").decode()
    assert "linear between rows" in html and "x_ref" in html


# -- each rule catches its fault -------------------------------------------------------------

def _variable(root: ET.Element, name: str) -> ET.Element:
    return next(sv for sv in root.iter("ScalarVariable") if sv.get("name") == name)


def _typed(root: ET.Element, name: str) -> ET.Element:
    return _variable(root, name)[0]


def _drop_first(root: ET.Element, path: str) -> None:
    parent = root.find(path)
    parent.remove(parent[0])


def _make_continuous_local(root: ET.Element, name: str) -> None:
    variable = _variable(root, name)
    variable.attrib.update({"causality": "local", "variability": "continuous"})
    variable.attrib.pop("initial")
    _typed(root, name).attrib.pop("start")


#: (what is broken, the mutation of EhssPlantNative's XML, a word of the expected message).
MUTATIONS: list[tuple[str, Callable[[ET.Element], None], str]] = [
    ("duplicate name", lambda r: _variable(r, "F_ext").set("name", "u"), "name used twice"),
    ("duplicate value reference", lambda r: _variable(r, "x").set("valueReference", "0"),
     "value reference 0 of type Real"),
    ("illegal causality/variability", lambda r: _variable(r, "m").set("variability",
                                                                     "continuous"),
     "not a legal combination"),
    ("integer continuous", lambda r: _make_continuous_local(r, "seed"), "needs a Real"),
    ("initial on an input", lambda r: _variable(r, "u").set("initial", "exact"),
     "initial 'exact' is not allowed"),
    ("parameter calculated", lambda r: _variable(r, "m").set("initial", "calculated"),
     "initial 'calculated' is not allowed"),
    ("output exact without start", lambda r: _variable(r, "x").set("initial", "exact"),
     "start required"),
    ("parameter without start", lambda r: _typed(r, "m").attrib.pop("start"),
     "start required"),
    ("calculated output with start", lambda r: _typed(r, "x").set("start", "0.0"),
     "start not allowed"),
    ("output missing from Outputs", lambda r: _drop_first(r, "ModelStructure/Outputs"),
     "ModelStructure/Outputs: expected"),
    ("output listed twice", lambda r: r.find("ModelStructure/Outputs").append(
        ET.Element("Unknown", {"index": "3", "dependencies": ""})), "listed twice"),
    ("index beyond the variables", lambda r: r.find("ModelStructure/Outputs")[0].set(
        "index", "999"), "is no variable"),
    ("Outputs lists a parameter", lambda r: r.find("ModelStructure/Outputs")[0].set(
        "index", "20"), "not allowed ['20']"),
    ("Outputs out of order", lambda r: r.find("ModelStructure/Outputs").insert(
        0, r.find("ModelStructure/Outputs")[-1]), "not in index order"),
    ("output depends on a parameter", lambda r: r.find("ModelStructure/Outputs")[0].set(
        "dependencies", "20"), "depends on 20"),
    ("output missing from InitialUnknowns",
     lambda r: _drop_first(r, "ModelStructure/InitialUnknowns"),
     "ModelStructure/InitialUnknowns: expected"),
    ("no InitialUnknowns", lambda r: r.find("ModelStructure").remove(
        r.find("ModelStructure/InitialUnknowns")), "InitialUnknowns: expected"),
    ("initial unknown depends on an output", lambda r: r.find(
        "ModelStructure/InitialUnknowns")[0].set("dependencies", "4"), "depends on 4"),
    ("undefined unit", lambda r: _typed(r, "x").set("unit", "furlong"),
     "unit 'furlong' not in"),
    ("undefined display unit", lambda r: _typed(r, "x").set("displayUnit", "inch"),
     "displayUnit 'inch'"),
    ("unit without base unit", lambda r: r.find("UnitDefinitions/Unit").remove(
        r.find("UnitDefinitions/Unit/BaseUnit")), "has no <BaseUnit>"),
    ("start below min", lambda r: _typed(r, "m").set("min", "5.0"), "min <= start <= max"),
    ("start above max", lambda r: _typed(r, "m").set("max", "1.0"), "min <= start <= max"),
    ("derivative missing from Derivatives", lambda r: _drop_first(
        r, "ModelStructure/Derivatives"), "ModelStructure/Derivatives: expected"),
    ("derivative of a parameter", lambda r: _typed(r, "a").set("derivative", "20"),
     "is no continuous Real variable"),
    ("state missing from InitialUnknowns", lambda r: r.find(
        "ModelStructure/InitialUnknowns").remove(next(
            u for u in r.find("ModelStructure/InitialUnknowns")
            if _index_name(r, u.get("index")) == "spool_x")),
     "ModelStructure/InitialUnknowns: expected"),
    ("no default experiment", lambda r: r.remove(r.find("DefaultExperiment")),
     "no <DefaultExperiment>"),
    ("empty default experiment", lambda r: r.find("DefaultExperiment").set("stopTime", "0"),
     "startTime < stopTime"),
]


@pytest.mark.parametrize(("fault", "mutate", "message"), MUTATIONS,
                         ids=[m[0] for m in MUTATIONS])
def test_each_rule_catches_its_fault(fault: str, mutate: Callable[[ET.Element], None],
                                     message: str) -> None:
    root = ET.fromstring(_xml("EhssPlantNative.fmu"))
    mutate(root)
    found = problems(ET.tostring(root))
    assert any(message in line for line in found), (fault, found)


# -- the XML says what the table says --------------------------------------------------------

@pytest.mark.parametrize("name", sorted(DELIVERED))
def test_xml_is_the_table(name: str) -> None:
    table_of, variant, python = DELIVERED[name]
    table = table_of()
    root = ET.fromstring(_xml(name))
    info = package_info()
    assert {k: root.get(k) for k in ("version", "author", "license", "copyright")} == {
        "version": info.version, "author": info.author, "license": "MIT",
        "copyright": info.copyright}
    assert root.find("CoSimulation").get("needsExecutionTool") == str(python).lower()
    experiment = root.find("DefaultExperiment")
    assert [float(experiment.get(k)) for k in ("startTime", "stopTime", "stepSize")] == [
        DEFAULT_EXPERIMENT.start, DEFAULT_EXPERIMENT.stop, DEFAULT_EXPERIMENT.step]
    declared = {sv.get("name"): sv for sv in root.iter("ScalarVariable")}
    expected = fmu_variables(table, variant)
    assert list(declared) == [f.name for f in expected]
    for f in expected:
        var, typed = f.var, declared[f.name][0]
        assert int(declared[f.name].get("valueReference")) == f.vr
        if var.causality in ("input", "parameter"):
            value = float(typed.get("start")) if var.type == "Real" else int(typed.get("start"))
            assert value == var.start and typed.get("start") == (
                repr(var.start) if var.type == "Real" else str(var.start)), f.name
        else:
            assert typed.get("start") is None and declared[f.name].get("initial") == \
                "calculated", f.name
        assert (typed.get("min"), typed.get("max")) == parameter_bounds(table, var), f.name
        if var.unit in DISPLAY_UNITS:
            assert typed.get("displayUnit") == DISPLAY_UNITS[var.unit][0], f.name
    units = {u.get("name"): u for u in root.iter("Unit")}
    for unit, (shown, factor) in DISPLAY_UNITS.items():
        if unit in units:
            assert [(d.get("name"), float(d.get("factor"))) for d in
                    units[unit].iter("DisplayUnit")] == [(shown, factor)]
    if not python:
        files = [f.get("name") for f in root.find("CoSimulation").iter("File")]
        me = root.find("ModelExchange")
        if me is not None:  # the same sources serve both interfaces
            assert [f.get("name") for f in me.iter("File")] == files
            assert root.get("numberOfEventIndicators") == str(len(table.event_indicators))
            assert [table.variant_name(v, variant) for _s, v in table.states()] == [
                _index_name(root, u.get("index")) for u in root.find(
                    "ModelStructure/Derivatives")]
        with zipfile.ZipFile(FMU_DIR / name) as zf:
            shipped = sorted(n[len("sources/"):] for n in zf.namelist()
                             if n.startswith("sources/") and n.endswith(".c"))
        assert files == shipped


def _index_name(root: ET.Element, index: str) -> str:
    return list(root.iter("ScalarVariable"))[int(index) - 1].get("name")


def test_bounds_are_the_validations() -> None:
    """min/max come from the constant rules only: strict Real rules as their closure, strict
    Integer rules one step in; enumerations (a set of values), rules that name another
    parameter or hold under a condition give none."""
    plant, controller = plant_table(), controller_table()
    assert parameter_bounds(plant, plant["m"]) == ("0.0", None)            # > 0
    assert parameter_bounds(plant, plant["B"]) == ("0.0", None)            # >= 0
    assert parameter_bounds(plant, plant["rk4_core"]) == (None, None)      # 0, 1, 2
    assert parameter_bounds(controller, controller["dac_bits"]) == ("0", "32")
    assert parameter_bounds(controller, controller["algorithm"]) == (None, None)
    conditional = [v for v in (*plant.model_parameters, *controller.model_parameters)
                   if v.checks and not any(c.is_numeric for c in v.checks)]
    assert conditional, "the tables have rules that are not constant bounds"
    for var in conditional:
        table = plant if var in plant.variables else controller
        assert parameter_bounds(table, var) == (None, None), var.name
    assert parameter_bounds(plant, plant["x"]) == (None, None)             # an output


def test_default_experiment_is_the_paper_scenarios() -> None:
    scenario = tomllib.loads((ROOT / "scenarios" / "paper_no_load.toml").read_text())
    assert (DEFAULT_EXPERIMENT.start, DEFAULT_EXPERIMENT.stop, DEFAULT_EXPERIMENT.step) == (
        0.0, scenario["stop_time"], scenario["step"])


def test_licence_is_the_repositorys() -> None:
    """The package's copy is fresh, pyproject.toml names the licence LICENSE holds, and
    every FMU carries it (pythonfmu's beside it in the pythonfmu FMUs)."""
    assert all(g.is_fresh() for g in generated_files(ROOT)), \
        "fmu_common/LICENSE.txt is stale: python -m fmu_common.package_info --generate"
    text = (ROOT / "LICENSE").read_text()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and text.startswith("MIT License\n")
    assert package_info().copyright in text.splitlines()
    for name, (_table, _variant, python) in DELIVERED.items():
        with zipfile.ZipFile(FMU_DIR / name) as zf:
            assert zf.read(LICENSE_MEMBER).decode() == text, name
            assert (PYTHONFMU_LICENSE_MEMBER in zf.namelist()) == python, name


class _Cells(HTMLParser):
    """The text of every ``<td>`` and of every ``<pre>`` of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.cells: list[str] = []
        self.pre: list[str] = []
        self._in: str | None = None

    def handle_starttag(self, tag: str, attrs: list) -> None:
        if tag in ("td", "pre"):
            self._in = tag
            (self.cells if tag == "td" else self.pre).append("")

    def handle_endtag(self, tag: str) -> None:
        self._in = None if tag == self._in else self._in

    def handle_data(self, data: str) -> None:
        if self._in is not None:
            target = self.cells if self._in == "td" else self.pre
            target[-1] += data


@pytest.mark.parametrize("name", sorted(DELIVERED))
def test_documentation_has_the_equations_and_every_variable(name: str) -> None:
    table_of, variant, _python = DELIVERED[name]
    table = table_of()
    page = _Cells()
    page.feed(_member(FMU_DIR / name, "documentation/index.html").decode("utf-8"))
    assert page.pre == [table.equations.strip()]
    for f in fmu_variables(table, variant):
        assert f.name in page.cells and table.full_description(f.var) in page.cells, f.name
        if f.var.unit in DISPLAY_UNITS:
            assert DISPLAY_UNITS[f.var.unit][0] in page.cells
    if table is plant_table():
        for number in ("Eq. (1)", "Eq. (2)", "Eq. (3)", "Eq. (5)", "Eq. (7)"):
            assert number in page.pre[0], number
    if table is controller_table():
        for number in ("Eq. (13)", "Eq. (23)", "Eq. (28)", "Eqs. 22, 27"):
            assert number in page.pre[0], number


# -- dependencies="" is behaviour ------------------------------------------------------------

def _outputs_ignore_inputs(path: Path, work: Path) -> None:
    """After initialisation and after a step, setting every input to another value changes
    no output until the next doStep."""
    md = read_model_description(path)
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"
               and v.type == "Real"]
    messages: list[str] = []
    callbacks, key = logging_callbacks(lambda _status, text: messages.append(text))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(work)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="dep")
    slave.instantiate(callbacks=callbacks)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for step in range(3):
            before = slave.getReal(outputs)
            slave.setReal(inputs, [0.01 * (step + 1)] * len(inputs))
            assert slave.getReal(outputs) == before, (path.name, step)
            slave.doStep(step * 0.001, 0.001)
        assert all(math.isfinite(y) for y in slave.getReal(outputs)), messages
        slave.terminate()
    finally:
        slave.freeInstance()
        release(key)


@pytest.mark.parametrize("fixture", ["plant_fmu_path", "controller_fmu_path",
                                     "native_plant_fmu_path", "native_controller_fmu_path"])
def test_outputs_do_not_depend_directly_on_inputs(fixture: str, tmp_path: Path,
                                                  request: pytest.FixtureRequest) -> None:
    _outputs_ignore_inputs(request.getfixturevalue(fixture), tmp_path)
