"""The SSP import on packages shaped as other tools write them: the declared time grid,
nested systems and system connectors, ParameterMapping, SSP 2.0 documents, and messages
that name the package file, the line and the element.

Oracles: the same system written flat (bit for bit in this project's master), fmpy's SSP
runner on both shapes, libcosim on the flat one.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestration.apps.ssp.reader import read_ssp
from orchestration.apps.ssp.run_ssp import run_package
from orchestration.apps.ssp.writer import write_ssp
from orchestration.errors import UserInputError
from support import ssp_packages as sp
from support.fmi1_fmu import build_fmi1_fmu
from support.refusing_fmu import build_refusing_fmu
from support.tiny_fmus import build_tiny_controller, build_tiny_plant

STOP, STEP = 0.1, 0.005
OSP = ('<ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">'
       '<osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{step}"/></osp:Algorithm>'
       '</ssc:Annotation></ssd:Annotations>')


@pytest.fixture(scope="module")
def tiny_fmus(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("tiny")
    return build_tiny_plant(d, suffix="Imp"), build_tiny_controller(d, suffix="Imp")


def package(tmp_path: Path, tiny_fmus, system: str, experiment: str | None = None,
            name: str = "p.ssp", files: dict[str, str] | None = None,
            version: str = "1.0") -> Path:
    exp = experiment if experiment is not None else (
        f'<ssd:DefaultExperiment startTime="0.0" stopTime="{STOP}">'
        f'{OSP.format(step=STEP)}</ssd:DefaultExperiment>')
    return sp.write_package(tmp_path / name, sp.ssd(system, exp, version=version),
                            list(tiny_fmus), files)


def flat(tmp_path, tiny_fmus, **kw) -> Path:
    kw.setdefault("ctrl_bindings", sp.inline_binding({"Kp": 30.0}))
    return package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus, **kw), name="flat.ssp")


def user_error(call) -> str:
    with pytest.raises(UserInputError) as info:
        call()
    text = str(info.value)
    assert "\n" not in text
    return text


# -- the time grid ---------------------------------------------------------------------------

def test_the_osp_annotation_gives_the_step(tiny_fmus, tmp_path):
    ssp = flat(tmp_path, tiny_fmus)
    desc = read_ssp(ssp, tmp_path / "x")
    assert desc.step_size == STEP and "com.opensimulationplatform" in desc.step_origin
    result = run_package(ssp)
    assert result.run_info["step_from"] == desc.step_origin
    # run.json names each FMU inside the package, not the folder it ran from
    assert result.run_info["fmus"]["plant"]["path"] == f"{ssp}!/resources/{tiny_fmus[0].name}"
    frame = result.frame
    assert len(frame) == round(STOP / STEP) + 1
    assert frame["time"].iloc[1] == STEP


def test_the_exported_osp_annotation_alone_gives_the_step(tiny_fmus, tmp_path):
    """``ehss export-ssp`` writes both annotations; without this project's, libcosim's
    still gives the step."""
    from orchestration.apps.ssp.fmu_info import fmu_component
    from orchestration.apps.ssp.model import Connection, SystemDescription

    p, c = fmu_component("plant", tiny_fmus[0], {}), fmu_component("ctrl", tiny_fmus[1], {})
    desc = SystemDescription("t", [p, c], [Connection("ctrl", "u", "plant", "u")],
                             stop_time=0.1, step_size=0.004)
    ssp = write_ssp(desc, tmp_path / "t.ssp")
    with zipfile.ZipFile(ssp) as zf:
        text = zf.read("SystemStructure.ssd").decode()
    start = text.index('<ssc:Annotation type="org.ehss-cosim.master"')
    end = text.index("</ssc:Annotation>", start) + len("</ssc:Annotation>")
    stripped = sp.write_package(tmp_path / "s.ssp", text[:start] + text[end:], list(tiny_fmus))
    assert "org.ehss-cosim.master" not in text[:start] + text[end:]
    back = read_ssp(stripped, tmp_path / "x")
    assert back.step_size == 0.004 and back.step_origin.startswith("the com.open")


def test_without_a_declared_step_the_refusal_names_the_default(tiny_fmus, tmp_path):
    ssp = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus),
                  '<ssd:DefaultExperiment startTime="0.0" stopTime="0.0105"/>')
    text = user_error(lambda: run_package(ssp))
    assert "step 0.001 s (the default: the package declares no step; set one with " \
           "--set step=S) does not divide" in text
    assert len(run_package(ssp, {"step": 0.0005}).frame) == 22


def test_a_declared_step_that_does_not_divide_says_who_declared_it(tiny_fmus, tmp_path):
    ssp = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus),
                  f'<ssd:DefaultExperiment startTime="0.0" stopTime="0.1">'
                  f'{OSP.format(step=0.003)}</ssd:DefaultExperiment>')
    text = user_error(lambda: run_package(ssp))
    assert "step 0.003 s (from the com.opensimulationplatform FixedStepAlgorithm " \
           "annotation) does not divide" in text


def test_a_start_time_without_stop_time_says_so(tiny_fmus, tmp_path):
    ssp = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus),
                  '<ssd:DefaultExperiment startTime="10.0"/>')
    text = user_error(lambda: run_package(ssp))
    assert "DefaultExperiment: no stopTime" in text and "--set stop_time=" in text
    assert "-9.0" not in text
    frame = run_package(ssp, {"stop_time": 10.01, "step": 0.005}).frame
    assert frame["time"].iloc[0] == 10.0 and len(frame) == 3


@pytest.mark.integration  # libcosim
def test_libcosim_starts_at_the_package_start_time_too(tiny_fmus, tmp_path):
    """libcosim reads DefaultExperiment's startTime as the import does: its clock (integer
    nanoseconds) gives every row the time of this project's exact grid t_k = t0 + k h, and
    the trace agrees (Jacobi) within 1e-15 m. (The stop time has no third-party reader
    to compare with: libcosim and fmpy's runner step as many steps as they are told.)"""
    from orchestration.apps.ssp import third_party as tp

    ssp = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus),
                  f'<ssd:DefaultExperiment startTime="10.0" stopTime="10.1">'
                  f'{OSP.format(step=STEP)}</ssd:DefaultExperiment>')
    ours = run_package(ssp, {"algorithm": "jacobi"}).frame
    assert ours["time"].iloc[0] == 10.0 and ours["time"].iloc[-1] == 10.1
    ref = tp.run_libcosim(ssp, STEP, round(0.1 / STEP), ["plant.x"])
    np.testing.assert_array_equal(ref.time_ns, np.round(ours["time"].to_numpy()[1:] * 1e9))
    assert np.ptp(ref.values[:, 0]) > 0
    np.testing.assert_allclose(ours["plant.x"].to_numpy()[1:], ref.values[:, 0], rtol=0,
                               atol=1e-15)


