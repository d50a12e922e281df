"""Every FMU loads and runs in a fresh virtual environment with fmpy but not this project,
under each CPython the FMUs claim (3.10 to 3.13).

For each interpreter (tests/support/fresh_venv.py finds it) the environment is created
once with ``uv venv`` and ``uv pip install fmpy==<pin>`` (the pin read from
pyproject.toml) and cached under ``~/.cache/ehss-cosim`` keyed by the fmpy pin and the
exact Python version; later runs reuse it (the first one needs the package registry, as
CI has). The probe script imports only the standard library and fmpy; the pythonfmu FMUs
run on that interpreter, so the closed loop must give the project venv's trace bit for bit.
"""

from __future__ import annotations

import json
import re
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.ssp import third_party as tp
from orchestration.apps.ssp.export import export_scenario
from plant_fmu.build import build_native_fmus
from support import fresh_venv
from support.reference_case import interop_scenario

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[1]
PROBE = REPO / "tests" / "support" / "fresh_venv_probe.py"
STOP, STEP = 0.1, 1e-3


def fmpy_pin() -> str:
    text = (REPO / "pyproject.toml").read_text()
    match = re.search(r'"fmpy==([^"]+)"', text)
    assert match, "fmpy must be pinned with == in pyproject.toml"
    return match.group(1)


#: The CPython versions the pythonfmu FMUs are claimed to load in (docs/hosts.md).
FMU_PYTHONS = ("3.10", "3.11", "3.12", "3.13")


def fmpy_venv(version: str) -> Path:
    """The cached fmpy-only venv of CPython ``version``; its ``bin/python``."""
    pin = fmpy_pin()
    base = fresh_venv.interpreter(version)
    venv = fresh_venv.CACHE / f"fresh-fmpy-{pin}-py{fresh_venv.python_version(base)}"
    python = venv / "bin" / "python"
    marker = venv / ".ehss-ready"
    if not marker.is_file():
        fresh_venv.make_venv(base, venv)
        fresh_venv.install(python, f"fmpy=={pin}")
        marker.write_text(pin)
    return python


@pytest.fixture(scope="module")
def fresh_pythons() -> dict[str, Path]:
    """Every venv of :data:`FMU_PYTHONS`, made (the first time) at the same time."""
    return fresh_venv.per_version(FMU_PYTHONS, fmpy_venv)


@pytest.fixture(params=FMU_PYTHONS)
def fresh_python(request: pytest.FixtureRequest, fresh_pythons: dict[str, Path]) -> Path:
    return fresh_pythons[request.param]


@pytest.fixture(scope="module")
def loop_files(plant_fmu_path, controller_fmu_path, tmp_path_factory) -> dict:
    """The FMUs to probe (pythonfmu pair, native plant and its vendor variant, the SSP's
    source) and the exported package, with the package's trace in this venv."""
    tmp = tmp_path_factory.mktemp("fresh")
    native, vendor = build_native_fmus(tmp / "native")
    ssp = export_scenario(interop_scenario(plant_fmu_path, controller_fmu_path,
                                           stop_time=STOP), tmp / "loop.ssp",
                         fmus="scenario")
    with zipfile.ZipFile(ssp) as zf:
        source = Path(zf.extract("resources/EhssSource.fmu", tmp / "x"))
    return {"ssp": ssp, "fmus": [plant_fmu_path, controller_fmu_path, native, vendor, source],
            "x": tp.run_fmpy_ssp(ssp, STEP, STOP)["plant.x"]}


def test_all_fmus_run_without_the_project(fresh_python, loop_files, tmp_path):
    proc = subprocess.run([str(fresh_python), str(PROBE), str(loop_files["ssp"]), repr(STOP),
                           repr(STEP), *map(str, loop_files["fmus"])], capture_output=True,
                          text=True, cwd=tmp_path, check=False, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout)
    assert report["python"] == fresh_venv.python_version(fresh_python)
    assert all(report["isolated"].values()), report["isolated"]
    models = [f["model"] for f in report["fmus"]]
    assert models == ["EhssPlant", "EhssController", "EhssPlantNative", "AcmeServoCylinder",
                      "EhssSource"]
    for fmu in report["fmus"]:
        assert fmu["problems"] == [], fmu
        assert all(np.isfinite(list(fmu["outputs"].values()))), fmu
    plant, native_out = report["fmus"][0]["outputs"], report["fmus"][2]["outputs"]
    assert plant["x"] == native_out["x"]  # the replica, alone, after ten steps
    assert report["fmus"][0]["cores"]["rk4_core_active"] == 2  # the plant's C core loaded
    # the closed loop on that interpreter equals the same runner in the project's venv
    np.testing.assert_array_equal(np.array(report["package_x"]), loop_files["x"])
