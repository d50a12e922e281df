"""The native C controller FMU EhssControllerNative: the same interface as EhssController,
the same numbers step by step on the paper runs (every law with every estimator, against
the pythonfmu controller running its plain Python reference), the same refusals and
messages, FMU state and reset."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from controller_fmu.build import table
from controller_fmu.config import ControllerConfig
from orchestration.api import simulate
from orchestration.resources import scenario_file
from support.controller_instance import OUTS, Instance, drive, unzipped

FMI2_ERROR = 3


@pytest.fixture(scope="module")
def native(native_controller_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory):
    """(model description, unzipped directory) of the native controller."""
    return unzipped(native_controller_fmu_path, tmp_path_factory.mktemp("nat"))


@pytest.fixture(scope="module")
def python(controller_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory):
    """(model description, unzipped directory) of the pythonfmu controller."""
    return unzipped(controller_fmu_path, tmp_path_factory.mktemp("py"))


def test_fmpy_validate(native_controller_fmu_path: Path) -> None:
    assert validate_fmu(str(native_controller_fmu_path)) == []


def test_the_interface_is_the_pythonfmu_controllers(native, python) -> None:
    """Every variable of the native variant is the pythonfmu FMU's: name, causality,
    type, unit, start (of the inputs and parameters); only the settings and the error local
    are missing."""
    md, _ = native
    py_md, _ = python
    ours = {v.name: v for v in md.modelVariables}
    theirs = {v.name: v for v in py_md.modelVariables}
    assert set(theirs) - set(ours) == {"controller_error", "controller_core",
                                       "controller_core_active"}
    for name, var in ours.items():
        other = theirs[name]
        assert (var.causality, var.type, var.unit) == (other.causality, other.type,
                                                       other.unit), name
        if var.causality != "output":
            assert var.start == other.start, name
    assert md.coSimulation.modelIdentifier == "EhssControllerNative"
    assert md.coSimulation.canGetAndSetFMUstate
    assert [v.valueReference for v in md.modelVariables] == list(range(len(ours)))


def run_pair(controller: Path, plant: Path, scenario: str, law: str, estimator: int,
             core: int | None) -> np.ndarray:
    """The record of one run as an array (every recorded column, every row)."""
    overrides = {"controller.algorithm": law, "controller.parameters.estimator": estimator,
                 "fmus.controller": str(controller), "fmus.plant": str(plant)}
    if core is not None:
        overrides["controller.parameters.controller_core"] = core
    if estimator:
        overrides["stop_time"] = 4.0
    result = simulate(scenario_file(scenario), overrides=overrides)
    assert result.status in ("passed", "completed", "rejected"), result.message
    return result.frame.to_numpy()


@pytest.mark.parametrize("estimator", [0, 1, 2])
@pytest.mark.parametrize("law", ["asmc", "smc", "pid"])
@pytest.mark.parametrize("scenario", ["paper_no_load.toml", "paper_spring.toml"])
def test_native_equals_the_python_reference_on_the_paper_runs(
        native_controller_fmu_path: Path, controller_fmu_path: Path,
        native_plant_fmu_path: Path, scenario: str, law: str, estimator: int) -> None:
    """Every recorded signal at every step (16 s for the paper's estimator 0, 4 s for the
    others): the native controller and the pythonfmu controller with
    ``controller_core = 1`` (controller.py and the law modules) give the same bits; the
    bound of the issue is 1e-12."""
    native = run_pair(native_controller_fmu_path, native_plant_fmu_path, scenario, law,
                      estimator, None)
    reference = run_pair(controller_fmu_path, native_plant_fmu_path, scenario, law,
                         estimator, 1)
    assert native.shape == reference.shape
    assert np.max(np.abs(native - reference)) <= 1e-12
    assert np.array_equal(native, reference)


def test_the_pythonfmu_controllers_c_core_gives_the_same_run(
        controller_fmu_path: Path, native_plant_fmu_path: Path) -> None:
    """``controller_core`` 0 (auto: the C core here) and 1 (Python) agree bit for bit."""
    c = run_pair(controller_fmu_path, native_plant_fmu_path, "paper_spring.toml", "asmc", 2,
                 0)
    py = run_pair(controller_fmu_path, native_plant_fmu_path, "paper_spring.toml", "asmc", 2,
                  1)
    assert np.array_equal(c, py)


@pytest.mark.parametrize("params", [dict(algorithm=1, estimator=0),
                                    dict(algorithm=2, estimator=2),
                                    dict(algorithm=3, estimator=1)])
def test_state_restore_and_reset_continue_bit_for_bit(native, params) -> None:
    inst = Instance(native, **params)
    drive(inst, 0, 300)
    state = inst.slave.getFMUstate()
    blob = inst.slave.serializeFMUstate(state)
    first = drive(inst, 300, 400)
    drive(inst, 400, 450)
    inst.slave.setFMUstate(state)
    assert drive(inst, 300, 400) == first
    inst.slave.setFMUstate(inst.slave.deSerializeFMUstate(blob))
    assert drive(inst, 300, 400) == first
    inst.slave.freeFMUstate(state)
    inst.slave.reset()
    inst.initialise(**params)
    fresh = Instance(native, name="fresh", **params)
    assert drive(inst, 0, 100) == drive(fresh, 0, 100)
    for i in (inst, fresh):
        i.close()


@pytest.mark.parametrize("params", [dict(algorithm=1, estimator=2),
                                    dict(algorithm=3, estimator=1)])
def test_native_and_pythonfmu_instances_agree_sample_by_sample(native, python, params
                                                               ) -> None:
    a = Instance(native, **params)
    b = Instance(python, name="py", controller_core=1, **params)
    assert drive(a, 0, 300) == drive(b, 0, 300)
    for inst in (a, b):
        inst.slave.doStep(0.3, 3e-3)  # three samples in one step
    assert a.get(*OUTS) == b.get(*OUTS)
    a.close()
    b.close()


def reason(inst: Instance) -> str:
    """The last fmi2Error message without the model identifier."""
    return inst.errors()[-1].split(": ", 1)[1]


@pytest.mark.parametrize(("call", "text"), [
    (lambda i: i.slave.doStep(0.01, 1.5e-3), "communication step 0.0015 s is not a whole "
     "multiple of the controller sample time Ts = 0.001 s (at t = 0.01 s)"),
    (lambda i: (i.set(x_meas=math.inf), i.slave.doStep(0.01, 1e-3)),
     "input x_meas is not finite: inf (at t = 0.01 s)"),
])
def test_refused_steps_say_what_the_pythonfmu_controller_says(native, python, call, text
                                                             ) -> None:
    for fmu, prefix in ((native, "EhssControllerNative"), (python, "EhssController")):
        inst = Instance(fmu, name="refuse")
        drive(inst, 0, 10)
        before = inst.get(*OUTS)
        with pytest.raises(FMICallException) as exc:
            call(inst)
        assert exc.value.status == FMI2_ERROR
        assert inst.errors()[-1] == f"{prefix}: {text}"
        assert inst.get(*OUTS) == before  # nothing was computed
        with pytest.raises(FMICallException):
            inst.slave.doStep(0.01, 1e-3)  # refused until fmi2Reset
        inst.slave.reset()
        inst.initialise()
        assert len(drive(inst, 0, 5)) == 5
        inst.close()


@pytest.mark.parametrize("params", [
    dict(algorithm=7), dict(u_max=0.0), dict(c1=math.nan), dict(sigma=-1.0),
    dict(phi2_0=5.0), dict(estimator=1, est_x_res=0.0), dict(algorithm=3, Tf=-1e-3),
    dict(dac_bits=40), dict(estimator=2, m_nom=0.0),
])
def test_refused_parameters_say_what_the_pythonfmu_controller_says(native, python, params
                                                                   ) -> None:
    messages = []
    for fmu in (native, python):
        inst = Instance(fmu, name="bad", initialise=False)
        with pytest.raises(FMICallException) as exc:
            inst.initialise(**params)
        assert exc.value.status == FMI2_ERROR
        messages.append(reason(inst))
        inst.slave.reset()
        inst.initialise()
        inst.close()
    assert messages[0] == messages[1]
    assert messages[0].startswith(f"parameter '{list(params)[-1]}': ")


def test_the_table_names_the_native_variant() -> None:
    t = table()
    assert t.variants["native"].model_identifier == "EhssControllerNative"
    assert t.contract("native") == t.contract()
    assert len(t.native_variables()) == len(ControllerConfig.names()) + 18
