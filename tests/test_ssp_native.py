"""``ehss export-ssp`` with the native FMUs (the default): the package holds
EhssPlantNative, EhssControllerNative and EhssSourceNative, runs in this project's master
with the pythonfmu pair's results bit for bit, and in libcosim (libcosimpy) with no Python
in the FMUs and no LD_PRELOAD; the native source plays back its table as SignalTable does.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from orchestration.api import simulate
from orchestration.apps.ssp.export import export_scenario, source_table
from orchestration.apps.ssp.run_ssp import run_package
from orchestration.apps.ssp.source_fmu.native import (
    TABLE_MEMBER,
    native_source_fmu,
    outputs,
    table_bytes,
)
from orchestration.apps.ssp.source_table import SignalTable
from orchestration.apps.ssp.third_party import osp_base_step, run_libcosim
from orchestration.errors import UserInputError
from orchestration.scenario import build_system
from support.reference_case import interop_scenario


@pytest.fixture(scope="module")
def natives(native_plant_fmu_path: Path, native_controller_fmu_path: Path,
            native_source_fmu_path: Path) -> Path:
    """The folder of the native FMUs (the session's build, beside the pythonfmu ones)."""
    return native_source_fmu_path.parent


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_native_package_equals_the_pythonfmu_scenario_run(
        natives, plant_fmu_path: Path, controller_fmu_path: Path, tmp_path: Path,
        algorithm: str) -> None:
    """The reference case (load step, spring, sensor noise off the grid): the native
    package in this project's master and the pythonfmu pair's scenario run agree bit for
    bit on every recorded signal."""
    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.4,
                                algorithm=algorithm)
    ssp = export_scenario(scenario, tmp_path / "native.ssp")
    with zipfile.ZipFile(ssp) as zf:
        names = set(zf.namelist())
    assert {"resources/EhssPlantNative.fmu", "resources/EhssControllerNative.fmu",
            "resources/EhssSourceNative.fmu"} <= names
    assert not {"resources/EhssPlant.fmu", "resources/EhssController.fmu"} & names
    packaged = run_package(ssp)
    direct = simulate(scenario)
    assert packaged.status == direct.status == "completed"
    columns = [c for c in direct.frame.columns if c in packaged.frame.columns]
    assert {"plant.x", "plant.F_spring", "plant.x_meas", "controller.u"} <= set(columns)
    np.testing.assert_array_equal(packaged.frame[columns].to_numpy(),
                                  direct.frame[columns].to_numpy())
    assert packaged.frame["plant.F_spring"].iloc[-1] > 0.0  # the source carried F_ext


def test_settings_of_the_pythonfmu_fmus_are_dropped(natives, plant_fmu_path: Path,
                                                    controller_fmu_path: Path,
                                                    tmp_path: Path) -> None:
    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.05)
    scenario.plant_parameters["rk4_core"] = 1
    scenario.controller_parameters["controller_core"] = 1
    ssp = export_scenario(scenario, tmp_path / "native.ssp")
    with zipfile.ZipFile(ssp) as zf:
        ssv = zf.read("resources/plant.ssv").decode() + zf.read(
            "resources/controller.ssv").decode()
    assert "rk4_core" not in ssv and "controller_core" not in ssv
    assert 'name="m"' in ssv
    pythonfmu = export_scenario(scenario, tmp_path / "scenario.ssp", fmus="scenario")
    with zipfile.ZipFile(pythonfmu) as zf:
        assert "rk4_core" in zf.read("resources/plant.ssv").decode()
        assert "resources/EhssSource.fmu" in zf.namelist()


def test_libcosim_runs_the_native_package(natives, tmp_path: Path) -> None:
    """libcosim steps Jacobi: against this project's Jacobi run, u is the same bits and x
    within 1e-12 m (libcosim's nanosecond clock gives the plant step sizes that differ
    from h in the last bit, so x differs by about 1e-16 m)."""
    scenario = interop_scenario(natives / "EhssPlantNative.fmu",
                                natives / "EhssControllerNative.fmu", stop_time=0.5,
                                algorithm="jacobi")
    ssp = export_scenario(scenario, tmp_path / "native.ssp")
    n = scenario.n_steps
    run = run_libcosim(ssp, scenario.step, n, ["plant.x", "controller.u", "plant.p1"])
    ours = simulate(scenario).frame
    assert run.values.shape == (n, 3)
    np.testing.assert_array_equal(run.values[:, 1], ours["controller.u"].to_numpy()[1:])
    dx = np.max(np.abs(run.values[:, 0] - ours["plant.x"].to_numpy()[1:]))
    assert dx <= 1e-12
    assert np.max(np.abs(ours["plant.x"].to_numpy())) > 0.03  # it moved


