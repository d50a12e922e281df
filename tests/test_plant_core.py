"""The plant's C core (plant_fmu/c/plant_core.c through the extension py_core.c) against the
readable reference plant_fmu/physics.py + sensors.py, and EhssPlant's ``rk4_core``.

The bound is 1e-12 relative (what a platform whose libm rounds tanh, sqrt or log
differently may need); on this platform the two agree bit for bit, and the tests assert
that too.
"""

from __future__ import annotations

import json
import math
import random
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import extract
from fmpy.fmi1 import FMICallException

from fmu_common.build import compile_extension, extension_sources, source_digest
from orchestration.master.fmi import release
from plant_fmu.build import CORE_PACKAGE, python_spec, table
from plant_fmu.core import MODULE_FILE, CoreUnavailableError, load
from plant_fmu.parameters import PlantParameters, parameter_set
from plant_fmu.physics import HydraulicPlant, NonFiniteError, StateRangeError
from plant_fmu.sensors import SensorModel
from support.plant_instance import Plant

FMI2_ERROR = 3
REL = 1e-12


@pytest.fixture(scope="module")
def ext(tmp_path_factory: pytest.TempPathFactory):
    """The C core compiled from the current sources."""
    spec = python_spec().extension
    return load(compile_extension(spec, table(), tmp_path_factory.mktemp("core")))


#: Parameter sets that switch every optional part of the right-hand side on or off.
CASES = {
    "paper": PlantParameters(),
    "realistic_valve": parameter_set("realistic_valve"),
    "spool": PlantParameters(omega_v=2 * math.pi * 80.0, zeta_v=0.6, xv_max=8e-4),
    "friction_damping_leakage": PlantParameters(F_c=25.0, v_c=2e-3, B=150.0, k=800.0,
                                                Ce=2e-13),
    "stribeck": PlantParameters(F_c=25.0, F_st=15.0, v_st=5e-3, v_c=1e-3, B=300.0),
    "valve_leakage": PlantParameters(C_vl=4e-12, Ci=0.0),
    "spring": PlantParameters(k_spring=3000.0, x_spring0=0.02, F_spring0=15.0,
                              t_spring_on=0.4, t_spring_off=1.1),
    "sqrt_law": PlantParameters(dp_lam=0.0),
    "wide_laminar": PlantParameters(dp_lam=2e5),
    "noisy_sensors": PlantParameters(x_noise=1e-5, p_noise=1e3, x_res=1e-6, p_res=100.0,
                                     seed=12345),
}


class Reference:
    """physics.py + sensors.py with the C core's ``advance`` and ``get_state``."""

    def __init__(self, params: PlantParameters, t0: float = 0.0) -> None:
        self.plant = HydraulicPlant(params)
        self.plant.t = t0
        self.sensors = SensorModel(params.x_res, params.x_noise, params.p_res,
                                   params.p_noise, params.seed)
        self.sensors.sample(self.plant.x, self.plant.p1, self.plant.p2)

    def outputs(self) -> tuple[float, ...]:
        p, s = self.plant, self.sensors
        return (p.x, p.v, p.a, p.p1, p.p2, p.pL, p.q1, p.q2, p.xv, p.F_spring, s.x_meas,
                s.p1_meas, s.p2_meas)

    def advance(self, t: float, h: float, u: float, F_ext: float) -> tuple[float, ...]:
        self.plant.advance(t, h, u, F_ext)
        self.sensors.sample(self.plant.x, self.plant.p1, self.plant.p2)
        return self.outputs()

    def get_state(self) -> list:
        p = self.plant
        return [[p.t, *p.state, p.u, p.F_ext], self.sensors.get_state()]


def assert_agree(c: tuple[float, ...], py: tuple[float, ...]) -> None:
    """Within 1e-12 relative (1e-300 absolute near 0), and here bit for bit."""
    assert len(c) == len(py)
    for a, b in zip(c, py, strict=True):
        assert a == pytest.approx(b, rel=REL, abs=1e-300)
    assert c == py


@pytest.mark.parametrize("case", sorted(CASES))
def test_core_equals_the_reference_in_closed_loop(ext, case: str) -> None:
    """A noisy P loop over the paper's sinusoid that also pushes into both end stops."""
    params = CASES[case]
    ref = Reference(params)
    c = ext.Plant(params.as_vector(), 0.0)
    assert_agree(c.outputs(), ref.outputs())
    rng = random.Random(5)
    substeps = []
    for i in range(1500):
        t = i * 1e-3
        x_d = 0.035 + 0.025 * math.sin(math.pi * t / 2)
        if 0.6 <= t < 0.8:
            x_d = params.x_max + 0.01  # into the upper end stop
        elif 1.0 <= t < 1.2:
            x_d = params.x_min - 0.01  # into the lower one
        u = 40.0 * (x_d - ref.plant.x) + rng.gauss(0.0, 0.3)
        F_ext = 50.0 * math.sin(7.0 * t)
        assert_agree(c.advance(t, 1e-3, u, F_ext), ref.advance(t, 1e-3, u, F_ext))
        assert c.last_substeps == ref.plant.last_substeps
        substeps.append(c.last_substeps)
    assert c.get_state() == ref.get_state()
    assert max(substeps) >= 2  # several substeps were exercised