def test_a_step_size_decimation_factor_is_refused(tiny_fmus, tmp_path):
    annotated = sp.flat_system(*tiny_fmus).replace(
        "</ssd:Connectors>", '</ssd:Connectors><ssd:Annotations><ssc:Annotation '
        'type="com.opensimulationplatform"><osp:StepSizeDecimationFactor value="2"/>'
        "</ssc:Annotation></ssd:Annotations>", 1)
    text = user_error(lambda: read_ssp(package(tmp_path, tiny_fmus, annotated),
                                       tmp_path / "x"))
    assert "System 'top'/Component 'plant': StepSizeDecimationFactor '2' is not " \
           "supported" in text


# -- messages ----------------------------------------------------------------------------------

def test_an_ssv_in_another_namespace_names_both(tiny_fmus, tmp_path):
    old = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    ssv = sp.values({"x0": 0.02}).replace("ssv:", "v:").replace(
        "<v:ParameterSet ", '<v:ParameterSet xmlns:v="urn:other:ssv" ', 1)
    binding = ('<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/>'
               '</ssd:ParameterBindings>')
    ssp = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus, plant_bindings=binding),
                  files={"resources/p.ssv": ssv})
    text = user_error(lambda: read_ssp(ssp, tmp_path / "x"))
    assert f"{ssp}: resources/p.ssv line 1:" in text
    assert f"namespace {old}, found ParameterSet in namespace urn:other:ssv" in text


def test_a_refused_transformation_names_file_line_and_element(tiny_fmus, tmp_path):
    mapped = sp.flat_system(*tiny_fmus, u_inner='<ssc:BooleanMappingTransformation/>')
    ssp = package(tmp_path, tiny_fmus, mapped)
    text = user_error(lambda: read_ssp(ssp, tmp_path / "x"))
    assert (f"{ssp}: SystemStructure.ssd line 3: System 'top'/Connection ctrl.u -> plant.u:"
            " BooleanMappingTransformation is not supported") in text


def test_a_refused_mapping_transformation_names_file_line_and_element(tiny_fmus, tmp_path):
    mapping = ('<ssd:ParameterMapping><ssm:ParameterMapping>\n<ssm:MappingEntry '
               'source="x0" target="x0">\n<ssc:BooleanMappingTransformation/>'
               '</ssm:MappingEntry></ssm:ParameterMapping></ssd:ParameterMapping>')
    ssp = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, plant_bindings=sp.inline_binding({"x0": 0.02}, mapping)))
    text = user_error(lambda: read_ssp(ssp, tmp_path / "x"))
    assert (f"{ssp}: SystemStructure.ssd line 5: ssc:BooleanMappingTransformation: "
            "BooleanMappingTransformation is not supported") in text


def test_an_fmu_that_refuses_to_instantiate_is_named_inside_the_package(tiny_fmus, tmp_path):
    refusing = build_refusing_fmu(tiny_fmus[0], tmp_path)
    ssp = package(tmp_path, (refusing, tiny_fmus[1]),
                  sp.flat_system(refusing, tiny_fmus[1]))
    text = user_error(lambda: run_package(ssp))
    assert f"{ssp}!/resources/LicensedPlant.fmu" in text
    assert "license file not found" in text and "instantiation aborted" not in text
    assert "ehss-ssp-" not in text  # not the temporary folder it ran from
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "run", str(ssp), "-o",
                           str(tmp_path / "out"), "-q", "--no-plots"],
                          capture_output=True, text=True, check=False, cwd=tmp_path)
    assert proc.returncode == 2 and "license file not found" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


# -- nested systems and system connectors ------------------------------------------------------

def test_nested_systems_flatten_to_the_flat_system(tiny_fmus, tmp_path):
    nested = package(tmp_path, tiny_fmus, sp.nested_system(*tiny_fmus), name="nested.ssp")
    desc = read_ssp(nested, tmp_path / "x")
    assert [c.name for c in desc.components] == ["loop.plant", "loop.ctl.ctrl"]
    assert desc.component("loop.ctl.ctrl").parameters == {"Kp": 30.0}  # outer binding wins
    assert {(c.start_element, c.start_connector, c.end_element, c.end_connector)
            for c in desc.connections} == {("loop.plant", "x_meas", "loop.ctl.ctrl", "x_meas"),
                                           ("loop.ctl.ctrl", "u", "loop.plant", "u")}
    a = run_package(nested).frame
    b = run_package(flat(tmp_path, tiny_fmus)).frame
    assert a["loop.plant.x"].iloc[-1] != a["loop.plant.x"].iloc[0]  # the loop moves
    np.testing.assert_array_equal(a["loop.plant.x"].to_numpy(), b["plant.x"].to_numpy())
    np.testing.assert_array_equal(a["loop.ctl.ctrl.u"].to_numpy(), b["ctrl.u"].to_numpy())
    # nested names in --set: the longest component name that prefixes the key
    heavier = run_package(nested, {"loop.plant.m": 20.0}).frame["loop.plant.x"]
    assert heavier.iloc[-1] != a["loop.plant.x"].iloc[-1]


