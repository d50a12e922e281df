"""SSP 1.0 writer and reader: schema validity, round trip, and one-line errors on bad input."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.ssp.ssd import read_ssd

from orchestration.apps.ssp.fmu_info import fmu_component
from orchestration.apps.ssp.model import Connection, SystemDescription
from orchestration.apps.ssp.reader import read_ssp
from orchestration.apps.ssp.writer import write_ssp
from orchestration.errors import UserInputError
from support.tiny_fmus import build_tiny_controller, build_tiny_plant


@pytest.fixture(scope="module")
def tiny_fmus(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("tiny")
    return build_tiny_plant(d, suffix="Ssp"), build_tiny_controller(d, suffix="Ssp")


def tiny_system(tiny_fmus: tuple[Path, Path]) -> SystemDescription:
    plant, ctrl = tiny_fmus
    p = fmu_component("plant", plant, {"m": 3, "x0": 0.01})
    c = fmu_component("ctrl", ctrl, {"Kp": 40.0})
    return SystemDescription(
        name="tiny", components=[c, p],
        connections=[Connection("plant", "x_meas", "ctrl", "x_meas"),
                     Connection("ctrl", "u", "plant", "u")],
        start_time=0.0, stop_time=0.25, step_size=0.005, algorithm="jacobi",
        order=["ctrl", "plant"])


def test_written_package_is_schema_valid_and_reads_back(tiny_fmus, tmp_path):
    system = tiny_system(tiny_fmus)
    ssp = write_ssp(system, tmp_path / "tiny.ssp")
    ssd = read_ssd(str(ssp))  # validates SystemStructure.ssd and every .ssv against the XSDs
    assert [e.name for e in ssd.system.elements] == ["ctrl", "plant"]
    with zipfile.ZipFile(ssp) as zf:
        names = set(zf.namelist())
    assert {"SystemStructure.ssd", "resources/ctrl.ssv", "resources/plant.ssv"} <= names
    assert {f"resources/{p.name}" for p in tiny_fmus} <= names

    back = read_ssp(ssp, tmp_path / "x")
    assert back.name == "tiny" and back.algorithm == "jacobi"
    assert back.step_size == 0.005 and back.stop_time == 0.25
    assert back.order == ["ctrl", "plant"]
    assert back.connections == system.connections
    assert back.component("plant").parameters == {"m": 3.0, "x0": 0.01}
    assert isinstance(back.component("plant").parameters["m"], float)  # FMU's Real type
    assert back.component("ctrl").parameters == {"Kp": 40.0}
    assert back.component("plant").fmu.is_file()


def test_parameter_values_round_trip_exactly(tiny_fmus, tmp_path):
    system = tiny_system(tiny_fmus)
    awkward = 0.1 + 0.2  # needs 17 significant digits
    system.component("plant").parameters["x0"] = awkward
    back = read_ssp(write_ssp(system, tmp_path / "t.ssp"), tmp_path / "x")
    assert back.component("plant").parameters["x0"] == awkward


def test_unknown_parameter_names_the_key(tiny_fmus):
    with pytest.raises(UserInputError, match=r"scen.toml: plant.nope.*no parameter"):
        fmu_component("plant", tiny_fmus[0], {"nope": 1.0}, where="scen.toml: plant")


def test_wrong_parameter_type_is_reported(tiny_fmus):
    with pytest.raises(UserInputError, match="expected a Real value"):
        fmu_component("plant", tiny_fmus[0], {"m": "heavy"}, where="f: plant")


def _rewrite(src: Path, dst: Path, member: str, transform) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == member:
                data = transform(data)
            if data is not None:
                zout.writestr(info.filename, data)
    return dst


@pytest.mark.parametrize("member, transform, message", [
    ("SystemStructure.ssd", lambda d: None, "expected SystemStructure.ssd"),
    ("SystemStructure.ssd", lambda d: d.replace(b'version="1.0"', b'version="3.0"', 1),
     "SystemStructure.ssd line 2: SystemStructureDescription version: expected an SSP 1.0 "
     "or 2.0 document"),
    ("SystemStructure.ssd", lambda d: d[:50], "not well-formed XML"),
    ("SystemStructure.ssd", lambda d: d.replace(b'endElement="plant"', b'endElement="pl"'),
     "Connection ctrl.u -> pl.u"),
    ("resources/plant.ssv", lambda d: None, "no file 'resources/plant.ssv'"),
    ("SystemStructure.ssd", lambda d: d.replace(
        b'endConnector="u" />',
        b'endConnector="u"><ssc:IntegerMappingTransformation /></ssd:Connection>'),
     "IntegerMappingTransformation is not supported"),
    ("SystemStructure.ssd", lambda d: d.replace(
        b"</ssd:Elements>",
        b'<ssd:SignalDictionaryReference name="d" dictionary="x"/></ssd:Elements>'),
     "/SignalDictionaryReference 'd': only ssd:Component and ssd:System elements are "
     "supported, found SignalDictionaryReference"),
    ("resources/plant.ssv", lambda d: d.replace(b'value="3.0"', b'value="three"'),
     "resources/plant.ssv line 5: m: expected a Real value"),
])
def test_bad_packages_raise_one_line_user_errors(tiny_fmus, tmp_path, member, transform,
                                                 message):
    good = write_ssp(tiny_system(tiny_fmus), tmp_path / "good.ssp")
    bad = _rewrite(good, tmp_path / "bad.ssp", member, transform)
    with pytest.raises(UserInputError) as info:
        read_ssp(bad, tmp_path / "x")
    text = str(info.value)
    assert message in text and str(bad) in text and "\n" not in text


def test_not_a_zip_is_a_user_error(tmp_path):
    bad = tmp_path / "bad.ssp"
    bad.write_text("hello")
    with pytest.raises(UserInputError, match="expected a zip archive"):
        read_ssp(bad, tmp_path / "x")


def _ehss(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestration.cli", *args], cwd=cwd,
                          capture_output=True, text=True, check=False)


@pytest.mark.integration  # a subprocess
def test_cli_bad_input_exits_2_with_one_line(tmp_path):
    (tmp_path / "bad.ssp").write_text("not a zip")
    proc = _ehss("run", "bad.ssp", "-o", "out", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "zip archive" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = _ehss("export-ssp", "missing.toml", "-o", "x.zip", cwd=tmp_path)
    assert proc.returncode == 2 and "expected a file name ending in .ssp" in proc.stderr
    proc = _ehss("export-ssp", "missing.toml", "-o", "x.ssp", cwd=tmp_path)
    assert proc.returncode == 2 and "missing.toml" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_run_ssp_rejects_bad_overrides(tiny_fmus, tmp_path):
    from orchestration.apps.ssp.run_ssp import run_package

    ssp = write_ssp(tiny_system(tiny_fmus), tmp_path / "t.ssp")
    with pytest.raises(UserInputError, match="--set algorithm: expected one of"):
        run_package(ssp, {"algorithm": "newton"})
    with pytest.raises(UserInputError, match="COMPONENT.PARAMETER"):
        run_package(ssp, {"nobody.m": 1.0})
    with pytest.raises(UserInputError, match="does not divide"):
        run_package(ssp, {"step": 0.003})


def test_tiny_package_runs_in_the_master_with_its_parameters(tiny_fmus, tmp_path):
    from orchestration.apps.ssp.run_ssp import run_package

    ssp = write_ssp(tiny_system(tiny_fmus), tmp_path / "t.ssp")
    result = run_package(ssp)
    assert result.status == "completed"
    frame = result.frame
    assert len(frame) == 51 and frame["time"].iloc[-1] == 0.25
    assert frame["plant.x"].iloc[0] == 0.01  # x0 from the package's plant.ssv
    heavier = run_package(ssp, {"plant.m": 30.0}).frame["plant.x"]
    assert heavier.iloc[-1] != frame["plant.x"].iloc[-1]


FOREIGN_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<SystemStructureDescription xmlns="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:c="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:v="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="foreign">
  <System name="top">
    <ParameterBindings>
      <ParameterBinding>
        <ParameterValues>
          <v:ParameterSet version="1.0" name="top">
            <v:Parameters>
              <v:Parameter name="p.x0"><v:Real value="0.03"/></v:Parameter>
            </v:Parameters>
          </v:ParameterSet>
        </ParameterValues>
      </ParameterBinding>
    </ParameterBindings>
    <Elements>
      <Component name="p" source="resources/{plant}">
        <Connectors>
          <Connector name="u" kind="input"><c:Real/></Connector>
          <Connector name="x_meas" kind="output"><c:Real/></Connector>
        </Connectors>
        <ParameterBindings>
          <ParameterBinding prefix="plant_">
            <ParameterValues>
              <v:ParameterSet version="1.0" name="inline">
                <v:Parameters>
                  <v:Parameter name="plant_m"><v:Real value="5.0"/></v:Parameter>
                  <v:Parameter name="plant_x0"><v:Real value="0.02"/></v:Parameter>
                </v:Parameters>
              </v:ParameterSet>
            </ParameterValues>
          </ParameterBinding>
        </ParameterBindings>
      </Component>
      <Component name="c" source="resources/{ctrl}"/>
    </Elements>
    <Connections>
      <Connection startElement="p" startConnector="x_meas" endElement="c" endConnector="x_meas"/>
      <Connection startElement="c" startConnector="u" endElement="p" endConnector="u"/>
    </Connections>
  </System>
  <DefaultExperiment startTime="0.0" stopTime="0.1"/>
</SystemStructureDescription>
"""


def test_package_from_another_tool_runs(tiny_fmus, tmp_path):
    """Default namespace, inline values with a prefix, a system-level binding, no
    annotation: the import takes it, with system bindings winning over component ones."""
    from orchestration.apps.ssp.run_ssp import run_package

    plant, ctrl = tiny_fmus
    ssp = tmp_path / "foreign.ssp"
    with zipfile.ZipFile(ssp, "w") as zf:
        zf.writestr("SystemStructure.ssd", FOREIGN_SSD.format(plant=plant.name, ctrl=ctrl.name))
        zf.write(plant, f"resources/{plant.name}")
        zf.write(ctrl, f"resources/{ctrl.name}")
    desc = read_ssp(ssp, tmp_path / "x")
    assert desc.component("p").parameters == {"m": 5.0, "x0": 0.03}
    assert desc.algorithm == "gauss-seidel" and desc.order == []  # no annotation: defaults
    assert read_ssd(str(ssp)).name == "foreign"  # valid SSP 1.0 for fmpy too
    result = run_package(ssp, {"step": 0.01})
    assert result.status == "completed" and len(result.frame) == 11
    assert result.frame["p.x"].iloc[0] == 0.03
    assert result.run_info["stepping"]["order"] == ["p", "c"]
