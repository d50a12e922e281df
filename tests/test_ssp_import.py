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


def test_a_system_parameter_connector_passes_its_bound_value(tiny_fmus, tmp_path):
    system = sp.flat_system(*tiny_fmus).replace(
        '<ssd:System name="top">',
        f'<ssd:System name="top"><ssd:Connectors>{sp.connector("mass", "parameter")}'
        f'</ssd:Connectors>{sp.inline_binding({"mass": 7.5})}', 1).replace(
        "</ssd:Connections>", sp.connection(None, "mass", "plant", "m") +
        "</ssd:Connections>")
    desc = read_ssp(package(tmp_path, tiny_fmus, system), tmp_path / "x")
    assert desc.component("plant").parameters == {"x0": 0.02, "m": 7.5}
    assert all(c.end_connector != "m" for c in desc.connections)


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

@pytest.fixture(scope="module")
def fmi1_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmi1_fmu(tmp_path_factory.mktemp("fmi1"))


@pytest.mark.integration  # fmpy's FMI 1.0 runner
def test_the_fmi_1_test_fmu_integrates_as_its_closed_form(fmi1_fmu):
    """The FMI 1.0 FMU of the refusal below is a working one: fmpy's FMI 1.0 runner gives
    y(t) = k u t (exact on a binary step)."""
    from fmpy import read_model_description, simulate_fmu

    assert read_model_description(str(fmi1_fmu)).fmiVersion == "1.0"
    r = simulate_fmu(str(fmi1_fmu), stop_time=1.0, output_interval=0.125,
                     start_values={"u": 2.0, "k": 3.0}, output=["y"])
    np.testing.assert_array_equal(r["y"], 6.0 * r["time"])


def test_an_fmi_1_component_is_refused_naming_it_inside_the_package(tiny_fmus, fmi1_fmu,
                                                                     tmp_path):
    ssp = package(tmp_path, (fmi1_fmu, tiny_fmus[1]), sp.flat_system(fmi1_fmu, tiny_fmus[1]))
    text = user_error(lambda: run_package(ssp))
    assert text == (f"{ssp}!/resources/Integrator1.fmu: an FMI 1.0 FMU (SystemStructure.ssd "
                    "line 3: System 'top'/Component 'plant'); this project's master runs "
                    "FMI 2.0 and 3.0 co-simulation FMUs only")