@pytest.mark.integration  # fmpy's runner
def test_fmpy_runs_the_nested_and_the_flat_package_alike(tiny_fmus, tmp_path):
    """fmpy's SSP runner traces connections through system connectors as the import does:
    its trace of the nested package equals its trace of the flat one, bit for bit."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    def pset(prefix: str) -> ParameterSet:
        return ParameterSet(name="p", parameters=[
            Parameter(name=f"{prefix}plant.x0", type="Real", value=0.02),
            Parameter(name=f"{prefix}{'ctl.' if prefix else ''}ctrl.Kp", type="Real",
                      value=30.0)])

    nested = package(tmp_path, tiny_fmus, sp.nested_system(*tiny_fmus), name="nested.ssp")
    a = simulate_ssp(str(nested), stop_time=STOP, step_size=STEP, parameter_set=pset("loop."))
    b = simulate_ssp(str(flat(tmp_path, tiny_fmus)), stop_time=STOP, step_size=STEP,
                     parameter_set=pset(""))
    assert np.ptp(b["plant.x"]) > 0
    np.testing.assert_array_equal(a["loop.plant.x"], b["plant.x"])
    np.testing.assert_array_equal(a["position"], b["plant.x"])  # the top system's output


@pytest.mark.integration  # libcosim
def test_libcosim_agrees_with_the_flat_package_in_jacobi(tiny_fmus, tmp_path):
    """The flat form that the nested package runs as, in libcosim (Jacobi) against this
    project's Jacobi run of the nested package."""
    from orchestration.apps.ssp import third_party as tp

    n = round(STOP / STEP)
    ref = tp.run_libcosim(flat(tmp_path, tiny_fmus), STEP, n, ["plant.x", "ctrl.u"]).values
    nested = package(tmp_path, tiny_fmus, sp.nested_system(*tiny_fmus), name="nested.ssp")
    ours = run_package(nested, {"algorithm": "jacobi"}).frame
    assert np.ptp(ref[:, 0]) > 0
    np.testing.assert_allclose(ours["loop.plant.x"].to_numpy()[1:], ref[:, 0], rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(ours["loop.ctl.ctrl.u"].to_numpy()[1:], ref[:, 1], rtol=0,
                               atol=1e-12)


def test_an_undriven_system_input_leaves_the_component_input_at_its_start(tiny_fmus,
                                                                          tmp_path):
    system = sp.flat_system(*tiny_fmus).replace(
        '<ssd:System name="top">',
        f'<ssd:System name="top"><ssd:Connectors>{sp.connector("force", "input")}'
        '</ssd:Connectors>').replace(
        "</ssd:Connections>", sp.connection(None, "force", "plant", "F_ext") +
        "</ssd:Connections>")
    desc = read_ssp(package(tmp_path, tiny_fmus, system), tmp_path / "x")
    assert all(c.end_connector != "F_ext" for c in desc.connections)
    assert len(desc.connections) == 2


def _mass_parameter_system(tiny_fmus) -> str:
    """The flat system with a system parameter connector ``mass`` (bound to 7.5 kg on the
    system) connected to the plant's ``m``."""
    return sp.flat_system(*tiny_fmus).replace(
        '<ssd:System name="top">',
        f'<ssd:System name="top"><ssd:Connectors>{sp.connector("mass", "parameter")}'
        f'</ssd:Connectors>{sp.inline_binding({"mass": 7.5})}', 1).replace(
        "</ssd:Connections>", sp.connection(None, "mass", "plant", "m") +
        "</ssd:Connections>")


def test_a_system_parameter_connector_passes_its_bound_value(tiny_fmus, tmp_path):
    system = _mass_parameter_system(tiny_fmus)
    ssp = package(tmp_path, tiny_fmus, system)
    desc = read_ssp(ssp, tmp_path / "x")
    assert desc.component("plant").parameters == {"x0": 0.02, "m": 7.5}
    assert all(c.end_connector != "m" for c in desc.connections)
    # the run: the same bits as the value bound on the component itself
    direct = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, plant_bindings=sp.inline_binding({"x0": 0.02, "m": 7.5})), name="d.ssp")
    x = run_package(ssp).frame["plant.x"].to_numpy()
    np.testing.assert_array_equal(x, run_package(direct).frame["plant.x"].to_numpy())
    default_m = run_package(flat(tmp_path, tiny_fmus, ctrl_bindings="")).frame["plant.x"]
    assert np.max(np.abs(x - default_m.to_numpy())) > 1e-6


@pytest.mark.integration  # libcosim
def test_libcosim_runs_the_flat_form_of_a_system_parameter_connector_alike(tiny_fmus,
                                                                           tmp_path):
    """libcosim reads no system connectors (its parser takes flat systems) and fmpy's
    runner sets input connectors only, so the cross-check is libcosim on the flat form
    (m bound on the component) against this project's Jacobi run of the package."""
    from orchestration.apps.ssp import third_party as tp

    system = _mass_parameter_system(tiny_fmus)
    direct = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, plant_bindings=sp.inline_binding({"x0": 0.02, "m": 7.5})), name="d.ssp")
    ref = tp.run_libcosim(direct, STEP, round(STOP / STEP), ["plant.x"]).values[:, 0]
    ours = run_package(package(tmp_path, tiny_fmus, system), {"algorithm": "jacobi"}).frame
    assert np.ptp(ref) > 0
    np.testing.assert_allclose(ours["plant.x"].to_numpy()[1:], ref, rtol=0, atol=1e-15)


