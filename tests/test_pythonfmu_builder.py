"""pythonfmu's builder is the installed package's, whatever FMU the process has loaded
(fmu_common.build.pythonfmu_builder): a pythonfmu FMU loaded first imports ``pythonfmu``
from its own ``resources/``, whose copy has no binaries to put into a new FMU."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fmu_common.build import read_fmu_members

DRIVER = Path(__file__).parent / "support" / "build_after_load.py"
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("mode", ["live", "released"])
def test_a_build_after_loading_a_pythonfmu_fmu_is_the_clean_build(
        mode: str, controller_fmu_path: Path, tmp_path: Path) -> None:
    """The process loads EhssController (kept instantiated, or freed and its folder
    deleted), then builds EhssController: byte for byte the build of a clean process,
    with its binaries; then a tiny plant twice, both with binaries; the loaded FMU's
    ``pythonfmu`` is back afterwards and a live instance still steps."""
    done = subprocess.run([sys.executable, str(DRIVER), str(controller_fmu_path),
                           str(tmp_path / "out"), mode], capture_output=True, text=True,
                          cwd=ROOT, check=False, timeout=300)
    lines = [x for x in done.stdout.splitlines() if x.startswith("{")]
    assert done.returncode == 0 and lines, done.stderr[-3000:]
    seen = json.loads(lines[-1])
    # the precondition: the loaded FMU's copy of pythonfmu was the one in sys.modules
    assert Path(seen["before"]).is_relative_to(seen["unzip"])
    assert seen["after"] == seen["before"]
    built = Path(seen["built"])
    members = read_fmu_members(built)
    assert {"binaries/linux64/EhssController.so",
            "binaries/linux64/EhssController_pythonfmu.so"} <= set(members)
    assert built.read_bytes() == controller_fmu_path.read_bytes()
    for tiny in map(Path, seen["tiny"]):  # the second imports the first one's slave module
        assert f"binaries/linux64/{tiny.stem}.so" in read_fmu_members(tiny), tiny
    if mode == "live":
        assert seen["step"] == 0
