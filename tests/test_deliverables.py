"""The committed FMUs in ``fmus/`` are the deliverables: they must match the sources.

``ehss build`` rewrites them; this test fails when a source changed and nobody rebuilt, so
a user who imports ``fmus/*.fmu`` into another simulator gets the code this repo tests.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from plant_fmu.build import CORE_MODULES, CORE_PACKAGE
from plant_fmu.native.build import rk4_module_digest
from plant_fmu.rk4_native import MODULE_FILE, load

ROOT = Path(__file__).resolve().parents[1]
FMU_DIR = ROOT / "fmus"

#: FMU file -> {member inside the FMU: source file in the repository}.
BUNDLED_SOURCES: dict[str, dict[str, Path]] = {
    "EhssPlant.fmu": {
        "resources/ehss_plant_slave.py": ROOT / "plant_fmu/ehss_plant_slave.py",
        **{f"resources/ehss_plant_core/{name}": ROOT / "plant_fmu" / name
           for name in CORE_MODULES},
        "resources/ehss_plant_core/slave_support.py": ROOT / "plant_fmu/shim/slave_support.py",
    },
    "EhssController.fmu": {
        "resources/ehss_controller_slave.py": ROOT / "controller_fmu/ehss_controller_slave.py",
        **{f"resources/ehss_controller_core/{p.name}": p
           for p in sorted((ROOT / "controller_fmu").glob("*.py"))
           if p.name not in ("__init__.py", "build.py", "ehss_controller_slave.py")},
        "resources/ehss_controller_core/slave_support.py":
            ROOT / "plant_fmu/shim/slave_support.py",
    },
    "EhssPlantNative.fmu": {
        "sources/ehss_plant_native.c": ROOT / "plant_fmu/native/ehss_plant_native.c",
        "sources/ehss_plant_core.h": ROOT / "plant_fmu/native/ehss_plant_core.h",
    },
    "AcmeServoCylinder.fmu": {
        "sources/ehss_plant_native.c": ROOT / "plant_fmu/native/ehss_plant_native.c",
        "sources/ehss_plant_core.h": ROOT / "plant_fmu/native/ehss_plant_core.h",
    },
}


@pytest.mark.parametrize("fmu_name", sorted(BUNDLED_SOURCES))
def test_committed_fmu_carries_the_current_sources(fmu_name: str) -> None:
    """Every source file bundled in a committed FMU equals the file in the repository."""
    path = FMU_DIR / fmu_name
    assert path.is_file(), f"{path} missing: run `ehss build`"
    stale = []
    with zipfile.ZipFile(path) as fmu:
        members = set(fmu.namelist())
        for member, source in BUNDLED_SOURCES[fmu_name].items():
            if member not in members:
                stale.append(f"{member} (missing)")
            elif fmu.read(member) != source.read_bytes():
                stale.append(member)
    assert not stale, f"{fmu_name} is stale ({', '.join(stale)}): run `ehss build`"



def test_committed_plant_bundles_the_current_native_core(tmp_path: Path) -> None:
    """The compiled RK4 core inside the committed EhssPlant.fmu was built from the current
    C sources (their SHA-256 is compiled into it)."""
    member = f"resources/{CORE_PACKAGE}/{MODULE_FILE}"
    with zipfile.ZipFile(FMU_DIR / "EhssPlant.fmu") as fmu:
        assert member in fmu.namelist(), f"{member} missing: run `ehss build`"
        target = tmp_path / MODULE_FILE
        target.write_bytes(fmu.read(member))
    assert load(target).SOURCE_SHA256 == rk4_module_digest(), (
        "EhssPlant.fmu's native RK4 core is stale: run `ehss build`")