def test_a_system_connector_driven_twice_is_refused(tiny_fmus, tmp_path):
    system = sp.nested_system(*tiny_fmus).replace(
        sp.connection("plant", "x", None, "x"),
        sp.connection("plant", "x", None, "x") + sp.connection("plant", "v", None, "x"))
    ssp = package(tmp_path, tiny_fmus, system)
    text = user_error(lambda: read_ssp(ssp, tmp_path / "x"))
    assert "SystemStructure.ssd line 3: System 'top'/System 'loop'/Connection plant.v -> x: "\
           "system connector loop.x is driven by more than one connection" in text


# -- parameter mapping -------------------------------------------------------------------------

SSM = ('<?xml version="1.0" encoding="UTF-8"?>\n<ssm:ParameterMapping version="1.0" '
       'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" '
       'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">'
       '<ssm:MappingEntry source="gain_p" target="Kp">'
       '<ssc:LinearTransformation factor="2.0" offset="1.0"/></ssm:MappingEntry>'
       '<ssm:MappingEntry source="gain_d" target="Kd"/></ssm:ParameterMapping>\n')


def test_parameter_mapping_renames_and_transforms(tiny_fmus, tmp_path):
    ssv = ('<?xml version="1.0" encoding="UTF-8"?>\n' + sp.values(
        {"gain_p": 14.5, "gain_d": 6.0, "Kff": 0.5}).replace(
        "<ssv:ParameterSet ", '<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/'
        'SystemStructureParameterValues" ', 1))
    ctrl_b = ('<ssd:ParameterBindings><ssd:ParameterBinding source="resources/c.ssv">'
              '<ssd:ParameterMapping source="resources/c.ssm"/></ssd:ParameterBinding>'
              '</ssd:ParameterBindings>')
    inline = ('<ssd:ParameterMapping><ssm:ParameterMapping><ssm:MappingEntry '
              'source="mass_g" target="m"><ssc:LinearTransformation factor="0.001"/>'
              '</ssm:MappingEntry></ssm:ParameterMapping></ssd:ParameterMapping>')
    plant_b = sp.inline_binding({"x0": 0.02, "mass_g": 2500.0}, inline)
    mapped = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, plant_bindings=plant_b, ctrl_bindings=ctrl_b), name="mapped.ssp",
        files={"resources/c.ssv": ssv, "resources/c.ssm": SSM})
    desc = read_ssp(mapped, tmp_path / "x")
    assert desc.component("ctrl").parameters == {"Kp": 2.0 * 14.5 + 1.0, "Kd": 6.0,
                                                 "Kff": 0.5}
    assert desc.component("plant").parameters == {"x0": 0.02, "m": 0.001 * 2500.0}
    by_hand = flat(tmp_path, tiny_fmus, plant_bindings=sp.inline_binding(
        {"x0": 0.02, "m": 0.001 * 2500.0}), ctrl_bindings=sp.inline_binding(
        {"Kp": 30.0, "Kd": 6.0, "Kff": 0.5}))
    a, b = run_package(mapped).frame, run_package(by_hand).frame
    np.testing.assert_array_equal(a["plant.x"].to_numpy(), b["plant.x"].to_numpy())


@pytest.mark.integration  # fmpy's reader
def test_fmpy_reads_the_same_mapping(tiny_fmus, tmp_path):
    """fmpy validates the .ssm against the SSP 1.0 schema and reads the same entries."""
    from fmpy.ssp.ssd import read_ssd

    ctrl_b = ('<ssd:ParameterBindings><ssd:ParameterBinding>'
              '<ssd:ParameterValues>' + sp.values({"gain_p": 14.5, "gain_d": 6.0}) +
              '</ssd:ParameterValues><ssd:ParameterMapping source="resources/c.ssm"/>'
              '</ssd:ParameterBinding></ssd:ParameterBindings>')
    ssp = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus, ctrl_bindings=ctrl_b),
                  files={"resources/c.ssm": SSM})
    ssd = read_ssd(str(ssp))
    ctrl = next(e for e in ssd.system.elements if e.name == "ctrl")
    (entry_p, entry_d), = [m.mappingEntries for b in ctrl.parameterBindings
                           for m in b.parameterMapping]
    t = entry_p.transformation
    ours = read_ssp(ssp, tmp_path / "x").component("ctrl").parameters
    assert ours["Kp"] == float(t.factor) * 14.5 + float(t.offset)
    assert (entry_p.target, entry_d.target) == ("Kp", "Kd") and ours["Kd"] == 6.0


