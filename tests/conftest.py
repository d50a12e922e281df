"""Shared fixtures: the project's FMUs, built once per test session from the sources."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh directory for FMUs built from the current sources."""
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="session")
def plant_fmu_path(fmu_dir: Path) -> Path:
    """``EhssPlant.fmu`` built from the current sources (never the committed copy)."""
    from plant_fmu.build import build_fmu

    return build_fmu(fmu_dir)


@pytest.fixture(scope="session")
def controller_fmu_path(fmu_dir: Path) -> Path:
    """``EhssController.fmu`` built from the current sources (never the committed copy)."""
    from controller_fmu.build import build_fmu

    return build_fmu(fmu_dir)


@pytest.fixture(scope="session")
def interop_package(plant_fmu_path: Path, controller_fmu_path: Path,
                    tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reference case (orchestration/ssp/reference_case.py), 0.3 s, as an SSP package."""
    from orchestration.ssp.export import export_scenario
    from orchestration.ssp.reference_case import interop_scenario

    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.3)
    return export_scenario(scenario, tmp_path_factory.mktemp("interop") / "loop.ssp")