def _random_parameters(rng: random.Random) -> PlantParameters:
    base = rng.choice([PlantParameters(), parameter_set("realistic_valve")])
    changes = {"F_c": rng.choice([0.0, rng.uniform(0.0, 50.0)]), "v_c": rng.uniform(1e-3, 0.05),
               "B": rng.uniform(0.0, 500.0), "k": rng.uniform(0.0, 1e4),
               "Ce": rng.uniform(0.0, 1e-12), "Ci": rng.uniform(0.0, 1e-11),
               "dp_lam": rng.choice([0.0, 1e3, 1e4, 1e5]),
               "k_spring": rng.choice([0.0, 500.0, 2000.0]),
               "F_spring0": rng.uniform(-50.0, 50.0), "x_spring0": rng.uniform(0.0, 0.05),
               "t_spring_on": rng.uniform(0.0, 0.2),
               "omega_v": rng.choice([0.0, 300.0, 2 * math.pi * 100]),
               "zeta_v": rng.uniform(0.1, 1.0), "xv_max": rng.choice([0.0, 1e-4, 4e-3]),
               "h_max": rng.choice([1e-4, 2.5e-4, 5e-4, 9e-4]), "p0": rng.choice([0.0, 1e5]),
               "x_noise": rng.choice([0.0, 1e-5]), "p_noise": rng.choice([0.0, 1e3]),
               "x_res": rng.choice([0.0, 1e-6]), "p_res": rng.choice([0.0, 100.0]),
               "seed": rng.randint(0, 2**31 - 1),
               "C_vl": rng.choice([0.0, rng.uniform(0.0, 5e-12)])}
    changes["t_spring_off"] = changes["t_spring_on"] + rng.uniform(0.0, 0.3)
    changes["p1_0"] = max(base.p1_0, changes["p0"])
    changes["p2_0"] = max(base.p2_0, changes["p0"])
    return base.with_changes(**changes)


def test_core_equals_the_reference_on_random_states(ext) -> None:
    """Random parameter sets, states (inside and beyond the end stops, pressures beyond
    both rails, spool openings beyond the stroke), inputs, step sizes and times."""
    rng = random.Random(17)
    for _ in range(150):
        params = _random_parameters(rng)
        ref = Reference(params)
        c = ext.Plant(params.as_vector(), 0.0)
        for _ in range(4):
            t = rng.uniform(0.0, 0.5)
            y = [rng.uniform(params.x_min - 5e-3, params.x_max + 5e-3), rng.uniform(-2.0, 2.0),
                 rng.uniform(-1e5, 9e6), rng.uniform(-1e5, 9e6), rng.uniform(-2e-4, 2e-4),
                 rng.uniform(-5.0, 5.0)]
            state = [[t, *y, 0.0, 0.0], ref.sensors.get_state()]
            c.set_state(state)
            ref.plant.set_state(y, t)
            ref.sensors.set_state(state[1])
            h = rng.choice((1e-4, 5e-4, 1e-3, 2e-3, 3.7e-4))
            u, F_ext = rng.uniform(-12.0, 12.0), rng.uniform(-500.0, 500.0)
            try:
                expected = ref.advance(t, h, u, F_ext)
            except (NonFiniteError, StateRangeError) as err:
                with pytest.raises(ValueError) as c_err:
                    c.advance(t, h, u, F_ext)
                assert str(c_err.value) == str(err)
                continue
            assert_agree(c.advance(t, h, u, F_ext), expected)
            assert c.last_substeps == ref.plant.last_substeps
            assert c.get_state() == ref.get_state()


def test_errors_are_the_references(ext) -> None:
    """Non-finite inputs, step sizes and states: the same message, the state unchanged."""
    tiny = PlantParameters(h_max=5e-324)  # accepted, but no step fits 10000 substeps
    for params, args in ((PlantParameters(), (0.001, 1e-3, math.nan, 0.0)),
                         (PlantParameters(), (0.0, 1e-3, 0.0, -math.inf)),
                         (PlantParameters(), (0.0, 0.0, 1.0, 0.0)),
                         (PlantParameters(), (0.0, math.inf, 1.0, 0.0)),
                         (tiny, (0.0, 1e-3, 1.0, 0.0))):
        ref, c = Reference(params), ext.Plant(params.as_vector(), 0.0)
        with pytest.raises(ValueError) as py_err:
            ref.advance(*args)
        with pytest.raises(ValueError) as c_err:
            c.advance(*args)
        assert str(c_err.value) == str(py_err.value)
        assert c.get_state() == ref.get_state()
    c = ext.Plant(PlantParameters().as_vector(), 0.0)
    c.set_state([[0.0, 0.03, math.nan, 1e6, 1e6, 0.0, 0.0, 0.0, 0.0], c.get_state()[1]])
    with pytest.raises(ValueError, match="non-finite (x|v|p1|p2) = nan at t = 0.001 s"):
        c.advance(0.0, 1e-3, 1.0, 0.0)


