"""The built ``EhssPlant.fmu`` through fmpy: conformity, state, reset, instances, errors."""

from __future__ import annotations

import ast
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from plant_fmu.parameters import PARAMETER_INFO, PlantParameters, parameter_set
from support.physics_reference import reference_plant
from support.plant_instance import PlantInstance

BIN = Path(sys.executable).parent
CONTRACT_OUTPUTS = {"x": "m", "v": "m/s", "a": "m/s2", "p1": "Pa", "p2": "Pa", "pL": "Pa",
                    "q1": "m3/s", "q2": "m3/s", "xv": "m", "F_spring": "N", "x_meas": "m",
                    "p1_meas": "Pa", "p2_meas": "Pa"}


class Plant(PlantInstance):
    """One FMU instance, initialised with :meth:`init`, stepped with :meth:`step`."""

    def init(self, **params: float) -> None:
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in params.items():
            if name == "seed":
                self.fmu.setInteger([self.vr[name]], [int(value)])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])
        self.fmu.exitInitializationMode()

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def step(self, t: float, u: float, F_ext: float = 0.0, h: float = 1e-3) -> None:
        self.fmu.setReal([self.vr["u"], self.vr["F_ext"]], [u, F_ext])
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)


@pytest.fixture(scope="module")
def unzipped(plant_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(plant_fmu_path), str(tmp_path_factory.mktemp("plant_unzipped")))


def _controlled_run(plant: Plant, t0: float, n: int) -> list[list[float]]:
    out = []
    for i in range(n):
        t = t0 + i * 1e-3
        x_meas, = plant.get("x_meas")
        x_d = 0.035 + 0.025 * math.sin(math.pi * t / 2)
        plant.step(t, 30.0 * (x_d - x_meas))
        out.append(plant.get("x", "v", "p1", "p2", "x_meas", "p1_meas", "p2_meas", "a"))
    return out


NOISY = {"x_noise": 2e-6, "x_res": 1e-6, "p_noise": 2e3, "p_res": 100.0, "seed": 11}


