"""The extension points, done: a plant parameter and a control law, each added in three
places (docs/plant.md "Adding a parameter", docs/controller.md "Adding a control law").

Each test copies the FMU half into a scratch package, makes exactly the documented edits
(the table, the equation or law module; the generated files are regenerated), and checks
that everything else follows: the parameter class, the validation, the registry, the
pythonfmu FMU's and the native FMU's variables, the C core against the reference.
"""

from __future__ import annotations

import importlib
import math
import shutil
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from controller_fmu.laws import LAW_CODES
from fmu_common.build import (
    Extension,
    NativeFmu,
    PythonFmu,
    build_native,
    build_pythonfmu,
    compile_extension,
)
from fmu_common.codegen import c_header, python_module
from fmu_common.docs_tables import enumeration_table
from fmu_common.variables import load_table
from orchestration.master.fmi import logging_callbacks, release

ROOT = Path(__file__).resolve().parents[1]

NEW_PARAMETER = '''
[[variable]]
name = "F_extra"
causality = "parameter"
unit = "N"
start = 0.0
check = [">= 0"]
native_vr = {vr}
description = "constant extra load, opposes extension"
'''


def _copy_package(source: str, name: str, tmp: Path) -> Path:
    """``source`` (a package of this repository) copied as package ``name`` under ``tmp``."""
    target = tmp / name
    shutil.copytree(ROOT / source, target, ignore=shutil.ignore_patterns("__pycache__"))
    return target


def _regenerate(package: Path, prefix: str) -> None:
    """What ``python -m <half>.build --generate`` writes into the package."""
    table = load_table(package / "variables.toml")
    (package / "_variables.py").write_text(python_module(table, "variables.toml"))
    (package / "c" / f"{prefix.lower()}_variables.h").write_text(
        c_header(table, prefix, "variables.toml"))


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1, (path, old)
    path.write_text(text.replace(old, new))


@pytest.fixture
def scratch(tmp_path: Path):
    sys.path.insert(0, str(tmp_path))
    yield tmp_path
    sys.path.remove(str(tmp_path))
    for name in list(sys.modules):
        if name.split(".")[0] in ("plantx", "controllerx"):
            del sys.modules[name]


def test_a_plant_parameter_is_a_row_an_equation_and_a_test(scratch: Path) -> None:
    plant = _copy_package("plant_fmu", "plantx", scratch)
    # 1. the table
    next_vr = 1 + max(v.native_vr for v in load_table(plant / "variables.toml").variables
                      if v.native_vr is not None)
    (plant / "variables.toml").write_text((plant / "variables.toml").read_text()
                                          + NEW_PARAMETER.format(vr=next_vr))
    # 2. the equation: physics.py and its C transcription
    _edit(plant / "physics.py", "    k_spring, x_spring0, F_spring0 = ",
          "    F_extra = p.F_extra\n    k_spring, x_spring0, F_spring0 = ")
    _edit(plant / "physics.py", "F = A1 * p1 - A2 * p2 - k * x - B * v - F_ext\n",
          "F = A1 * p1 - A2 * p2 - k * x - B * v - F_ext - F_extra\n")
    _edit(plant / "c" / "plant_core.c",
          "double F = P(A1) * p1 - P(A2) * p2 - P(k) * x - P(B) * v - F_ext;",
          "double F = P(A1) * p1 - P(A2) * p2 - P(k) * x - P(B) * v - F_ext - P(F_extra);")
    _regenerate(plant, "PLANT")
    table = load_table(plant / "variables.toml")
    parameters = importlib.import_module("plantx.parameters")
    physics = importlib.import_module("plantx.physics")
    core_module = importlib.import_module("plantx.core")

    # the parameter class, its rule and the reference equation
    p = parameters.PlantParameters(F_extra=100.0)
    assert parameters.PlantParameters().F_extra == 0.0
    with pytest.raises(parameters.ParameterError, match="'F_extra': must be >= 0, got -1.0"):
        parameters.PlantParameters(F_extra=-1.0).validate()
    with_extra = physics.HydraulicPlant(p)
    with_load = physics.HydraulicPlant(parameters.PlantParameters())
    for i in range(50):
        assert with_extra.advance(i * 1e-3, 1e-3, 0.5, 0.0) == \
            with_load.advance(i * 1e-3, 1e-3, 0.5, 100.0)
    # the C core from the edited sources equals the reference
    extension = Extension("_plant_core", (plant / "c" / "py_core.c", plant / "c" / "plant_core.c"),
                          (plant / "c" / "plant_core.h",), "plant_variables.h", "PLANT")
    core = core_module.load(compile_extension(extension, table, scratch / "ext"))
    c = core.Plant(p.as_vector(), 0.0)
    reference = physics.HydraulicPlant(p)
    for i in range(50):
        assert c.advance(i * 1e-3, 1e-3, 0.5, 0.0)[:10] == reference.advance(i * 1e-3, 1e-3,
                                                                             0.5, 0.0)
    assert core.check(parameters.PlantParameters(F_extra=-1.0).as_vector()) == \
        "parameter 'F_extra': must be >= 0, got -1.0"
    # both FMUs carry it, with the next value reference, and refuse a negative value
    native = build_native(NativeFmu(table, "PLANT", (plant / "c" / "model.c",
                                                     plant / "c" / "plant_core.c"),
                                    (plant / "c" / "plant_core.h",)), "native", scratch)
    python = build_pythonfmu(PythonFmu(
        slave_script=plant / "slave.py", slave_module="plantx_slave",
        core_package="ehss_plant_core", table=table, extension=extension,
        modules=tuple(plant / n for n in ("parameters.py", "physics.py", "sensors.py",
                                          "core.py"))), scratch / "py")
    python_vr = sum(1 for v in load_table(ROOT / "plant_fmu" / "variables.toml").variables
                    if not v.native_only)  # the pythonfmu FMU numbers its rows in order
    for fmu, vr in ((python, python_vr), (native, next_vr)):
        md = read_model_description(str(fmu))
        var = next(v for v in md.modelVariables if v.name == "F_extra")
        assert (var.valueReference, var.causality, var.unit, var.min) == (vr, "parameter",
                                                                         "N", "0.0")
    assert _refusal(native, scratch / "run", -1.0) == \
        "EhssPlantNative: parameter 'F_extra': must be >= 0, got -1.0"
    assert _refusal(native, scratch / "run", 100.0) is None