def mapping_packages(tmp_path: Path, tiny_fmus) -> tuple[Path, Path, Path]:
    """The controller's gains through the .ssv and .ssm files of a ParameterMapping
    (Kp = 2 gain_p + 1, Kd = gain_d), the same gains bound by hand, and the package
    without the gains; the plant starts at rest (x0 = 0) under F_ext = -0.5 N, so every
    connected output is 0 after initialisation (fmpy's runner starts connectors at 0)."""
    ssv = ('<?xml version="1.0" encoding="UTF-8"?>\n' + sp.values(
        {"gain_p": 14.5, "gain_d": 6.0}).replace(
        "<ssv:ParameterSet ", '<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/'
        'SystemStructureParameterValues" ', 1))
    ctrl_b = ('<ssd:ParameterBindings><ssd:ParameterBinding source="resources/c.ssv">'
              '<ssd:ParameterMapping source="resources/c.ssm"/></ssd:ParameterBinding>'
              '</ssd:ParameterBindings>')
    plant_b = sp.inline_binding({"x0": 0.0, "F_ext": -0.5})
    mapped = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, plant_bindings=plant_b, ctrl_bindings=ctrl_b), name="mapped.ssp",
        files={"resources/c.ssv": ssv, "resources/c.ssm": SSM})
    by_hand = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, plant_bindings=plant_b, ctrl_bindings=sp.inline_binding(
            {"Kp": 2.0 * 14.5 + 1.0, "Kd": 6.0})), name="hand.ssp")
    unmapped = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus, plant_bindings=plant_b),
                       name="unmapped.ssp")
    return mapped, by_hand, unmapped


