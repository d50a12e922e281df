"""The native RK4 core (plant_fmu/rk4_native.py, native/ehss_rk4_module.c): the same numbers
as the Python core, bit for bit, and EhssPlant's ``rk4_core`` parameter."""

from __future__ import annotations

import json
import math
import random
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from orchestration.fmi_logging import logging_callbacks, release
from plant_fmu.build import CORE_PACKAGE
from plant_fmu.native.build import compile_rk4_module, rk4_module_digest
from plant_fmu.parameters import PlantParameters, parameter_set
from plant_fmu.physics import HydraulicPlant, NonFiniteError
from plant_fmu.rk4_native import MODULE_FILE, NativeCoreUnavailableError, NativeSteppers, load
from plant_fmu.rk4_steppers import make_steppers

FMI2_ERROR = 3


@pytest.fixture(scope="module")
def native(tmp_path_factory: pytest.TempPathFactory) -> NativeSteppers:
    """The native core compiled from the current sources."""
    return NativeSteppers(load(compile_rk4_module(tmp_path_factory.mktemp("rk4"))))


#: Parameter sets that switch every optional part of the right-hand side on or off.
CASES = {
    "paper": PlantParameters(),
    "realistic_valve": parameter_set("realistic_valve"),
    "spool": PlantParameters(omega_v=2 * math.pi * 80.0, zeta_v=0.6, xv_max=8e-4),
    "friction_damping_leakage": PlantParameters(F_c=25.0, v_c=2e-3, B=150.0, k=800.0,
                                                Ce=2e-13),
    "spring": PlantParameters(k_spring=3000.0, x_spring0=0.02, F_spring0=15.0,
                              t_spring_on=0.4, t_spring_off=1.1),
    "sqrt_law": PlantParameters(dp_lam=0.0),
    "wide_laminar": PlantParameters(dp_lam=2e5),
}


def _closed_loop(plant: HydraulicPlant, steps: int, seed: int) -> list[tuple]:
    """A noisy P loop over the paper's sinusoid that also pushes into both end stops."""
    rng = random.Random(seed)
    out = []
    for i in range(steps):
        t = i * 1e-3
        x_d = 0.035 + 0.025 * math.sin(math.pi * t / 2)
        if 0.6 <= t < 0.8:
            x_d = plant.params.x_max + 0.01  # into the upper end stop
        elif 1.0 <= t < 1.2:
            x_d = plant.params.x_min - 0.01  # into the lower one
        u = 40.0 * (x_d - plant.x) + rng.gauss(0.0, 0.3)
        F_ext = 50.0 * math.sin(7.0 * t)
        out.append((plant.advance(t, 1e-3, u, F_ext), plant.last_substeps,
                    (plant.xv, plant.vxv)))
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_plant_is_bit_for_bit_with_either_core(native: NativeSteppers, case: str) -> None:
    params = CASES[case]
    python_run = _closed_loop(HydraulicPlant(params), 1500, seed=5)
    native_run = _closed_loop(HydraulicPlant(params, native), 1500, seed=5)
    assert python_run == native_run
    assert max(n for _, n, _ in python_run) >= 2  # several substeps were exercised


def test_steppers_agree_on_random_states(native: NativeSteppers) -> None:
    """Both steppers at random states, openings, step sizes and substep counts (including
    the stiffness rule and negative openings), exactly."""
    rng = random.Random(17)
    for params in (CASES["paper"], CASES["spool"], CASES["spring"]):
        (py_static, py_spool), (c_static, c_spool) = make_steppers(params), native(params)
        for _ in range(400):
            t = rng.uniform(0.0, 2.0)
            h = rng.choice((1e-3, 2e-3, 3.7e-4))
            n = rng.randint(1, 4)
            x = rng.uniform(params.x_min - 1e-3, params.x_max + 1e-3)
            v = rng.uniform(-0.5, 0.5)
            p1, p2 = rng.uniform(0.0, params.ps), rng.uniform(0.0, params.ps)
            xe = rng.uniform(-1.2, 1.2) * params.spool_limit()
            F_ext = rng.uniform(-200.0, 200.0)
            assert c_static(t, h, n, x, v, p1, p2, xe, F_ext) == \
                py_static(t, h, n, x, v, p1, p2, xe, F_ext)
            xv, vxv = xe, rng.uniform(-0.3, 0.3)
            xc = rng.uniform(-1.5, 1.5) * params.spool_limit()
            assert c_spool(t, h, n, x, v, p1, p2, xv, vxv, xc, F_ext) == \
                py_spool(t, h, n, x, v, p1, p2, xv, vxv, xc, F_ext)