def test_sensors_of_a_far_too_fine_resolution_are_refused_the_finest_agree(ext) -> None:
    """x / x_res overflows for a denormal resolution (an infinite x_meas): both checks refuse
    it with the same words; at the finest resolutions accepted C and the reference agree,
    finite."""
    from plant_fmu.parameters import ParameterError

    too_fine = PlantParameters(x_res=5e-324, p_res=5e-324)
    with pytest.raises(ParameterError, match="'x_res': must be >= 1e-12 if x_res > 0") as err:
        too_fine.validate()
    assert ext.check(too_fine.as_vector()) == str(err.value)
    params = PlantParameters(x_res=1e-12, p_res=1e-6)
    ref, c = Reference(params), ext.Plant(params.as_vector(), 0.0)
    assert_agree(c.advance(0.0, 1e-3, 1.0, 0.0), ref.advance(0.0, 1e-3, 1.0, 0.0))
    assert all(math.isfinite(y) for y in c.outputs())


def test_core_rejects_bad_arguments(ext) -> None:
    with pytest.raises(TypeError, match="tuple of"):
        ext.Plant((1.0, 2.0), 0.0)
    with pytest.raises(ValueError, match="parameter 'm': must be > 0, got -1.0"):
        ext.Plant(PlantParameters().as_vector()[:0] + (-1.0,)
                  + PlantParameters().as_vector()[1:], 0.0)
    plant = ext.Plant(PlantParameters().as_vector(), 0.0)
    with pytest.raises(RuntimeError, match="no exchange table"):
        plant.step(0.0, 1e-3)
    with pytest.raises(TypeError):
        plant.step(0.0)
    with pytest.raises(ValueError, match="random.Random state"):
        plant.set_state([[0.0] * 9, [2, [0] * 625, None, 0.0, 0.0, 0.0]])


def test_load_names_why_the_core_is_unavailable(tmp_path: Path) -> None:
    with pytest.raises(CoreUnavailableError, match="not found"):
        load(tmp_path / MODULE_FILE)
    junk = tmp_path / "junk" / MODULE_FILE
    junk.parent.mkdir()
    junk.write_bytes(b"not a shared library")
    with pytest.raises(CoreUnavailableError, match="cannot be loaded"):
        load(junk)


def test_module_names_its_sources(ext) -> None:
    spec = python_spec().extension
    assert ext.SOURCE_SHA256 == source_digest((), extension_sources(spec, table()))
    assert ext.PARAMETER_NAMES == tuple(v.name for v in table().model_parameters)
    assert (ext.N_INPUTS, ext.N_OUTPUTS) == (len(table().of("input")),
                                             len(table().of("output")))


# -- the FMU's rk4_core parameter -----------------------------------------------------------
@pytest.fixture(scope="module")
def unzipped(plant_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    return extract(str(plant_fmu_path), str(tmp_path_factory.mktemp("core_plant")))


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
from support.plant_instance import Plant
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
    (0, 1, 1, "runs the physics.py reference"),  # fmi2Warning, then the reference
    (2, "status 3", 3, "rk4_core = 2 (native), but the C core is unavailable"),
])
def test_fmu_without_the_c_core(plant_fmu_path: Path, tmp_path: Path, core: int,
                                     expected: object, status: int, text: str) -> None:
    """An EhssPlant whose C core is absent (as on a platform it was not built for): auto
    falls back to the physics.py reference with a warning; rk4_core = 2 fails with
    fmi2Error."""
    stripped = _without_the_c_core(plant_fmu_path, tmp_path / "EhssPlant.fmu")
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
from support.plant_instance import Plant
fmu = Path(sys.argv[1])
plant = Plant(fmu, extract(str(fmu)))
plant.start(0)
state = plant.fmu.deSerializeFMUstate(Path(sys.argv[2]).read_bytes())
plant.fmu.setFMUstate(state)
active = plant.fmu.getInteger([plant.vr["rk4_core_active"]])[0]
print(json.dumps([active, plant.run(200, 150), plant.messages]))
"""


def _without_the_c_core(fmu: Path, dest: Path) -> Path:
    """A copy of ``fmu`` without the C core (as on a platform it was not built for)."""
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
    with the physics.py reference (with a warning) and gives the very same continuation."""
    plant = Plant(plant_fmu_path, unzipped)
    assert plant.start(0) == 2
    plant.run(150)
    saved = tmp_path / "state.bin"
    saved.write_bytes(bytes(plant.fmu.serializeFMUstate(plant.fmu.getFMUstate())))
    expected = plant.run(200, 150)  # from the saved communication point 0.15 s
    plant.close()
    stripped = _without_the_c_core(plant_fmu_path, tmp_path / "EhssPlant.fmu")
    done = subprocess.run([sys.executable, "-c", RESTORE_PROBE, str(stripped), str(saved),
                           str(Path(__file__).parent)], capture_output=True, text=True,
                          timeout=120, cwd=Path(__file__).parents[1])
    assert done.returncode == 0, done.stderr
    active, continued, messages = json.loads(done.stdout.strip().splitlines()[-1])
    assert active == 1
    assert continued == expected
    assert any(s == 1 and "restored state ran the C core" in m for s, m in messages)