@pytest.mark.integration  # fmpy's reader and runner
def test_fmpy_runs_the_mapping_it_reads_as_this_project_does(tiny_fmus, tmp_path):
    """fmpy's runner ignores bindings; given the values that fmpy's own reader reads from
    the package (the .ssv, and the .ssm's entries and LinearTransformation applied), it
    gives this project's Jacobi trace of the mapped package bit for bit."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    mapped, _, unmapped = mapping_packages(tmp_path, tiny_fmus)
    params = []
    for element in read_ssd(str(mapped)).system.elements:
        for binding in element.parameterBindings:
            values = {p.name: float(p.value) for v in binding.parameterValues
                      for p in v.parameters}
            for mapping in binding.parameterMapping:
                for entry in mapping.mappingEntries:
                    t = entry.transformation
                    value = values.pop(entry.source)
                    values[entry.target] = value if t is None else \
                        float(t.factor) * value + float(t.offset)
            params += [Parameter(name=f"{element.name}.{k}", type="Real", value=v)
                       for k, v in values.items()]
    assert {p.name: p.value for p in params} == {"plant.x0": 0.0, "plant.F_ext": -0.5,
                                                 "ctrl.Kp": 30.0, "ctrl.Kd": 6.0}
    ref = simulate_ssp(str(mapped), stop_time=STOP, step_size=STEP,
                       parameter_set=ParameterSet(name="p", parameters=params))
    ours = run_package(mapped, {"algorithm": "jacobi"}).frame["plant.x"].to_numpy()
    assert len(ref) == len(ours) - 1 and np.ptp(ours) > 1e-4
    np.testing.assert_array_equal(ours[1:], ref["plant.x"])
    plain = run_package(unmapped, {"algorithm": "jacobi"}).frame["plant.x"].to_numpy()
    assert np.max(np.abs(ours - plain)) > 1e-6  # the mapped gains act


@pytest.mark.integration  # libcosim
def test_libcosim_reads_no_mapping_and_agrees_with_the_mapped_values(tiny_fmus, tmp_path):
    """libcosim (libcosimpy 0.0.6) reads no ParameterMapping: it runs the mapped package
    as the one without the gains (the .ssv's gain_p and gain_d reach no variable), bit
    for bit. Given the mapped values by hand, it agrees with this project's Jacobi run of
    the mapped package within 1e-15 m."""
    from orchestration.apps.ssp import third_party as tp

    mapped, by_hand, unmapped = mapping_packages(tmp_path, tiny_fmus)
    n = round(STOP / STEP)
    runs = {p.name: tp.run_libcosim(p, STEP, n, ["plant.x"]).values[:, 0]
            for p in (mapped, by_hand, unmapped)}
    np.testing.assert_array_equal(runs["mapped.ssp"], runs["unmapped.ssp"])
    ours = run_package(mapped, {"algorithm": "jacobi"}).frame["plant.x"].to_numpy()[1:]
    assert np.max(np.abs(ours - runs["mapped.ssp"])) > 1e-6
    np.testing.assert_allclose(ours, runs["hand.ssp"], rtol=0, atol=1e-15)


def test_a_mapping_of_a_missing_source_parameter_is_refused(tiny_fmus, tmp_path):
    ctrl_b = sp.inline_binding({"gain_p": 1.0})
    ctrl_b = ctrl_b.replace("</ssd:ParameterValues>", "</ssd:ParameterValues>"
                            '<ssd:ParameterMapping source="resources/c.ssm"/>')
    ssp = package(tmp_path, tiny_fmus, sp.flat_system(*tiny_fmus, ctrl_bindings=ctrl_b),
                  files={"resources/c.ssm": SSM})
    text = user_error(lambda: read_ssp(ssp, tmp_path / "x"))
    assert f"{ssp}: resources/c.ssm line 2: ssm:MappingEntry 'gain_d'" in text
    assert "no parameter 'gain_d'" in text


# -- linear transformations on connections -----------------------------------------------------

GAIN = '<ssc:LinearTransformation factor="0.5" offset="0.002"/>'


def scaled_package(tmp_path, tiny_fmus) -> Path:
    return package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, ctrl_bindings=sp.inline_binding({"Kp": 30.0}), u_inner=GAIN),
        name="scaled.ssp")


def test_a_linear_transformation_scales_the_connection(tiny_fmus, tmp_path):
    ssp = scaled_package(tmp_path, tiny_fmus)
    (conn,) = [c for c in read_ssp(ssp, tmp_path / "x").connections if c.end_connector == "u"]
    assert (conn.factor, conn.offset) == (0.5, 0.002)
    result = run_package(ssp)
    assert "ctrl.u -> plant.u (x 0.5 + 0.002)" in result.run_info["connections"]
    # the same plant input by hand: gain 0.5 on u and F_ext = -0.002 give the tiny plant
    # a = (0.5 u + 0.002) / m, the same operations as u_in = 0.5 u + 0.002 at gain 1
    by_hand = flat(tmp_path, tiny_fmus, plant_bindings=sp.inline_binding(
        {"x0": 0.02, "gain": 0.5, "F_ext": -0.002}))
    x = result.frame["plant.x"].to_numpy()
    np.testing.assert_array_equal(x, run_package(by_hand).frame["plant.x"].to_numpy())
    assert np.max(np.abs(x - run_package(flat(tmp_path, tiny_fmus)).frame["plant.x"])) > 1e-6


@pytest.mark.integration  # libcosim
def test_libcosim_applies_the_linear_transformation_alike(tiny_fmus, tmp_path):
    from orchestration.apps.ssp import third_party as tp

    ssp = scaled_package(tmp_path, tiny_fmus)
    ref = tp.run_libcosim(ssp, STEP, round(STOP / STEP), ["plant.x", "plant.u"]).values
    plain = tp.run_libcosim(flat(tmp_path, tiny_fmus), STEP, round(STOP / STEP),
                            ["plant.x"]).values
    assert np.max(np.abs(ref[:, 0] - plain[:, 0])) > 1e-6  # the transformation acts
    ours = run_package(ssp, {"algorithm": "jacobi"}).frame
    np.testing.assert_allclose(ours["plant.x"].to_numpy()[1:], ref[:, 0], rtol=0,
                               atol=1e-15)


def test_a_transformation_inside_a_nested_system_is_kept(tiny_fmus, tmp_path):
    nested = sp.nested_system(*tiny_fmus).replace(
        sp.connection("ctl", "u", "plant", "u"), sp.connection("ctl", "u", "plant", "u", GAIN))
    a = run_package(package(tmp_path, tiny_fmus, nested, name="n.ssp")).frame
    b = run_package(scaled_package(tmp_path, tiny_fmus)).frame
    np.testing.assert_array_equal(a["loop.plant.x"].to_numpy(), b["plant.x"].to_numpy())
    twice = nested.replace(sp.connection("ctrl", "u", None, "u"),
                           sp.connection("ctrl", "u", None, "u", GAIN))
    text = user_error(lambda: read_ssp(package(tmp_path, tiny_fmus, twice, name="t.ssp"),
                                       tmp_path / "x"))
    assert "a second LinearTransformation on the way to loop.plant.u" in text


# -- SSP 2.0 -------------------------------------------------------------------------------------

def test_an_ssp_2_document_with_the_1_0_content_runs_alike(tiny_fmus, tmp_path):
    one = run_package(flat(tmp_path, tiny_fmus)).frame
    two = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, ctrl_bindings=sp.inline_binding({"Kp": 30.0})), name="two.ssp",
        version="2.0")
    np.testing.assert_array_equal(run_package(two).frame["plant.x"].to_numpy(),
                                  one["plant.x"].to_numpy())



@pytest.mark.integration  # libcosim
def test_libcosim_runs_the_ssp_2_document_as_this_project_does(tiny_fmus, tmp_path):
    """libcosim reads SSP 2.0 documents too (fmpy's reader refuses them: its 1.0 schema
    pins version="1.0"); in Jacobi both masters agree on it as on the 1.0 document."""
    from orchestration.apps.ssp import third_party as tp

    exp = f'<ssd:DefaultExperiment startTime="0.0" stopTime="{STOP}"/>'
    two = package(tmp_path, tiny_fmus, sp.flat_system(
        *tiny_fmus, ctrl_bindings=sp.inline_binding({"Kp": 30.0})), exp, name="two.ssp",
        version="2.0")
    ref = tp.run_libcosim(two, STEP, round(STOP / STEP), ["plant.x"]).values[:, 0]
    ours = run_package(two, {"algorithm": "jacobi", "step": STEP}).frame["plant.x"]
    assert np.ptp(ref) > 0
    np.testing.assert_allclose(ours.to_numpy()[1:], ref, rtol=0, atol=1e-15)


# -- FMI versions --------------------------------------------------------------------------------

PLANT = Path(__file__).resolve().parents[1] / "fmus" / "EhssPlantNative.fmu"
K_I, F_LOAD, FMI1_STOP, FMI1_STEP = -1000.0, 1000.0, 0.3, 0.001


@pytest.fixture(scope="module")
def fmi1_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmi1_fmu(tmp_path_factory.mktemp("fmi1"))


def fmi1_loop(tmp_path: Path, fmi1: Path, k: float | None = K_I, gain: str = "",
              name: str = "fmi1.ssp") -> Path:
    """The FMI 1.0 integrator closing the loop around the project's native plant: the
    plant's position x drives the integrator's u, its y (k times the integral of x) the
    valve command u; the plant starts at rest at x0 = 0 m under F_ext = 1 kN, so every
    connected output is 0 after initialisation (fmpy's runner starts every connector
    at 0)."""
    integ = {} if k is None else {"k": k}
    system = ('<ssd:System name="top"><ssd:Elements>'
              f'<ssd:Component name="plant" source="resources/{PLANT.name}"><ssd:Connectors>'
              f'{sp.connector("u", "input")}{sp.connector("x", "output")}</ssd:Connectors>'
              f'{sp.inline_binding({"x0": 0.0, "F_ext": F_LOAD})}</ssd:Component>'
              f'<ssd:Component name="integ" source="resources/{fmi1.name}"><ssd:Connectors>'
              f'{sp.connector("u", "input")}{sp.connector("y", "output")}</ssd:Connectors>'
              f'{sp.inline_binding(integ) if integ else ""}</ssd:Component>'
              '</ssd:Elements><ssd:Connections>'
              f'{sp.connection("plant", "x", "integ", "u")}'
              f'{sp.connection("integ", "y", "plant", "u", gain)}'
              '</ssd:Connections></ssd:System>')
    exp = f'<ssd:DefaultExperiment startTime="0.0" stopTime="{FMI1_STOP}"/>'
    return sp.write_package(tmp_path / name, sp.ssd(system, exp), [PLANT, fmi1])


@pytest.mark.integration  # fmpy's FMI 1.0 runner
def test_the_fmi_1_test_fmu_integrates_as_its_closed_form(fmi1_fmu):
    """The FMI 1.0 test FMU is a working one: fmpy's FMI 1.0 runner gives
    y(t) = k u t (exact on a binary step)."""
    from fmpy import read_model_description, simulate_fmu

    assert read_model_description(str(fmi1_fmu)).fmiVersion == "1.0"
    r = simulate_fmu(str(fmi1_fmu), stop_time=1.0, output_interval=0.125,
                     start_values={"u": 2.0, "k": 3.0}, output=["y"])
    np.testing.assert_array_equal(r["y"], 6.0 * r["time"])


@pytest.mark.integration  # fmpy's FMI 1.0 runner
def test_an_fmi_1_component_alone_runs_as_in_fmpy(fmi1_fmu, tmp_path):
    """One FMI 1.0 component, its input a start value: this project's master gives
    fmpy's simulate_fmu result, bit for bit, and the closed form y = k u t."""
    from fmpy import simulate_fmu

    system = ('<ssd:System name="top"><ssd:Elements>'
              f'<ssd:Component name="integ" source="resources/{fmi1_fmu.name}">'
              f'<ssd:Connectors>{sp.connector("y", "output")}</ssd:Connectors>'
              f'{sp.inline_binding({"u": 2.0, "k": 3.0})}</ssd:Component>'
              '</ssd:Elements></ssd:System>')
    ssp = sp.write_package(tmp_path / "one.ssp", sp.ssd(
        system, '<ssd:DefaultExperiment startTime="0.0" stopTime="1.0"/>'), [fmi1_fmu])
    ours = run_package(ssp, {"step": 0.125})
    ref = simulate_fmu(str(fmi1_fmu), stop_time=1.0, output_interval=0.125,
                       start_values={"u": 2.0, "k": 3.0}, output=["y"])
    np.testing.assert_array_equal(ours.frame["time"].to_numpy(), ref["time"])
    np.testing.assert_array_equal(ours.frame["integ.y"].to_numpy(), ref["y"])
    np.testing.assert_array_equal(ref["y"], 6.0 * ref["time"])
    assert ours.run_info["parameters"]["integ"] == {"u": 2.0, "k": 3.0}
    # the negated alias minus_y (FMI 1.0) is not recorded, and is refused by name
    assert "integ.minus_y" not in ours.frame
    text = user_error(lambda: run_package(ssp, {"step": 0.125, "integ.minus_y": 1.0}))
    assert "'minus_y' is an FMI 1.0 negatedAlias (the negation of the variable of value " \
           "reference 1); use that variable" in text


@pytest.mark.integration  # ehss run in a child process, fmpy's SSP runner
def test_an_fmi_1_component_in_a_loop_runs_in_ehss_run_as_in_fmpy(fmi1_fmu, tmp_path):
    """The FMI 1.0 integrator in a loop with the project's native plant: `ehss run` of
    the package (Jacobi, fmpy's runner's order) gives fmpy's simulate_ssp trace bit for
    bit (fmpy's row k holds the values after step k, our row k + 1), and the
    integrator's output follows its own recurrence y_k+1 = y_k + (k x_k) h exactly."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    ssp = fmi1_loop(tmp_path, fmi1_fmu)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "run", str(ssp), "-o",
                           str(out), "-q", "--no-plots", "--set", "algorithm=jacobi"],
                          capture_output=True, text=True, check=False, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    ours = pd.read_parquet(out / "results.parquet")
    n = round(FMI1_STOP / FMI1_STEP)
    assert len(ours) == n + 1
    ref = simulate_ssp(str(ssp), stop_time=FMI1_STOP, step_size=FMI1_STEP,
                       parameter_set=ParameterSet(name="p", parameters=[
                           Parameter(name="plant.x0", type="Real", value=0.0),
                           Parameter(name="plant.F_ext", type="Real", value=F_LOAD),
                           Parameter(name="integ.k", type="Real", value=K_I)]))
    assert len(ref) == n
    x, y = ours["plant.x"].to_numpy(), ours["integ.y"].to_numpy()
    assert np.ptp(x) > 1e-5 and np.ptp(y) > 1e-3  # the loop moves
    np.testing.assert_array_equal(x[1:], ref["plant.x"])
    np.testing.assert_array_equal(y[1:], ref["integ.y"])
    np.testing.assert_array_equal(y[1:], y[:-1] + (K_I * x[:-1]) * FMI1_STEP)


def test_an_fmi_1_component_steps_gauss_seidel_and_runs_again(fmi1_fmu, tmp_path):
    """Gauss-Seidel in document order (plant, then integrator): the integrator reads the
    plant's x after this step, y_k+1 = y_k + (k x_k+1) h. A second run on the same
    runner (FMI 1.0 has no reset: the master instantiates the FMU again) gives the
    same bits, and an error status of fmiDoStep stops the run with the FMU's message."""
    from orchestration.api import simulate
    from orchestration.apps.ssp.run_ssp import system_structure
    from orchestration.master.execution import ScenarioRunner

    system = system_structure(read_ssp(fmi1_loop(tmp_path, fmi1_fmu), tmp_path / "x"))
    with ScenarioRunner() as pool:
        first = simulate(system, stop_time=FMI1_STOP, step=FMI1_STEP, runner=pool)
        again = simulate(system, stop_time=FMI1_STOP, step=FMI1_STEP, runner=pool)
        system.components["integ"].parameters["fail_at"] = 0.1
        failed = simulate(system, stop_time=FMI1_STOP, step=FMI1_STEP, runner=pool)
    x, y = first.frame["plant.x"].to_numpy(), first.frame["integ.y"].to_numpy()
    assert np.ptp(y) > 1e-3
    np.testing.assert_array_equal(y[1:], y[:-1] + (K_I * x[1:]) * FMI1_STEP)
    pd.testing.assert_frame_equal(first.frame, again.frame)
    assert failed.status == "failed" and len(failed.frame) == 101
    assert failed.message == ("integ: fmiDoStep returned fmiError at t = 0.1 s: fmiDoStep: "
                              "failure requested by fail_at")


def test_an_fmi_1_fmu_that_refuses_to_instantiate_gives_its_logged_reason(fmi1_fmu,
                                                                          tmp_path):
    """fmiInstantiateSlave returns NULL: the message is the FMU's log line, which came
    before the master knew the component pointer its FMI 1.0 logger is routed by."""
    wrong = build_fmi1_fmu(fmi1_fmu.parent, name="WrongGuid", guid="{not-its-guid}")
    ssp = sp.write_package(tmp_path / "w.ssp", sp.ssd(
        '<ssd:System name="top"><ssd:Elements><ssd:Component name="integ" '
        f'source="resources/{wrong.name}"/></ssd:Elements></ssd:System>'), [wrong])
    text = user_error(lambda: run_package(ssp))
    assert f"{ssp}!/resources/WrongGuid.fmu" in text
    assert text.endswith("fmiInstantiateSlave failed: GUID {not-its-guid} is not mine")


def test_fmi_1_model_exchange_tool_coupling_and_another_version_are_refused(fmi1_fmu,
                                                                          tmp_path):
    """What the master does not run is refused before anything is loaded, each FMU named
    inside the package."""
    me = build_fmi1_fmu(fmi1_fmu.parent, name="Exchange", implementation="")
    tool = build_fmi1_fmu(fmi1_fmu.parent, name="Tool", implementation=(
        '<Implementation><CoSimulation_Tool><Capabilities/><Model entryPoint="fmu://x" '
        'manualStart="false" type="application/x-tool"/></CoSimulation_Tool>'
        '</Implementation>'))
    four = tmp_path / "Four.fmu"  # no such FMI version (FMI 3.0 runs: test_fmi3_twins.py)
    with zipfile.ZipFile(four, "w") as zf:
        zf.writestr("modelDescription.xml", '<?xml version="1.0"?><fmiModelDescription '
                    'fmiVersion="4.0" modelName="t" instantiationToken="x"/>')

    def one(fmu: Path) -> str:
        ssp = sp.write_package(tmp_path / f"{fmu.stem}.ssp", sp.ssd(
            '<ssd:System name="top"><ssd:Elements><ssd:Component name="c" '
            f'source="resources/{fmu.name}"/></ssd:Elements></ssd:System>'), [fmu])
        return ssp, user_error(lambda: run_package(ssp))

    ssp, text = one(me)
    assert text.endswith(f"c: {ssp}!/resources/Exchange.fmu is an FMI 1.0 model exchange "
                         "FMU; the master runs co-simulation FMUs only")
    ssp, text = one(tool)
    assert (f"{ssp}!/resources/Tool.fmu is an FMI 1.0 tool coupling FMU "
            "(Implementation/CoSimulation_Tool)") in text
    ssp, text = one(four)
    assert text == (f"{ssp}!/resources/Four.fmu: an FMI 4.0 FMU (SystemStructure.ssd line "
                    "3: System 'top'/Component 'c'); this project's master runs FMI 1.0, "
                    "2.0 and 3.0 co-simulation FMUs only")


@pytest.mark.integration  # libcosim
def test_libcosim_runs_the_fmi_1_component_alike(fmi1_fmu, tmp_path):
    """libcosim (libcosimpy 0.0.6) runs the FMI 1.0 FMU too, but a .ssv value of it does
    not take effect there (k stays at its start value 1): the gain is on the connection
    instead (a LinearTransformation, which libcosim applies). Jacobi, within 1e-15 m."""
    from orchestration.apps.ssp import third_party as tp

    n = round(FMI1_STOP / FMI1_STEP)
    gain = f'<ssc:LinearTransformation factor="{K_I!r}"/>'
    ssp = fmi1_loop(tmp_path, fmi1_fmu, k=None, gain=gain, name="gain.ssp")
    ref = tp.run_libcosim(ssp, FMI1_STEP, n, ["plant.x", "integ.y"]).values
    ours = run_package(ssp, {"algorithm": "jacobi", "step": FMI1_STEP}).frame
    assert np.ptp(ref[:, 0]) > 1e-5
    np.testing.assert_allclose(ours["plant.x"].to_numpy()[1:], ref[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ours["integ.y"].to_numpy()[1:], ref[:, 1], rtol=0, atol=1e-15)
    bound = tp.run_libcosim(fmi1_loop(tmp_path, fmi1_fmu), FMI1_STEP, n, ["plant.x"]).values
    unbound = run_package(fmi1_loop(tmp_path, fmi1_fmu, k=None, name="k1.ssp"),
                          {"algorithm": "jacobi", "step": FMI1_STEP}).frame["plant.x"]
    np.testing.assert_allclose(bound[:, 0], unbound.to_numpy()[1:], rtol=0, atol=1e-15)