def test_non_finite_state_is_reported_by_both_cores(native: NativeSteppers) -> None:
    for make in (None, native):
        plant = HydraulicPlant(PlantParameters(), make)
        plant.set_state([0.03, math.nan, 1e6, 1e6, 0.0, 0.0], 0.0)
        with pytest.raises(NonFiniteError) as err:
            plant.advance(0.0, 1e-3, 1.0, 0.0)
        assert err.value.name in ("x", "v", "p1", "p2")


def test_native_steppers_reject_bad_arguments(native: NativeSteppers) -> None:
    static_step, spool_step = native(PlantParameters())
    with pytest.raises(TypeError, match="static_step"):
        static_step(0.0, 1e-3, 1, 0.0)
    with pytest.raises(ValueError, match="n must be"):
        static_step(0.0, 1e-3, 0, 0.03, 0.0, 1e6, 1e6, 0.0, 0.0)
    with pytest.raises(TypeError):
        spool_step(0.0, 1e-3, 1, "x", 0.0, 1e6, 1e6, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="constants"):
        native.module.Steppers((1.0, 2.0))


def test_load_names_why_the_core_is_unavailable(tmp_path: Path) -> None:
    with pytest.raises(NativeCoreUnavailableError, match="not found"):
        load(tmp_path / MODULE_FILE)
    junk = tmp_path / "junk" / MODULE_FILE
    junk.parent.mkdir()
    junk.write_bytes(b"not a shared library")
    with pytest.raises(NativeCoreUnavailableError, match="cannot be loaded"):
        load(junk)


def test_module_names_its_sources(native: NativeSteppers) -> None:
    assert native.module.SOURCE_SHA256 == rk4_module_digest()


# -- the FMU's rk4_core parameter -----------------------------------------------------------
class Plant:
    """One EhssPlant instance through fmpy, messages collected."""

    def __init__(self, fmu: Path, unzipped: str) -> None:
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.callbacks, self._key = logging_callbacks(
            lambda status, text: self.messages.append((status, text)))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                             modelIdentifier="EhssPlant", instanceName="rk4")
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def start(self, rk4_core: int, **params: float) -> int:
        """Set rk4_core and Real parameters, end initialisation; the core in use."""
        self.fmu.setInteger([self.vr["rk4_core"]], [rk4_core])
        for name, value in params.items():
            self.fmu.setReal([self.vr[name]], [value])
        self.fmu.exitInitializationMode()
        return self.fmu.getInteger([self.vr["rk4_core_active"]])[0]

    def run(self, steps: int) -> list[list[float]]:
        names = ["x", "v", "a", "p1", "p2", "q1", "q2", "xv", "x_meas", "p1_meas"]
        refs = [self.vr[n] for n in names]
        out = []
        for i in range(steps):
            t = i * 1e-3
            x_meas = self.fmu.getReal([self.vr["x_meas"]])[0]
            u = 30.0 * (0.035 + 0.025 * math.sin(math.pi * t / 2) - x_meas)
            self.fmu.setReal([self.vr["u"]], [u])
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=1e-3)
            out.append(self.fmu.getReal(refs))
        return out

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        release(self._key)


@pytest.fixture(scope="module")
def unzipped(plant_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(plant_fmu_path), str(tmp_path_factory.mktemp("rk4_plant")))


def test_fmu_cores_give_the_same_run(plant_fmu_path: Path, unzipped: str) -> None:
    noisy = {"x_noise": 2e-6, "x_res": 1e-6, "p_noise": 2e3, "omega_v": 500.0}
    runs = {}
    for core, expected in ((0, 2), (1, 1), (2, 2)):
        plant = Plant(plant_fmu_path, unzipped)
        assert plant.start(core, **noisy) == expected
        runs[core] = plant.run(400)
        plant.close()
        assert not [m for s, m in plant.messages if s >= 1], plant.messages  # no warning
    assert runs[0] == runs[1] == runs[2]


