"""The native plant's FMI 3.0 Model Exchange interface (EhssPlantNative3.fmu, beside its FMI
3.0 Co-Simulation): the same C core and table as the FMI 2.0 Model Exchange of
EhssPlantNative.fmu, so an ME host gets the FMI 2.0 ME result bit for bit.

* fmpy's ME simulation (CVode, rtol 1e-10) of both, driven by the u(t) of a recorded
  closed-loop run (``paper_no_load``, native pair, its first 4 s; each 1 ms step of u an
  input event), and
  by a command that drives the piston into its end stop (a state event located by the
  event indicators): equal bit for bit, event times included.
* The FMI 3.0 Model Exchange state machine (section 3.2: Event Mode, Continuous-Time Mode):
  the legal sequence of an ME host runs, every illegal call returns fmi3Error with the
  reason logged naming the instance, and the instance is in the error state after it.
* FMI 3.0 declares event indicators as variables: fmi3GetFloat64 of their value
  references gives fmi3GetEventIndicators' values (a Co-Simulation instance serves them at
  the last step's state, for a host that records every variable), and they cannot be set.
* The Co-Simulation twin's locals (the state derivatives of the ME interface) read after a
  step equal the FMI 2.0 plant's.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3IntermediateUpdateCallback, fmi3ValueReference

from fmu_common.fmi3 import TIME_VALUE_REFERENCE, event_indicator_vr
from orchestration.api import simulate
from orchestration.master.fmi import fmi3_logging_callback, logging_callbacks, release
from orchestration.resources import scenario_file
from plant_fmu.build import table as plant_table
from support.me_plant import held_signal
from support.model_exchange_refusal import instantiate_model_exchange

H = 1e-3  # s, the scenario's step (the controller's sample time)
SPAN = 4.0  # s of the recorded paper command integrated (the first step and its settling)
FMI3_ERROR = 3


def _me_run(fmu: Path, signal: np.ndarray, stop: float, **options: object) -> np.ndarray:
    return simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", stop_time=stop,
                        relative_tolerance=1e-10, input=signal, output=["x", "v", "p1", "p2"],
                        output_interval=H, **options)


def _assert_bitwise(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype.names == b.dtype.names and len(a) == len(b)
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name]), name


@pytest.mark.integration
def test_fmi3_model_exchange_equals_fmi2_on_the_recorded_paper_command(
        native_plant_fmu_path: Path, native_controller_fmu_path: Path,
        native_plant3_fmu_path: Path) -> None:
    run = simulate(scenario_file("paper_no_load.toml"),
                   overrides={"fmus.plant": str(native_plant_fmu_path),
                              "fmus.controller": str(native_controller_fmu_path)})
    assert run.status == "passed", run.message
    rows = int(round(SPAN / H)) + 1
    times = run.frame["time"].to_numpy()[:rows]
    u_held = run.frame["controller.u"].to_numpy()[1:rows]  # what a row records holds before it
    signal = held_signal(times, u_held)
    fmi2 = _me_run(native_plant_fmu_path, signal, float(times[-1]))
    fmi3 = _me_run(native_plant3_fmu_path, signal, float(times[-1]))
    _assert_bitwise(fmi2, fmi3)
    assert np.ptp(fmi3["x"]) > 0.05  # the paper's tracking, not a resting piston


def test_fmi3_model_exchange_locates_the_end_stop_as_fmi2_does(
        native_plant_fmu_path: Path, native_plant3_fmu_path: Path) -> None:
    times = np.arange(0, 301) * H
    signal = held_signal(times, np.full(300, 8.0))  # full opening: into the extended stop
    fmi2 = _me_run(native_plant_fmu_path, signal, 0.3, record_events=True)
    fmi3 = _me_run(native_plant3_fmu_path, signal, 0.3, record_events=True)
    _assert_bitwise(fmi2, fmi3)
    x_max = 0.1
    at = np.argmin(np.abs(fmi3["x"] - x_max))
    assert fmi3["x"].max() > x_max and abs(fmi3["x"][at] - x_max) < 1e-9


def _cs3(fmu_path: Path, work: Path, name: str, sink: Callable[[int, str], None]
         ) -> tuple[FMU3Slave, int]:
    """An FMI 3.0 Co-Simulation instance of ``fmu_path`` logging to ``sink``, and its key
    (release it after fmi3FreeInstance)."""
    md = read_model_description(str(fmu_path))
    callback, key = fmi3_logging_callback(sink)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path), str(work)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    resources = str(Path(fmu.unzipDirectory) / "resources") + "/"
    fmu.component = fmu.fmi3InstantiateCoSimulation(
        name.encode(), md.guid.encode(), resources.encode(), False, True, False, False,
        (fmi3ValueReference * 0)(), 0, ctypes.c_void_p(key), callback,
        fmi3IntermediateUpdateCallback())
    assert fmu.component
    return fmu, key


class MePlant3:
    """One fresh FMI 3.0 ME instance of the plant; ``log`` collects its messages."""

    def __init__(self, fmu: Path, work: Path) -> None:
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.nx = self.md.numberOfContinuousStates
        self.nz = self.md.numberOfEventIndicators
        self.log: list[str] = []
        self.callback, self.key = fmi3_logging_callback(lambda _s, text: self.log.append(text))
        self.fmu = FMU3Model(guid=self.md.guid, unzipDirectory=extract(str(fmu), str(work)),
                             modelIdentifier=self.md.modelExchange.modelIdentifier,
                             instanceName="me3")
        resources = str(Path(self.fmu.unzipDirectory) / "resources") + "/"
        self.fmu.component = self.fmu.fmi3InstantiateModelExchange(
            b"me3", self.md.guid.encode(), resources.encode(), False, True,
            ctypes.c_void_p(self.key), self.callback)
        assert self.fmu.component

    def to_continuous_time(self) -> None:
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        self.fmu.updateDiscreteStates()
        self.fmu.enterContinuousTimeMode()

    def vector(self, n: int) -> ctypes.Array:
        return (ctypes.c_double * n)()

    def raw(self, function: str, *args: object) -> None:
        """A call fmpy's ME class does not wrap, through the library: FMICallException
        (with the status) above fmi3OK."""
        status = getattr(self.fmu.dll, function)(self.fmu.component, *args)
        if status > 0:
            raise FMICallException(function, status)

    def close(self) -> None:
        self.fmu.fmi3FreeInstance(self.fmu.component)
        release(self.key)


@pytest.fixture
def me3(native_plant3_fmu_path: Path, tmp_path: Path):
    plant = MePlant3(native_plant3_fmu_path, tmp_path)
    yield plant
    plant.close()


def test_a_model_exchange_host_sequence_runs(me3: MePlant3) -> None:
    fmu = me3.fmu
    x0 = me3.vector(me3.nx)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.getContinuousStates(x0, me3.nx)  # in initialisation mode: the start of the model
    fmu.exitInitializationMode()
    discrete = fmu.updateDiscreteStates()
    assert discrete[0] is False or discrete[0] == 0  # discreteStatesNeedUpdate
    fmu.enterContinuousTimeMode()
    fmu.setTime(1e-3)
    fmu.setFloat64([me3.vr["u"]], [1.0])
    x = me3.vector(me3.nx)
    fmu.getContinuousStates(x, me3.nx)
    assert list(x) == list(x0)
    dx = me3.vector(me3.nx)
    fmu.getContinuousStateDerivatives(dx, me3.nx)
    assert dx[0] == 0.0 and dx[1] != 0.0  # at rest, the opened valve accelerates the piston
    fmu.setContinuousStates(x, me3.nx)
    z = me3.vector(me3.nz)
    fmu.getEventIndicators(z, me3.nz)
    assert fmu.completedIntegratorStep() == (False, False)
    fmu.enterEventMode()
    fmu.terminate()
    assert not me3.log


def test_event_indicators_are_float64_variables(me3: MePlant3) -> None:
    names = [e.name for e in plant_table().event_indicators]
    assert [e.variable.name for e in me3.md.eventIndicators] == names
    assert [e.variable.valueReference for e in me3.md.eventIndicators] == [
        event_indicator_vr(i) for i in range(len(names))]
    me3.to_continuous_time()
    me3.fmu.setFloat64([me3.vr["u"]], [0.3])
    z = me3.vector(me3.nz)
    me3.fmu.getEventIndicators(z, me3.nz)
    read = me3.fmu.getFloat64([event_indicator_vr(i) for i in range(me3.nz)])
    assert read == list(z) and any(value != 0.0 for value in read)
    with pytest.raises(FMICallException):
        me3.fmu.setFloat64([event_indicator_vr(0)], [1.0])
    assert "an event indicator cannot be set" in me3.log[-1]


#: Illegal calls of an ME instance: (what is done first, the call, the reason logged).
def _in_event_mode(me3: MePlant3) -> None:
    me3.fmu.enterInitializationMode(startTime=0.0)
    me3.fmu.exitInitializationMode()


ILLEGAL: dict[str, tuple[Callable[[MePlant3], None], Callable[[MePlant3], None], str]] = {
    "set_states_in_event_mode": (
        _in_event_mode, lambda p: p.fmu.setContinuousStates(p.vector(p.nx), p.nx),
        "fmi3SetContinuousStates: illegal call sequence in state EventMode"),
    "completed_step_in_event_mode": (
        _in_event_mode, lambda p: p.fmu.completedIntegratorStep(),
        "fmi3CompletedIntegratorStep: illegal call sequence in state EventMode"),
    "continuous_time_twice": (
        MePlant3.to_continuous_time, lambda p: p.fmu.enterContinuousTimeMode(),
        "fmi3EnterContinuousTimeMode: illegal call sequence in state ContinuousTimeMode"),
    "update_discrete_states_in_continuous_time": (
        MePlant3.to_continuous_time, lambda p: p.fmu.updateDiscreteStates(),
        "fmi3UpdateDiscreteStates: illegal call sequence in state ContinuousTimeMode"),
    "set_time_before_initialisation": (
        lambda p: None, lambda p: p.fmu.setTime(0.0),
        "fmi3SetTime: illegal call sequence in state Instantiated"),
    "do_step_of_an_me_instance": (
        MePlant3.to_continuous_time,
        lambda p: p.raw("fmi3DoStep", 0.0, H, False, *(ctypes.byref(ctypes.c_bool())
                                                       for _ in range(3)),
                        ctypes.byref(ctypes.c_double())),
        "fmi3DoStep: illegal call sequence in state ContinuousTimeMode"),
    "enter_event_mode_from_event_mode": (
        _in_event_mode, lambda p: p.fmu.enterEventMode(),
        "fmi3EnterEventMode: illegal call sequence in state EventMode"),
    "wrong_number_of_states": (
        MePlant3.to_continuous_time,
        lambda p: p.fmu.getContinuousStateDerivatives(p.vector(p.nx + 1), p.nx + 1),
        "derivatives has 7 elements, the model has 6"),
    "wrong_number_of_event_indicators": (
        MePlant3.to_continuous_time, lambda p: p.fmu.getEventIndicators(p.vector(2), 2),
        "eventIndicators has 2 elements, the model has 10"),
    "fixed_parameter_in_continuous_time": (
        MePlant3.to_continuous_time, lambda p: p.fmu.setFloat64([p.vr["m"]], [5.0]),
        "cannot be set in state ContinuousTimeMode"),
    "non_finite_time": (
        MePlant3.to_continuous_time, lambda p: p.fmu.setTime(float("nan")),
        "fmi3SetTime: time must be finite"),
}


@pytest.mark.parametrize("case", sorted(ILLEGAL))
def test_an_illegal_model_exchange_call_is_refused_with_its_reason(me3: MePlant3,
                                                                   case: str) -> None:
    before, call, reason = ILLEGAL[case]
    before(me3)
    assert not me3.log
    with pytest.raises(FMICallException) as refused:
        call(me3)
    assert refused.value.status == FMI3_ERROR
    assert any(reason in line and "'me3'" in line for line in me3.log), me3.log
    with pytest.raises(FMICallException):  # the error state: only getters and reset remain
        me3.fmu.enterContinuousTimeMode()
    me3.fmu.reset()
    me3.to_continuous_time()


def test_a_co_simulation_instance_refuses_model_exchange_calls_and_serves_indicators(
        native_plant3_fmu_path: Path, tmp_path: Path) -> None:
    log: list[str] = []
    fmu, key = _cs3(native_plant3_fmu_path, tmp_path, "cs3", lambda _s, text: log.append(text))
    try:
        fmu.enterInitializationMode(startTime=0.0)
        x = (ctypes.c_double * 6)()
        assert fmu.dll.fmi3GetContinuousStates(fmu.component, x, ctypes.c_size_t(6)) == \
            FMI3_ERROR
        assert "the instance is a Co-Simulation instance" in log[-1]
        fmu.reset()
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        md = read_model_description(str(native_plant3_fmu_path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        start = {v.name: v.start for v in md.modelVariables}
        fmu.setFloat64([vr["u"]], [2.0])
        for k in range(50):  # a host that records every variable reads them after a step
            fmu.doStep(k * 1e-3, 1e-3)
        x, stop_extended, stop_retracted, command_high = fmu.getFloat64(
            [vr["x"], *(event_indicator_vr(i) for i in range(3))])
        assert stop_extended == x - float(start["x_max"])  # at the step's state
        assert stop_retracted == x - float(start["x_min"]) and x > float(start["x0"])
        assert command_high == 2.0 - float(start["u_max"])
    finally:
        fmu.fmi3FreeInstance(fmu.component)
        release(key)


@pytest.mark.parametrize("fmu", ["native_controller_fmu_path", "native_controller3_fmu_path"])
def test_a_co_simulation_only_fmu_refuses_model_exchange(fmu: str, request: pytest.FixtureRequest,
                                                         tmp_path: Path) -> None:
    """The native controller (FMI 2.0) and its FMI 3.0 twin declare no Model Exchange: an
    instance for it is refused with a logged reason (NULL, no instance)."""
    instantiated, log, md = instantiate_model_exchange(request.getfixturevalue(fmu), tmp_path)
    assert md.modelExchange is None
    assert not instantiated
    assert any("only Co-Simulation is supported" in m for m in log), log


def test_the_co_simulation_twin_serves_its_locals_after_a_step(
        native_plant_fmu_path: Path, native_plant3_fmu_path: Path, tmp_path: Path) -> None:
    locals_ = [v.name for v in read_model_description(str(native_plant3_fmu_path))
               .modelVariables if v.causality == "local" and v.valueReference
               < TIME_VALUE_REFERENCE - 64]
    assert {"dp1", "dp2", "spool_a"} <= set(locals_)
    md2 = read_model_description(str(native_plant_fmu_path))
    vr2 = {v.name: v.valueReference for v in md2.modelVariables}
    callbacks, key2 = logging_callbacks(lambda _s, _t: None)
    cs2 = FMU2Slave(guid=md2.guid, modelIdentifier=md2.coSimulation.modelIdentifier,
                    unzipDirectory=extract(str(native_plant_fmu_path), str(tmp_path / "2")),
                    instanceName="cs2")
    cs2.instantiate(callbacks=callbacks)
    cs2.setupExperiment(startTime=0.0)
    cs2.enterInitializationMode()
    cs2.exitInitializationMode()
    cs3, key3 = _cs3(native_plant3_fmu_path, tmp_path / "3", "cs3", lambda _s, _t: None)
    cs3.enterInitializationMode(startTime=0.0)
    cs3.exitInitializationMode()
    try:
        for k in range(20):
            cs2.setReal([vr2["u"]], [0.5])
            cs3.setFloat64([vr2["u"]], [0.5])
            cs2.doStep(k * H, H)
            cs3.doStep(k * H, H)
        vrs = [vr2[name] for name in locals_]
        got2, got3 = cs2.getReal(vrs), cs3.getFloat64(vrs)
        assert got3 == got2 and any(value != 0.0 for value in got3)
    finally:
        cs2.terminate()
        cs2.freeInstance()
        release(key2)
        cs3.fmi3FreeInstance(cs3.component)
        release(key3)