def test_fmpy_validate_passes(plant_fmu_path: Path) -> None:
    result = subprocess.run([str(BIN / "fmpy"), "validate", str(plant_fmu_path)],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "No problems found" in result.stdout


def test_fmutool_check_passes(plant_fmu_path: Path) -> None:
    result = subprocess.run([str(BIN / "fmutool"), "-input", str(plant_fmu_path), "-check"],
                            capture_output=True, text=True, check=False)
    text = result.stdout + result.stderr
    assert result.returncode == 0, text
    assert "compliant with FMI-2.0" in text and "No semantic error" in text


def test_model_description_has_the_contract(plant_fmu_path: Path) -> None:
    md = read_model_description(str(plant_fmu_path))
    variables = {v.name: v for v in md.modelVariables}
    assert md.coSimulation.modelIdentifier == "EhssPlant"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    for name, unit in {"u": "V", "F_ext": "N"}.items():
        assert variables[name].causality == "input" and variables[name].unit == unit
    for name, unit in CONTRACT_OUTPUTS.items():
        assert variables[name].causality == "output", name
        assert variables[name].unit == unit, name
        assert variables[name].description, name
    for name, (unit, _) in PARAMETER_INFO.items():
        assert variables[name].causality == "parameter", name
        assert variables[name].description, name
        if unit != "1":
            assert variables[name].unit == unit, name
    defaults = PlantParameters()
    assert float(variables["Kv"].start) == defaults.Kv == 1e-3
    assert float(variables["rho"].start) == 850.0
    assert int(variables["seed"].start) == defaults.seed


def test_fmu_is_self_contained(plant_fmu_path: Path) -> None:
    """The FMU's Python imports only the standard library, pythonfmu and its own package."""
    allowed = set(sys.stdlib_module_names) | {"pythonfmu", "ehss_plant_core", "__future__"}
    with zipfile.ZipFile(plant_fmu_path) as z:
        names = z.namelist()
        sources = {n: z.read(n).decode() for n in names
                   if n.startswith("resources/") and n.endswith(".py")
                   and not n.startswith("resources/pythonfmu/")}
    assert "resources/ehss_plant_slave.py" in sources
    assert {"resources/ehss_plant_core/physics.py", "resources/ehss_plant_core/parameters.py",
            "resources/ehss_plant_core/sensors.py"} <= set(sources)
    for name, text in sources.items():
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                roots = {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                roots = {node.module.split(".")[0]}
            else:
                continue
            assert roots <= allowed, (name, roots)
            assert "plant_fmu" not in roots and "numpy" not in roots


_REAL = parameter_set("realistic_valve")
REALISTIC_SPOOL = {"Kv": _REAL.Kv, "omega_v": _REAL.omega_v, "zeta_v": _REAL.zeta_v,
                   "x_noise": 1e-6, "seed": 5}


@pytest.mark.parametrize("settings", [NOISY, REALISTIC_SPOOL], ids=["static", "spool"])
def test_fmu_matches_the_physics_module_bit_for_bit(plant_fmu_path: Path, unzipped: str,
                                                    settings: dict) -> None:
    plant = Plant(plant_fmu_path, unzipped)
    plant.init(**settings)
    fmu_run = _controlled_run(plant, 0.0, 300)
    plant.close()
    model, sensors = reference_plant(PlantParameters(**settings))
    for i in range(300):
        t = i * 1e-3
        x_d = 0.035 + 0.025 * math.sin(math.pi * t / 2)
        model.advance(t, 1e-3, 30.0 * (x_d - sensors.x_meas), 0.0)
        sensors.sample(model.x, model.p1, model.p2)
        assert fmu_run[i] == [model.x, model.v, model.p1, model.p2, sensors.x_meas,
                              sensors.p1_meas, sensors.p2_meas, model.a]


def test_state_save_restore_continues_bit_for_bit(plant_fmu_path: Path, unzipped: str) -> None:
    plant = Plant(plant_fmu_path, unzipped)
    plant.init(**NOISY, k_spring=500.0, t_spring_on=0.15)
    _controlled_run(plant, 0.0, 100)
    state = plant.fmu.getFMUstate()
    serialized = plant.fmu.serializeFMUstate(state)
    first = _controlled_run(plant, 0.1, 200)
    plant.fmu.setFMUstate(state)
    again = _controlled_run(plant, 0.1, 200)
    assert again == first
    restored = plant.fmu.deSerializeFMUstate(serialized)
    plant.fmu.setFMUstate(restored)
    assert _controlled_run(plant, 0.1, 200) == first
    plant.fmu.freeFMUstate(state)
    plant.fmu.freeFMUstate(restored)
    # a serialised state carries everything: a fresh instance with default parameters
    # continues exactly as the original did
    other = Plant(plant_fmu_path, unzipped, "other")
    other.init()
    other_state = other.fmu.deSerializeFMUstate(serialized)
    other.fmu.setFMUstate(other_state)
    assert _controlled_run(other, 0.1, 200) == first
    other.fmu.freeFMUstate(other_state)
    other.close()
    # the noise really is there (so the PRNG state was part of what was restored)
    x, x_meas = first[-1][0], first[-1][4]
    assert x != x_meas
    plant.close()


def test_reset_returns_to_the_instantiated_state(plant_fmu_path: Path, unzipped: str) -> None:
    plant = Plant(plant_fmu_path, unzipped)
    plant.init(**NOISY)
    first = _controlled_run(plant, 0.0, 50)
    plant.fmu.reset()
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.enterInitializationMode()  # getters: from initialisation mode on (FMI 2.0)
    assert plant.fmu.getReal([plant.vr["x_noise"]]) == [0.0]  # parameters back to defaults
    plant.fmu.reset()
    plant.init(**NOISY)
    assert _controlled_run(plant, 0.0, 50) == first
    plant.close()


def test_two_instances_are_independent(plant_fmu_path: Path, unzipped: str) -> None:
    a = Plant(plant_fmu_path, unzipped, "a")
    b = Plant(plant_fmu_path, unzipped, "b")
    a.init(**NOISY)
    b.init(x0=0.07, m=8.0)
    for i in range(100):
        a.step(i * 1e-3, 0.02)
        b.step(i * 1e-3, -0.02)
    xa, xb = a.get("x")[0], b.get("x")[0]
    solo = Plant(plant_fmu_path, unzipped, "solo")
    solo.init(**NOISY)
    for i in range(100):
        solo.step(i * 1e-3, 0.02)
    assert solo.get("x")[0] == xa
    assert xa > 0.035 and xb < 0.07
    for p in (a, b, solo):
        p.close()


@pytest.mark.parametrize("name, value, cause", [
    ("m", 0.0, "parameter 'm'"),
    ("beta_e", -1.0, "parameter 'beta_e'"),
    ("x0", 0.2, "parameter 'x0'"),
    ("V20", 2.0e-5, "parameter 'V20'"),
    ("A1", float("nan"), "parameter 'A1'"),
])
def test_non_physical_parameter_gives_fmi2error(plant_fmu_path: Path, unzipped: str,
                                                name: str, value: float, cause: str) -> None:
    plant = Plant(plant_fmu_path, unzipped)
    with pytest.raises(FMICallException) as err:
        plant.init(**{name: value})
    assert err.value.status == 3  # fmi2Error, not fmi2Fatal
    assert any(status == 3 and cause in msg for status, msg in plant.messages), plant.messages
    plant.fmu.freeInstance()


@pytest.mark.parametrize("u, F_ext, cause", [(float("nan"), 0.0, "non-finite u"),
                                             (0.0, float("inf"), "non-finite F_ext")])
def test_non_finite_input_gives_fmi2error(plant_fmu_path: Path, unzipped: str, u: float,
                                          F_ext: float, cause: str) -> None:
    plant = Plant(plant_fmu_path, unzipped)
    plant.init()
    plant.step(0.0, 0.01)
    with pytest.raises(FMICallException) as err:
        plant.step(1e-3, u, F_ext)
    assert err.value.status == 3
    assert any(status == 3 and cause in msg for status, msg in plant.messages), plant.messages
    assert all(math.isfinite(v) for v in plant.get("x", "v", "p1", "p2"))
    plant.fmu.reset()  # usable again after an error
    plant.init()
    plant.step(0.0, 0.01)
    assert math.isfinite(plant.get("x")[0])
    plant.close()


def test_non_positive_step_size_gives_fmi2error(plant_fmu_path: Path, unzipped: str) -> None:
    plant = Plant(plant_fmu_path, unzipped)
    plant.init()
    with pytest.raises(FMICallException) as err:
        plant.step(0.0, 0.01, h=0.0)
    assert err.value.status == 3
    assert any(status == 3 and "communicationStepSize must be finite and > 0, got 0" in msg
               for status, msg in plant.messages), plant.messages
    plant.fmu.freeInstance()


def test_clock_starts_at_the_experiment_start_time(plant_fmu_path: Path, unzipped: str) -> None:
    """fmi2SetupExperiment's start time survives initialisation: a spring switched on at
    0.2 s already pulls at t0 = 0.5 s, and not when the experiment starts at 0."""
    forces = {}
    for t0 in (0.0, 0.5):
        plant = Plant(plant_fmu_path, unzipped, name=f"t0_{t0}")
        plant.fmu.setupExperiment(startTime=t0)
        for name, value in {"k_spring": 1e4, "x_spring0": 0.0, "t_spring_on": 0.2}.items():
            plant.fmu.setReal([plant.vr[name]], [value])
        plant.fmu.enterInitializationMode()
        plant.fmu.exitInitializationMode()
        forces[t0] = plant.get("F_spring")[0]
        plant.close()
    assert forces[0.0] == 0.0
    assert forces[0.5] == pytest.approx(1e4 * PlantParameters().x0)
