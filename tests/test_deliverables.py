"""The committed FMUs in ``fmus/`` are the deliverables: they must match the sources.

``ehss build`` rewrites them; this test fails when a source changed and nobody rebuilt, so
a user who imports ``fmus/*.fmu`` into another simulator gets the code this repo tests.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FMU_DIR = ROOT / "fmus"

#: FMU file -> {member inside the FMU: source file in the repository}.
BUNDLED_SOURCES: dict[str, dict[str, Path]] = {
    "EhssPlant.fmu": {
        "resources/ehss_plant_slave.py": ROOT / "plant_fmu/ehss_plant_slave.py",
        **{f"resources/ehss_plant_core/{name}": ROOT / "plant_fmu" / name
           for name in ("parameters.py", "physics.py", "rk4_steppers.py", "sensors.py")},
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
    },
    "AcmeServoCylinder.fmu": {
        "sources/ehss_plant_native.c": ROOT / "plant_fmu/native/ehss_plant_native.c",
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

