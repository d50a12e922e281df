"""``ehss export-ssp`` and ``ehss run FILE.ssp``: the package reproduces the scenario run."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy.ssp.ssd import read_ssd

from orchestration.api import simulate
from orchestration.apps.ssp.export import export_scenario
from orchestration.apps.ssp.run_ssp import run_package
from support.reference_case import interop_scenario


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_package_run_equals_scenario_run_bit_for_bit(plant_fmu_path, controller_fmu_path,
                                                     tmp_path, algorithm):
    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.25,
                                algorithm=algorithm)
    ssp = export_scenario(scenario, tmp_path / "loop.ssp", fmus="scenario")
    direct = simulate(scenario)
    packaged = run_package(ssp)
    assert direct.status == packaged.status == "completed"
    assert len(packaged.frame) == len(direct.frame) == 251
    np.testing.assert_array_equal(packaged.frame["time"], direct.frame["time"])
    for column in ("plant.x", "plant.p1", "plant.x_meas", "controller.u", "controller.e",
                   "plant.F_spring"):
        np.testing.assert_array_equal(packaged.frame[column], direct.frame[column])
    # the load step and the spring both acted (the source carried F_ext)
    assert packaged.frame["plant.F_spring"].iloc[-1] > 0.0
    assert packaged.run_info["stepping"]["algorithm"] == algorithm
    assert packaged.run_info["stepping"]["order"] == ["controller", "plant", "source"]


def test_package_layout_and_schema(plant_fmu_path, controller_fmu_path, tmp_path):
    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.1)
    ssp = export_scenario(scenario, tmp_path / "loop.ssp", fmus="scenario")
    ssd = read_ssd(str(ssp))  # schema-validated by fmpy
    assert {e.name for e in ssd.system.elements} == {"controller", "plant", "source"}
    with zipfile.ZipFile(ssp) as zf:
        names = set(zf.namelist())
    assert {"resources/EhssPlant.fmu", "resources/EhssController.fmu",
            "resources/EhssSource.fmu", "resources/plant.ssv",
            "resources/controller.ssv"} <= names
    sources = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
               for c in ssd.system.connections if c.startElement == "source"}
    assert sources == {("source", v, "controller", v)
                       for v in ("x_ref", "dx_ref", "ddx_ref", "dddx_ref")} | {
                           ("source", "F_ext", "plant", "F_ext")}


def test_cli_export_then_run(plant_fmu_path, controller_fmu_path, native_plant_fmu_path,
                             native_controller_fmu_path, native_source_fmu_path, tmp_path):
    """The default export packs the native twins (found beside the scenario's FMUs): the
    package run equals the pythonfmu pair's scenario run bit for bit."""
    toml = tmp_path / "short.toml"
    presets = Path(__file__).resolve().parents[1] / "scenarios" / "presets"
    (tmp_path / "presets").symlink_to(presets)
    toml.write_text(f"""
name = "short"
stop_time = 0.05
algorithm = "jacobi"
[controller]
algorithm = "asmc"
[controller.parameters]
Ts = 0.001
[controller.asmc]
preset = "paper_asmc"
[trajectory]
type = "sine"
offset = 0.035
amplitude = 0.025
frequency = 0.25
[fmus]
plant = "{plant_fmu_path}"
controller = "{controller_fmu_path}"
""")

    def ehss(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "orchestration.cli", *args],
                              cwd=tmp_path, capture_output=True, text=True, check=False)

    proc = ehss("export-ssp", "short.toml", "-o", "short.ssp")
    assert proc.returncode == 0, proc.stderr
    assert "wrote short.ssp" in proc.stdout
    with zipfile.ZipFile(tmp_path / "short.ssp") as zf:
        assert {"resources/EhssPlantNative.fmu", "resources/EhssControllerNative.fmu",
                "resources/EhssSourceNative.fmu"} <= set(zf.namelist())
    proc = ehss("run", "short.ssp", "-o", "out_ssp", "--no-plots", "-q")
    assert proc.returncode == 0, proc.stderr
    proc = ehss("run", "short.toml", "-o", "out_toml", "--no-plots", "-q")
    assert proc.returncode == 0, proc.stderr
    a = pd.read_parquet(tmp_path / "out_ssp" / "results.parquet")
    b = pd.read_parquet(tmp_path / "out_toml" / "results.parquet")
    np.testing.assert_array_equal(a["plant.x"], b["plant.x"])
    proc = ehss("run", "short.ssp", "-o", "o2", "--no-plots", "-q", "--set", "plant.m=40.0")
    assert proc.returncode == 0, proc.stderr
    c = pd.read_parquet(tmp_path / "o2" / "results.parquet")
    assert not np.array_equal(c["plant.x"], a["plant.x"])  # --set reached the plant
