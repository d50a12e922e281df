"""The native C plant FMU: bit-for-bit replica of the Python plant, same interface, and a
vendor variant with other names that a scenario wires by its name map alone."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from orchestration.api import simulate
from plant_fmu.build import VENDOR_NAMES, build_native_fmus
from plant_fmu.parameters import PlantParameters
from support.physics_reference import reference_plant
from support.reference_case import interop_scenario

OUTPUTS = ("x", "v", "a", "p1", "p2", "pL", "q1", "q2", "xv", "F_spring", "x_meas",
           "p1_meas", "p2_meas")


@pytest.fixture(scope="module")
def native_fmus(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    native, vendor = build_native_fmus(tmp_path_factory.mktemp("native"))
    return native, vendor


class Native:
    """One instance of a native FMU driven directly through fmpy."""

    def __init__(self, path: Path, work: Path):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzip = extract(str(path), unzipdir=str(work))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="native")
        self.fmu.instantiate()

    def start(self, changes: dict) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in changes.items():
            if name == "seed":
                self.fmu.setInteger([self.vr[name]], [value])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def outputs(self) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in OUTPUTS])

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzip, ignore_errors=True)


CASES = {
    "paper": {},
    "noisy sensors": {"x_noise": 1e-5, "p_noise": 1e3, "x_res": 1e-6, "p_res": 100.0,
                      "seed": 12345},
    "spring, friction, damping": {"k_spring": 2000.0, "x_spring0": 0.02,
                                  "t_spring_on": 0.1, "F_c": 20.0, "v_c": 0.01, "B": 100.0},
    "dynamic spool": {"omega_v": 2 * math.pi * 100, "zeta_v": 0.7, "Kv": 1.9e-5},
    "end stop": {"x0": 0.099, "seed": 0, "x_noise": 1e-4},
}


@pytest.mark.parametrize("case", list(CASES))
def test_native_plant_is_bit_identical_to_python_plant(native_fmus, tmp_path, case):
    changes = CASES[case]
    native = Native(native_fmus[0], tmp_path / "u")
    native.start(changes)
    plant, sensors = reference_plant(PlantParameters().with_changes(**changes))

    def reference() -> list[float]:
        return [plant.x, plant.v, plant.a, plant.p1, plant.p2, plant.pL, plant.q1, plant.q2,
                plant.xv, plant.F_spring, sensors.x_meas, sensors.p1_meas, sensors.p2_meas]

    assert native.outputs() == reference()
    h = 1e-3
    for k in range(400):
        t = k * h
        u = 3.0 * math.sin(7.0 * t) + (12.0 if 0.2 < t < 0.25 else 0.0)
        F = 100.0 * math.sin(3.0 * t)
        native.fmu.setReal([native.vr["u"], native.vr["F_ext"]], [u, F])
        native.fmu.doStep(t, h)
        plant.advance(t, h, u, F)
        sensors.sample(plant.x, plant.p1, plant.p2)
        assert native.outputs() == reference(), f"step {k}"
    native.close()


def test_native_fmu_state_round_trip(native_fmus, tmp_path):
    native = Native(native_fmus[0], tmp_path / "u")
    native.start({"x_noise": 1e-5, "seed": 3})
    for k in range(10):
        native.fmu.setReal([native.vr["u"]], [1.0])
        native.fmu.doStep(k * 1e-3, 1e-3)
    blob = native.fmu.serializeFMUstate(native.fmu.getFMUstate())
    first = []
    for k in range(10, 20):
        native.fmu.doStep(k * 1e-3, 1e-3)
        first.append(native.outputs())
    native.fmu.setFMUstate(native.fmu.deSerializeFMUstate(blob))
    again = []
    for k in range(10, 20):
        native.fmu.doStep(k * 1e-3, 1e-3)
        again.append(native.outputs())
    native.close()
    assert again == first


def test_native_rejects_bad_parameters(native_fmus, tmp_path):
    native = Native(native_fmus[0], tmp_path / "u")
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        native.start({"m": -1.0})
    native.fmu.freeInstance()


@pytest.mark.parametrize("index", [0, 1])
def test_native_fmus_validate(native_fmus, index):
    path = native_fmus[index]
    assert validate_fmu(str(path)) == []
    fmutool = Path(sys.executable).parent / "fmutool"
    proc = subprocess.run([str(fmutool), "-input", str(path), "-check"],
                          capture_output=True, text=True, check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "compliant with FMI-2.0" in out
    assert "No semantic error" in out, out


def test_same_interface_as_pythonfmu_plant(native_fmus, plant_fmu_path):
    def interface(path: Path, rename: dict[str, str] | None = None) -> dict:
        back = {v: k for k, v in (rename or {}).items()}
        md = read_model_description(str(path))
        return {back.get(v.name, v.name): (v.causality, v.variability, v.type, v.unit or "")
                for v in md.modelVariables
                if v.causality in ("input", "output", "parameter")}  # the interface

    python = interface(plant_fmu_path)
    # rk4_core chooses how EhssPlant integrates (Python or its C core), not what: the
    # native plant is C throughout and has no such choice
    assert python.pop("rk4_core") == ("parameter", "fixed", "Integer", "")
    assert interface(native_fmus[0]) == python
    assert interface(native_fmus[1], VENDOR_NAMES) == python
    vendor_names = {v.name for v in read_model_description(str(native_fmus[1])).modelVariables}
    assert {"valve_cmd_V", "rod_position", "position_sensor"} <= vendor_names
    assert not {"u", "x", "x_meas"} & vendor_names


@pytest.mark.parametrize("which", ["native", "vendor"])
def test_swapped_plant_gives_the_same_closed_loop(native_fmus, plant_fmu_path,
                                                  controller_fmu_path, which):
    reference = simulate(interop_scenario(plant_fmu_path, controller_fmu_path,
                                              stop_time=0.3, algorithm="gauss-seidel"))
    path = native_fmus[0] if which == "native" else native_fmus[1]
    name_map = VENDOR_NAMES if which == "vendor" else None
    swapped = simulate(interop_scenario(path, controller_fmu_path, stop_time=0.3,
                                            algorithm="gauss-seidel", plant_name_map=name_map))
    assert reference.status == swapped.status == "completed"
    x_ref = reference.frame["plant.x"].to_numpy()
    x_new = swapped.frame["plant.x"].to_numpy()
    assert len(x_new) == 301
    assert np.max(np.abs(x_new - x_ref)) <= 1e-9  # 1 nm, the required agreement
    np.testing.assert_array_equal(x_new, x_ref)   # and in fact bit for bit
    np.testing.assert_array_equal(swapped.frame["controller.u"], reference.frame["controller.u"])


@pytest.mark.integration  # builds every FMU, in a subprocess
def test_ehss_build_compiles_the_native_plants(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "build", "-o",
                           str(tmp_path)], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    for name in ("EhssPlantNative.fmu", "AcmeServoCylinder.fmu", "EhssControllerNative.fmu",
                 "EhssSourceNative.fmu", "EhssPlant.fmu", "EhssController.fmu",
                 "EhssPlantNative3.fmu", "EhssControllerNative3.fmu", "EhssSourceNative3.fmu"):
        assert f"built {tmp_path / name}" in proc.stdout
        assert validate_fmu(str(tmp_path / name)) == []
    assert proc.stdout.splitlines()[-1] == "native FMU platforms: linux64, win64 rebuilt"
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "validate",
                           *(str(p) for p in sorted(tmp_path.glob("*.fmu")))],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.count(": OK") == 9


def test_ehss_build_platforms_option(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "build", "-o",
                           str(tmp_path), "--platforms", "win64,mac"], capture_output=True,
                          text=True, check=False)
    assert proc.returncode == 2
    assert "--platforms 'win64,mac': expected linux64 and optionally win64" in proc.stderr