def test_the_package_names_libcosims_algorithm_and_libcosim_takes_it(natives,
                                                                      tmp_path: Path) -> None:
    """The export's com.opensimulationplatform annotation: fixed step at the package's step,
    no worker threads. libcosim run with it gives the bits of libcosim's own thread-pool
    algorithm at the same step, and a package without it falls back to that algorithm."""
    scenario = interop_scenario(natives / "EhssPlantNative.fmu",
                                natives / "EhssControllerNative.fmu", stop_time=0.2,
                                algorithm="jacobi")
    ssp = export_scenario(scenario, tmp_path / "native.ssp")
    with zipfile.ZipFile(ssp) as zf:
        ssd = zf.read("SystemStructure.ssd").decode()
    assert '<ssc:Annotation type="com.opensimulationplatform">' in ssd
    assert (f'<osp:FixedStepAlgorithm baseStepSize="{scenario.step!r}" numWorkerThreads="0" />'
            in ssd)
    assert osp_base_step(ssp) == scenario.step
    n = scenario.n_steps
    names = ["plant.x", "controller.u", "plant.p1"]
    package = run_libcosim(ssp, scenario.step, n, names)
    pooled = run_libcosim(ssp, scenario.step, n, names, package_algorithm=False)
    np.testing.assert_array_equal(package.values, pooled.values)
    bare = tmp_path / "bare.ssp"  # the same package without the annotation
    with zipfile.ZipFile(ssp) as zin, zipfile.ZipFile(bare, "w") as zout:
        for name in zin.namelist():
            data = zin.read(name)
            if name == "SystemStructure.ssd":
                text = data.decode()
                start = text.index('<ssc:Annotation type="com.opensimulationplatform">')
                end = text.index("</ssc:Annotation>", start) + len("</ssc:Annotation>")
                data = (text[:start] + text[end:]).encode()
            zout.writestr(name, data)
    assert osp_base_step(bare) is None
    np.testing.assert_array_equal(run_libcosim(bare, scenario.step, n, names).values,
                                  package.values)


def test_the_native_source_plays_back_as_signal_table_does(native_source_fmu_path: Path,
                                                           tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    columns = {name: list(rng.normal(size=40)) for name in outputs()}
    signals = SignalTable(t0=0.25, h=0.01, columns=columns)
    fmu = native_source_fmu(signals, native_source_fmu_path, tmp_path)
    md = read_model_description(str(fmu))
    vrs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / "u")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="src")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    assert slave.getReal(vrs) == signals.values_at(0.0)  # before t0: the first row
    t = 0.0
    for h in [0.003, 0.25, 1e-7, 0.01, 0.0049, 0.0051, 0.2, 0.137, 0.5]:
        slave.doStep(t, h)
        t += h
        assert slave.getReal(vrs) == signals.values_at(t), t
    slave.terminate()
    slave.freeInstance()


def test_source_table_file_refuses_columns_it_has_no_output_for() -> None:
    good = SignalTable(t0=0.0, h=1e-3, columns={"x_ref": [1.0, 2.0]})
    data = table_bytes(good)
    assert data.startswith(b"EHSSTAB1") and len(data) == 8 + 24 + 8 + 2 * 5 * 8
    with pytest.raises(UserInputError, match="controller_x_ref"):
        table_bytes(SignalTable(t0=0.0, h=1e-3, columns={"controller_x_ref": [0.0]}))


def test_exported_table_is_the_scenarios(natives, plant_fmu_path, controller_fmu_path,
                                         tmp_path: Path) -> None:
    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.2)
    ssp = export_scenario(scenario, tmp_path / "native.ssp")
    table, _ = source_table(scenario, build_system(scenario))
    with zipfile.ZipFile(ssp) as zf, zipfile.ZipFile(zf.open("resources/EhssSourceNative.fmu")
                                                     ) as source:
        assert source.read(TABLE_MEMBER) == table_bytes(table)
    assert table.values_at(0.1005 + 1e-3)[table.names.index("F_ext")] == 50.0
    assert math.isclose(table.values_at(0.0)[0], 0.035)
