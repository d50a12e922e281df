"""EhssController.fmu: validation, units, state save/restore, reset, instances, step size."""

from __future__ import annotations

import gc
import math
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from controller_fmu.controller import ControllerConfig
from support.controller_instance import (
    CONTRACT_INPUTS,
    CONTRACT_OUTPUTS,
    OUTS,
    Instance,
    drive,
    unzipped,
)


@pytest.fixture(scope="module")
def fmu(controller_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory):
    """(model description, unzipped directory)."""
    return unzipped(controller_fmu_path, tmp_path_factory.mktemp("ctl_unz"))


def test_fmpy_validate(controller_fmu_path: Path) -> None:
    assert validate_fmu(str(controller_fmu_path)) == []


def test_fmutool_check(controller_fmu_path: Path) -> None:
    exe = shutil.which("fmutool", path=str(Path(sys.executable).parent))
    assert exe is not None, "fmutool (fmu-manipulation-toolbox) is a test dependency"
    out = subprocess.run([exe, "-input", str(controller_fmu_path), "-check"],
                         capture_output=True, text=True, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "compliant with FMI-2.0" in text
    assert "No semantic error" in text


def test_contract_variables_units_and_descriptions(fmu) -> None:
    md, _ = fmu
    by_name = {v.name: v for v in md.modelVariables}
    units = {u.name for u in md.unitDefinitions}
    for table, causality in ((CONTRACT_INPUTS, "input"), (CONTRACT_OUTPUTS, "output")):
        for name, unit in table.items():
            v = by_name[name]
            assert v.causality == causality and v.unit == unit and unit in units
            assert v.description
    for name in ControllerConfig.names():
        v = by_name[name]
        assert v.causality == "parameter" and v.description
        assert v.type == "Integer" or v.unit in units
    assert md.coSimulation.canGetAndSetFMUstate


def test_fmu_is_self_contained(controller_fmu_path: Path) -> None:
    names = zipfile.ZipFile(controller_fmu_path).namelist()
    assert "resources/ehss_controller_slave.py" in names
    assert "resources/ehss_controller_core/sliding_mode.py" in names
    assert not any("controller_fmu" in n for n in names)
    with zipfile.ZipFile(controller_fmu_path) as z:
        for name in names:
            if name.endswith(".py") and "ehss_controller" in name:
                text = z.read(name).decode()
                assert not re.search(r"^\s*(from|import)\s+(controller_fmu|plant_fmu|"
                                     r"orchestration)\b", text, re.M), name


@pytest.mark.parametrize("params", [
    dict(algorithm=1, estimator=0),
    dict(algorithm=1, estimator=2),
    dict(algorithm=2, estimator=1),
    dict(algorithm=3, estimator=1),
])
def test_state_restore_continues_bit_for_bit(fmu, params) -> None:
    inst = Instance(fmu, **params)
    drive(inst, 0, 300)
    state = inst.slave.getFMUstate()
    first = drive(inst, 300, 400)
    drive(inst, 400, 450)                 # move on, then go back
    inst.slave.setFMUstate(state)
    again = drive(inst, 300, 400)
    inst.slave.freeFMUstate(state)
    inst.close()
    assert first == again                 # exact equality, every output, every step
    phi2 = [r[OUTS.index("phi2_hat")] for r in first]
    if params["algorithm"] == 1:          # ASMC: the estimates did move
        assert phi2[-1] != ControllerConfig().phi2_0
    else:
        assert set(phi2) == {ControllerConfig().phi2_0}


def test_serialized_state_restores_too(fmu) -> None:
    inst = Instance(fmu)
    drive(inst, 0, 200)
    blob = inst.slave.serializeFMUstate(inst.slave.getFMUstate())
    first = drive(inst, 200, 260)
    inst.slave.setFMUstate(inst.slave.deSerializeFMUstate(blob))
    assert drive(inst, 200, 260) == first
    inst.close()


def test_reset_returns_to_the_initial_behaviour(fmu) -> None:
    inst = Instance(fmu)
    first = drive(inst, 0, 100)
    inst.slave.reset()
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    inst.slave.exitInitializationMode()
    assert drive(inst, 0, 100) == first
    inst.close()


def test_instances_are_independent(fmu) -> None:
    a = Instance(fmu, name="a")
    b = Instance(fmu, name="b", algorithm=3)
    ref = Instance(fmu, name="ref")
    ra = []
    for k in range(100):
        ra.extend(drive(a, k, k + 1))
        drive(b, k, k + 1)                # interleaved, different law
    rr = drive(ref, 0, 100)
    assert ra == rr
    assert drive(b, 100, 101)[0] != drive(a, 100, 101)[0]
    for inst in (a, b, ref):
        inst.close()


def test_multiple_of_ts_runs_that_many_samples(fmu) -> None:
    one = Instance(fmu, name="one")
    five = Instance(fmu, name="five")
    for inst in (one, five):
        inst.set(x_ref=0.036, dx_ref=0.03, x_meas=0.035, v_meas=0.01)
    for k in range(5):
        one.slave.doStep(k * 1e-3, 1e-3)
    five.slave.doStep(0.0, 5e-3)
    assert one.get(*OUTS) == five.get(*OUTS)
    one.close()
    five.close()


FMI2_ERROR = 3


def expect_fmi2_error(call, *args, **kwargs) -> None:
    """``call(*args, **kwargs)`` must fail with fmi2Error (3), not fmi2Discard (2) or
    fmi2Fatal (4)."""
    with pytest.raises(FMICallException) as exc:
        call(*args, **kwargs)
    assert exc.value.status == FMI2_ERROR


def assert_usable_after_reset(inst: Instance, fmu, **params: float) -> None:
    """After fmi2Reset the instance runs exactly like a fresh one with ``params``."""
    inst.slave.reset()
    inst.initialise(**params)
    assert inst.error_code() == 0
    ref = Instance(fmu, name="fresh", **params)
    assert drive(inst, 0, 50) == drive(ref, 0, 50)
    ref.close()


def test_linux_binary_is_the_status_shim(fmu, controller_fmu_path: Path) -> None:
    md, _ = fmu
    names = zipfile.ZipFile(controller_fmu_path).namelist()
    assert "binaries/linux64/EhssController.so" in names
    assert "binaries/linux64/EhssController_pythonfmu.so" in names
    var = next(v for v in md.modelVariables if v.name == "controller_error")
    assert var.type == "Integer" and var.causality == "local" and var.description


def test_bad_step_size_gives_fmi2error_with_a_message(fmu) -> None:
    inst = Instance(fmu)
    drive(inst, 0, 10)
    before = inst.get(*OUTS)
    expect_fmi2_error(inst.slave.doStep, 0.01, 1.5e-3)
    assert any("communication step 0.0015 s is not a whole multiple of the controller "
               "sample time Ts = 0.001 s" in m for m in inst.errors()), inst.messages
    assert inst.error_code() == 3
    assert inst.get(*OUTS) == before           # nothing was computed
    expect_fmi2_error(inst.slave.doStep, 0.01, 1e-3)   # refused until reset
    assert inst.errors()[-1].endswith("fmi2DoStep: illegal call sequence in state Error")
    assert inst.get(*OUTS) == before
    assert_usable_after_reset(inst, fmu)
    inst.close()


@pytest.mark.parametrize(("name", "value"), [("x_meas", math.inf), ("x_ref", math.nan),
                                             ("p2_meas", -math.inf), ("dddx_ref", math.nan)])
def test_non_finite_input_gives_fmi2error(fmu, name: str, value: float) -> None:
    inst = Instance(fmu)
    drive(inst, 0, 5)
    before = inst.get(*OUTS)
    inst.set(**{name: value})
    expect_fmi2_error(inst.slave.doStep, 0.005, 1e-3)
    assert any(f"input {name} is not finite" in m for m in inst.errors()), inst.messages
    assert inst.error_code() == 2
    assert inst.get(*OUTS) == before
    assert_usable_after_reset(inst, fmu)
    inst.close()


@pytest.mark.parametrize(("params", "named"), [
    (dict(algorithm=7), "algorithm"), (dict(u_max=0.0), "u_max"), (dict(c1=math.nan), "c1"),
    (dict(Ts=math.inf), "Ts"), (dict(sigma=-1.0), "sigma"), (dict(phi2_0=5.0), "phi2_0"),
    (dict(estimator=1, est_x_res=0.0), "est_x_res"), (dict(algorithm=3, Tf=-1e-3), "Tf"),
    (dict(dac_bits=40), "dac_bits"),
])
def test_bad_parameter_gives_fmi2error_and_reset_recovers(fmu, params, named: str) -> None:
    inst = Instance(fmu, name="bad", initialise=False)
    with pytest.raises(FMICallException) as exc:
        inst.initialise(**params)
    assert exc.value.status == FMI2_ERROR        # not fmi2Fatal: the instance survives
    message = inst.errors()[-1]
    assert message.startswith(f"EhssController: parameter '{named}': "), message
    assert inst.error_code() == 1
    expect_fmi2_error(inst.slave.doStep, 0.0, 1e-3)
    assert "fmi2DoStep: illegal call sequence in state Error" in inst.errors()[-1]
    assert_usable_after_reset(inst, fmu)         # parameters back to their defaults
    inst.close()


def test_instance_can_be_freed_right_after_an_error(fmu) -> None:
    bad_param = Instance(fmu, name="p", initialise=False)
    expect_fmi2_error(bad_param.initialise, algorithm=0)
    bad_param.slave.freeInstance()               # no terminate, no reset
    bad_step = Instance(fmu, name="s")
    expect_fmi2_error(bad_step.slave.doStep, 0.0, 0.5e-3)
    bad_step.slave.freeInstance()                # no terminate: not allowed after an error
    gc.collect()                                 # pythonfmu crashed here after fmi2Fatal
    after = Instance(fmu, name="after")
    ref = Instance(fmu, name="ref")
    assert drive(after, 0, 50) == drive(ref, 0, 50)
    after.close()
    ref.close()


def test_a_state_with_other_parameters_rebuilds_the_stepping_controller(fmu) -> None:
    """setFMUstate with different parameters: the rebuilt controller is the one doStep
    then runs (its hot path is rebound), bit for bit as the instance the state came from."""
    pid = Instance(fmu, name="pid", algorithm=3, estimator=1)
    asmc = Instance(fmu, name="asmc")
    drive(pid, 0, 100)
    drive(asmc, 0, 50)
    blob = pid.slave.serializeFMUstate(pid.slave.getFMUstate())
    expected = drive(pid, 100, 200)
    asmc.slave.setFMUstate(asmc.slave.deSerializeFMUstate(blob))
    assert asmc.slave.getInteger([asmc.vr["algorithm"]]) == [3]
    assert drive(asmc, 100, 200) == expected
    pid.close()
    asmc.close()


def test_restoring_a_state_from_before_the_error_continues(fmu) -> None:
    inst = Instance(fmu, name="restore")
    ref = Instance(fmu, name="ref")
    drive(inst, 0, 100)
    drive(ref, 0, 100)
    state = inst.slave.getFMUstate()
    inst.set(v_meas=math.nan)
    expect_fmi2_error(inst.slave.doStep, 0.1, 1e-3)
    inst.slave.setFMUstate(state)
    inst.slave.freeFMUstate(state)
    assert inst.error_code() == 0
    assert drive(inst, 100, 150) == drive(ref, 100, 150)
    inst.close()
    ref.close()


@pytest.mark.parametrize("params", [dict(algorithm=1, estimator=2), dict(algorithm=3,
                                                                          estimator=1)])
def test_fmu_equals_the_plain_controller(fmu, params) -> None:
    """Every input wired to the right place: the FMU and SampledController agree exactly."""
    from controller_fmu.controller import SampledController

    inst = Instance(fmu, **params)
    rows = drive(inst, 0, 200)
    inst.close()
    core = SampledController(ControllerConfig(**params))
    w = math.pi / 2
    for k, row in enumerate(rows):
        t = k * 1e-3
        core.x_ref = 0.035 + 0.025 * math.sin(w * t)
        core.dx_ref = 0.025 * w * math.cos(w * t)
        core.ddx_ref = -0.025 * w * w * math.sin(w * t)
        core.dddx_ref = -0.025 * w ** 3 * math.cos(w * t)
        core.x_meas = 1e-5 * math.floor((0.035 + 0.02 * math.sin(w * t)) / 1e-5 + 0.5)
        core.v_meas = 0.02 * w * math.cos(w * t)
        core.a_meas = -0.02 * w * w * math.sin(w * t)
        core.p1_meas = 1e6 + 1e5 * math.sin(t)
        core.p2_meas = 1.5e6
        core.do_step(1e-3)
        expected = {"u": core.u, "e": core.e, "s": core.s, "v_est": core.v_est,
                    "a_est": core.a_est, "phi1_hat": core.phi_hat[0],
                    "phi2_hat": core.phi_hat[1], "phi3_hat": core.phi_hat[2],
                    "phi4_hat": core.phi_hat[3]}
        assert row == [expected[n] for n in OUTS]
