"""The project's C host (orchestration/apps/ssp/chost) runs the FMI 3.0 twins: the package
``ehss export-ssp --fmi 3`` writes (EhssControllerNative3, EhssPlantNative3,
EhssSourceNative3), on linux64 and, under Wine, on win64, gives the same trajectory bit for
bit as the host's run of the FMI 2.0 package and as this project's master's run of the FMI
3.0 pair, on the paper scenario for its full stop time."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import simulate
from orchestration.apps.ssp.chost.host import build_host, run_host, system_file
from orchestration.apps.ssp.export import export_scenario
from orchestration.resources import scenario_file
from orchestration.scenario import load_scenario

pytestmark = pytest.mark.integration
PLATFORMS = ("linux64", "win64")


@pytest.fixture(scope="module")
def runs(native_plant_fmu_path: Path, native_controller_fmu_path: Path,
         native_source_fmu_path: Path, native_plant3_fmu_path: Path,
         native_controller3_fmu_path: Path, native_source3_fmu_path: Path, wine: str,
         tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """The FMI 2.0 and 3.0 packages of the paper scenario (its native FMUs built from the
    sources), the host's run of each on each platform and the master's frame of the FMI
    3.0 pair."""
    work = tmp_path_factory.mktemp("chost3")
    hosts = {platform: build_host(platform, work / platform) for platform in PLATFORMS}
    out: dict[str, object] = {}
    for fmi, plant, controller in ((2, native_plant_fmu_path, native_controller_fmu_path),
                                   (3, native_plant3_fmu_path, native_controller3_fmu_path)):
        scenario = load_scenario(scenario_file("paper_no_load.toml"), {
            "fmus.plant": str(plant), "fmus.controller": str(controller)})
        ssp = export_scenario(scenario, work / f"fmi{fmi}.ssp", fmi=fmi)
        out[f"ssp{fmi}"] = ssp
        if fmi == 3:
            out["master"] = simulate(scenario).frame
        for platform, exe in hosts.items():
            folder = work / f"fmi{fmi}" / platform
            system, _ = system_file(ssp, folder, platform)
            out[f"{platform}{fmi}"] = run_host(exe, system, folder / "out.csv", platform)
    return out


def test_the_fmi3_package_holds_the_twins(runs) -> None:
    with zipfile.ZipFile(runs["ssp3"]) as zf:
        fmus = {n for n in zf.namelist() if n.endswith(".fmu")}
    assert fmus == {"resources/EhssPlantNative3.fmu", "resources/EhssControllerNative3.fmu",
                    "resources/EhssSourceNative3.fmu"}


@pytest.mark.parametrize("platform", PLATFORMS)
def test_host_runs_the_fmi3_package_as_the_fmi2_one_bit_for_bit(runs, platform: str) -> None:
    two, three = runs[f"{platform}2"], runs[f"{platform}3"]
    assert three.columns == two.columns
    assert three.values.shape == (16001, len(two.columns))
    assert np.array_equal(three.values, two.values)
    assert three.stdout.splitlines()[-1] == two.stdout.splitlines()[-1]  # the hash line


@pytest.mark.parametrize("platform", PLATFORMS)
def test_host_gives_the_masters_trajectory_of_the_fmi3_pair(runs, platform: str) -> None:
    run, frame = runs[f"{platform}3"], runs["master"]
    names = [c for c in frame.columns if c in run.columns and c != "time"]
    assert {"plant.x", "controller.u"} <= set(names)
    host = np.column_stack([run.column(n) for n in names])
    assert np.array_equal(host, frame[names].to_numpy())
