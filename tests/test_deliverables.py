"""The committed FMUs in ``fmus/`` are the deliverables: they must be what the sources build.

``ehss build`` rewrites them, byte for byte the same from the same sources (fixed archive
time stamps and order, GUIDs that hash the table and the sources, a deterministic
compile: fmu_common/build.py). This test builds every FMU afresh and compares the bytes,
so a user who imports ``fmus/*.fmu`` into another simulator gets the code this repo tests,
and ``make paper`` leaves ``git status`` clean.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fmu_common.build import read_fmu_members
from plant_fmu.build import build_native_fmus

ROOT = Path(__file__).resolve().parents[1]
FMU_DIR = ROOT / "fmus"


@pytest.fixture(scope="module")
def fresh(plant_fmu_path: Path, controller_fmu_path: Path, native_controller_fmu_path: Path,
          native_source_fmu_path: Path, native_plant3_fmu_path: Path,
          native_controller3_fmu_path: Path, native_source3_fmu_path: Path,
          tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Every deliverable built from the current sources, by file name."""
    native = build_native_fmus(tmp_path_factory.mktemp("native"))
    return {p.name: p for p in (plant_fmu_path, controller_fmu_path, *native,
                                native_controller_fmu_path, native_source_fmu_path,
                                native_plant3_fmu_path, native_controller3_fmu_path,
                                native_source3_fmu_path)}


def test_every_committed_fmu_is_a_deliverable(fresh: dict[str, Path]) -> None:
    assert sorted(p.name for p in FMU_DIR.glob("*.fmu")) == sorted(fresh)


@pytest.mark.parametrize("name", ["EhssPlant.fmu", "EhssController.fmu",
                                  "EhssPlantNative.fmu", "AcmeServoCylinder.fmu",
                                  "EhssControllerNative.fmu", "EhssSourceNative.fmu",
                                  "EhssPlantNative3.fmu", "EhssControllerNative3.fmu",
                                  "EhssSourceNative3.fmu"])
def test_committed_fmu_equals_a_fresh_build(fresh: dict[str, Path], name: str) -> None:
    committed = FMU_DIR / name
    assert committed.is_file(), f"{committed} missing: run `ehss build`"
    if committed.read_bytes() == fresh[name].read_bytes():
        return
    old, new = read_fmu_members(committed), read_fmu_members(fresh[name])
    stale = sorted(n for n in old.keys() | new.keys() if old.get(n) != new.get(n))
    pytest.fail(f"{name} is not what the sources build ({', '.join(stale) or 'archive'} "
                "differ): run `ehss build`")


def test_a_rebuild_gives_the_same_bytes(fresh: dict[str, Path], tmp_path: Path) -> None:
    """Two builds from the same sources, in other directories, are identical (the win64
    binaries too: no time stamp in their PE headers)."""
    from controller_fmu.build import build_native_fmu, build_native_fmu3
    from orchestration.apps.ssp.source_fmu.native import (
        build_native_source_fmu,
        build_native_source_fmu3,
    )
    from plant_fmu.build import build_native_fmu3 as build_native_plant3

    for path in (*build_native_fmus(tmp_path), build_native_fmu(tmp_path),
                 build_native_source_fmu(tmp_path), build_native_plant3(tmp_path),
                 build_native_fmu3(tmp_path), build_native_source_fmu3(tmp_path)):
        assert path.read_bytes() == fresh[path.name].read_bytes(), path.name