def _refusal(fmu: Path, work: Path, value: float) -> str | None:
    """The error the FMU logs at the end of initialisation with F_extra = value, or None."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages: list[str] = []
    callbacks, key = logging_callbacks(lambda _status, text: messages.append(text))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(work / str(value))),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    slave.instantiate(callbacks=callbacks, loggingOn=True)
    slave.setReal([vr["F_extra"]], [value])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    try:
        slave.exitInitializationMode()
        result = None
    except FMICallException:
        result = messages[-1]
    slave.freeInstance()
    release(key)
    return result


P_LAW = '''"""A proportional law on x_ref - x_meas: u = Kpp (x_ref - x_meas), saturated."""

from __future__ import annotations

from typing import Any

from .actuation import Actuator


class PLaw:
    STATE_NAMES = ("e", "u")

    def __init__(self, gain: float, actuator: Actuator) -> None:
        self.gain, self.actuator = gain, actuator
        self.s, self.phi_hat = 0.0, [0.0, 0.0, 0.0, 0.0]
        self.reset()

    def reset(self) -> None:
        self.e = self.u = 0.0

    def sample(self, x_meas, x1, x2, x3, x_ref, dx_ref, ddx_ref, dddx_ref) -> float:
        self.e = x_meas - x_ref
        self.u = self.actuator.apply(self.gain * (x_ref - x_meas))
        return self.u

    def get_state(self) -> list[float]:
        return [self.e, self.u]

    def set_state(self, state: list[float]) -> None:
        self.e, self.u = state


def build_p(config: Any, actuator: Actuator) -> PLaw:
    return PLaw(config.Kpp, actuator)
'''


def test_a_control_law_is_a_module_a_registry_entry_and_a_test(scratch: Path) -> None:
    controller = _copy_package("controller_fmu", "controllerx", scratch)
    # 1. the law's module
    (controller / "p_law.py").write_text(P_LAW)
    # 2. its registry entry (and parameter) in the table
    _edit(controller / "variables.toml", "description = \"PID on x_ref - x_meas with filtered "
          "derivative, anti-windup, feed-forward\" },\n",
          "description = \"PID on x_ref - x_meas with filtered derivative, anti-windup, "
          "feed-forward\" },\n  { name = \"p\", value = 4, title = \"P\", module = \"p_law\", "
          "factory = \"build_p\", description = \"P on x_ref - x_meas\" },\n")
    (controller / "variables.toml").write_text(
        (controller / "variables.toml").read_text() + '\n[[variable]]\nname = "Kpp"\n'
        'causality = "parameter"\nunit = "V/m"\nstart = 20.0\ncheck = [">= 0"]\n'
        'description = "gain of the law p"\n')
    _regenerate(controller, "CONTROLLER")
    table = load_table(controller / "variables.toml")
    laws = importlib.import_module("controllerx.laws")
    ctl_module = importlib.import_module("controllerx.controller")

    # 3. the behaviour: the FMU code, the law's numbers, the docs list
    assert laws.LAW_CODES == {**LAW_CODES, "p": 4}
    ctl = ctl_module.SampledController(ctl_module.ControllerConfig(algorithm=4, dac_bits=0))
    u, e, *_ = ctl.exchange(2e-3, (0.04, 0.0, 0.0, 0.0, 0.035, 0.0, 0.0, 0.0, 0.0))
    assert (u, e) == (20.0 * (0.04 - 0.035), 0.035 - 0.04)
    assert "| 4 | `p` | `p_law` | `build_p` |" in enumeration_table(
        table.enumerations["algorithm"], ("module", "factory"))
    fmu = build_pythonfmu(PythonFmu(
        slave_script=controller / "slave.py", slave_module="controllerx_slave",
        core_package="ehss_controller_core", table=table,
        modules=tuple(sorted(p for p in controller.glob("*.py")
                             if p.name not in ("__init__.py", "build.py", "slave.py",
                                               "param_check.py", "_variables.py")))),
        scratch / "fmu")
    variables = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    assert "4 = P on x_ref - x_meas" in variables["algorithm"].description
    assert variables["Kpp"].valueReference == table["Kpp"].vr == len(table.variables) - 1
    assert math.isclose(float(variables["Kpp"].start), 20.0)