def test_fmu_rejects_an_unknown_core(plant_fmu_path: Path, unzipped: str) -> None:
    plant = Plant(plant_fmu_path, unzipped)
    with pytest.raises(FMICallException) as err:
        plant.start(7)
    assert err.value.status == FMI2_ERROR
    assert any(s == FMI2_ERROR and "rk4_core" in m and "got 7" in m
               for s, m in plant.messages), plant.messages
    plant.fmu.freeInstance()
    release(plant._key)


#: Run in a fresh interpreter (a second EhssPlant in this process would reuse the first
#: one's ehss_plant_core package): the core in use, or the error, and the messages.
PROBE = """
import json, sys
from pathlib import Path
from fmpy import extract
sys.path.insert(0, sys.argv[3])
from test_plant_rk4_native import Plant
from fmpy.fmi1 import FMICallException
fmu = Path(sys.argv[1])
plant = Plant(fmu, extract(str(fmu)))
try:
    result = plant.start(int(sys.argv[2]))
except FMICallException as exc:
    result = f"status {exc.status}"
print(json.dumps([result, plant.messages]))
"""


@pytest.mark.parametrize("core, expected, status, text", [
    (0, 1, 1, "runs the Python core"),  # fmi2Warning, then the Python core
    (2, "status 3", 3, "rk4_core = 2 (native), but the native RK4 core is unavailable"),
])
def test_fmu_without_the_native_core(plant_fmu_path: Path, tmp_path: Path, core: int,
                                     expected: object, status: int, text: str) -> None:
    """An EhssPlant whose native module is absent (as on a platform it was not built for):
    auto falls back to Python with a warning; rk4_core = 2 fails with fmi2Error."""
    stripped = _without_native_core(plant_fmu_path, tmp_path / "EhssPlant.fmu")
    done = subprocess.run([sys.executable, "-c", PROBE, str(stripped), str(core),
                           str(Path(__file__).parent)], capture_output=True, text=True,
                          timeout=120, cwd=Path(__file__).parents[1])
    assert done.returncode == 0, done.stderr
    result, messages = json.loads(done.stdout.strip().splitlines()[-1])
    assert result == expected
    assert any(s == status and text in m and "not found" in m for s, m in messages), messages


RESTORE_PROBE = """
import json, sys
from pathlib import Path
from fmpy import extract
sys.path.insert(0, sys.argv[3])
from test_plant_rk4_native import Plant
fmu = Path(sys.argv[1])
plant = Plant(fmu, extract(str(fmu)))
plant.start(0)
state = plant.fmu.deSerializeFMUstate(Path(sys.argv[2]).read_bytes())
plant.fmu.setFMUstate(state)
active = plant.fmu.getInteger([plant.vr["rk4_core_active"]])[0]
print(json.dumps([active, plant.run(200), plant.messages]))
"""


def _without_native_core(fmu: Path, dest: Path) -> Path:
    """A copy of ``fmu`` without the compiled core (as on a platform it was not built for)."""
    member = f"resources/{CORE_PACKAGE}/{MODULE_FILE}"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(dest, "w") as dst:
        assert member in src.namelist()
        for item in src.infolist():
            if item.filename != member:
                dst.writestr(item, src.read(item.filename))
    return dest


def test_state_saved_with_the_c_core_continues_where_it_cannot_load(
        plant_fmu_path: Path, unzipped: str, tmp_path: Path) -> None:
    """A serialised state from a C-core run, restored in an FMU without the C core, goes on
    with the Python core (with a warning) and gives the very same continuation."""
    plant = Plant(plant_fmu_path, unzipped)
    assert plant.start(0) == 2
    plant.run(150)
    saved = tmp_path / "state.bin"
    saved.write_bytes(bytes(plant.fmu.serializeFMUstate(plant.fmu.getFMUstate())))
    expected = plant.run(200)  # run() restarts its reference clock at t = 0: same inputs
    plant.close()
    stripped = _without_native_core(plant_fmu_path, tmp_path / "EhssPlant.fmu")
    done = subprocess.run([sys.executable, "-c", RESTORE_PROBE, str(stripped), str(saved),
                           str(Path(__file__).parent)], capture_output=True, text=True,
                          timeout=120, cwd=Path(__file__).parents[1])
    assert done.returncode == 0, done.stderr
    active, continued, messages = json.loads(done.stdout.strip().splitlines()[-1])
    assert active == 1
    assert continued == expected
    assert any(s == 1 and "restored state ran the native RK4 core" in m for s, m in messages)
