"""The native plant's FMI 2.0 Model Exchange interface: an ME host integrating the plant
with its own solver gets the Co-Simulation plant's result on the same input.

The input is the valve command u(t) of a recorded closed-loop run of the paper scenario
(``paper_no_load``, native pair, 16 s), held over each 1 ms step as the master holds it.
fmpy's ME simulation (CVode, rtol 1e-10; each step of u an input event) is compared with

* the CS FMU driven by the same u(t): at ``h_max`` = 1e-4 s (its RK4 converged) within
  0.1 um, and at the default ``h_max`` (the recorded run itself) within the 1 um the plant's
  RK4 is held to (tests/test_plant_accuracy.py);
* scipy on plant_fmu/physics.py (``HydraulicPlant.derivatives``) at rtol 1e-10 over each
  hold interval: Radau over the first second, LSODA over all 16 s, within 0.1 um.

Also: an end stop is located as a state event, the spring's switching times are time
events, and what Model Exchange cannot do is refused with its reason.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from scipy.integrate import solve_ivp

from orchestration.api import simulate
from orchestration.master.fmi import logging_callbacks, release
from orchestration.resources import scenario_file
from plant_fmu.physics import HydraulicPlant
from support.me_plant import MePlant, held_signal

H = 1e-3  # s, the scenario's step (the controller's sample time)
ATOL = [1e-13, 1e-11, 1e-4, 1e-4, 1e-13, 1e-11]  # x, v, p1, p2, xv, vxv (scipy)
RADAU_TIME = 1.0  # s of the run integrated with Radau (about 30 ms per 1 ms interval)


def _cs_run(fmu: Path, work: Path, u_held: np.ndarray, **parameters: float) -> np.ndarray:
    """x at every communication point of the CS FMU stepped with u_held[k] over step k."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    callbacks, key = logging_callbacks(lambda _s, _t: None)
    cs = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(work)),
                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cs")
    cs.instantiate(callbacks=callbacks)
    cs.setupExperiment(startTime=0.0)
    for name, value in parameters.items():
        cs.setReal([vr[name]], [value])
    cs.enterInitializationMode()
    cs.exitInitializationMode()
    xs = [cs.getReal([vr["x"]])[0]]
    for k, u in enumerate(u_held):
        cs.setReal([vr["u"]], [float(u)])
        cs.doStep(k * H, H)
        xs.append(cs.getReal([vr["x"]])[0])
    cs.terminate()
    cs.freeInstance()
    release(key)
    return np.array(xs)


@pytest.fixture(scope="module")
def paper_run(native_plant_fmu_path: Path, native_controller_fmu_path: Path,
              tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """The recorded closed loop (times, x, the held command) and fmpy's ME run on it."""
    result = simulate(scenario_file("paper_no_load.toml"),
                      overrides={"fmus.plant": str(native_plant_fmu_path),
                                 "fmus.controller": str(native_controller_fmu_path)})
    assert result.status == "passed", result.message
    frame = result.frame
    times = frame["time"].to_numpy()
    u_held = frame["controller.u"].to_numpy()[1:]  # the command a row records holds over
    me = simulate_fmu(str(native_plant_fmu_path), fmi_type="ModelExchange",  # the step before
                      stop_time=float(times[-1]), relative_tolerance=1e-10,
                      input=held_signal(times, u_held), output=["x"], output_interval=H)
    rows = np.searchsorted(me["time"], times - 1e-9)
    assert np.max(np.abs(me["time"][rows] - times)) < 1e-9
    return {"times": times, "x": frame["plant.x"].to_numpy(), "u_held": u_held,
            "me_x": me["x"][rows], "work": tmp_path_factory.mktemp("me_cs")}


@pytest.mark.integration
def test_the_recorded_command_reproduces_the_closed_loop(paper_run: dict,
                                                         native_plant_fmu_path: Path) -> None:
    """The input the ME run gets is the closed loop's: the CS FMU stepped with it gives the
    recorded positions bit for bit, and the run sweeps the paper's stroke."""
    x = _cs_run(native_plant_fmu_path, paper_run["work"] / "default", paper_run["u_held"])
    assert np.array_equal(x, paper_run["x"])
    assert x.min() < 0.011 and x.max() > 0.059


@pytest.mark.integration
def test_model_exchange_equals_co_simulation_within_0_1_um(paper_run: dict,
                                                           native_plant_fmu_path: Path
                                                           ) -> None:
    fine = _cs_run(native_plant_fmu_path, paper_run["work"] / "fine", paper_run["u_held"],
                   h_max=1e-4)
    assert np.max(np.abs(paper_run["me_x"] - fine)) < 1e-7
    # the recorded run at the default h_max: within the RK4's 1 um
    assert np.max(np.abs(paper_run["me_x"] - paper_run["x"])) < 1e-6


def _scipy_run(u_held: np.ndarray, n: int, method: str) -> np.ndarray:
    plant = HydraulicPlant()  # the paper set: the scenario's plant
    y = plant.state
    xs = [y[0]]
    for k in range(n):
        u = float(u_held[k])
        sol = solve_ivp(lambda t, yy, u=u: plant.derivatives(t, yy, u, 0.0),
                        (k * H, (k + 1) * H), y, method=method, rtol=1e-10, atol=ATOL)
        assert sol.success
        y = [float(c) for c in sol.y[:, -1]]
        xs.append(y[0])
    return np.array(xs)


@pytest.mark.integration
def test_model_exchange_equals_radau_and_lsoda_on_physics_py(paper_run: dict) -> None:
    n_radau = int(round(RADAU_TIME / H))
    radau = _scipy_run(paper_run["u_held"], n_radau, "Radau")
    assert np.max(np.abs(paper_run["me_x"][:n_radau + 1] - radau)) < 1e-7
    lsoda = _scipy_run(paper_run["u_held"], len(paper_run["u_held"]), "LSODA")
    assert np.max(np.abs(paper_run["me_x"] - lsoda)) < 1e-7


@pytest.mark.integration
def test_the_end_stop_is_located_as_a_state_event(native_plant_fmu_path: Path) -> None:
    """1 V for 0.3 s: the piston reaches the extended stop (x_max = 0.1 m) at about
    1.7 m/s, 1.7 mm per output interval, and the solver stops where x - x_max crosses zero
    (an event row at x = x_max within 1 nm)."""
    signal = np.array([(0.0, 1.0, 0.0), (0.3, 1.0, 0.0)],
                      dtype=[("time", float), ("u", float), ("F_ext", float)])
    result = simulate_fmu(str(native_plant_fmu_path), fmi_type="ModelExchange",
                          stop_time=0.3, relative_tolerance=1e-10, input=signal,
                          output=["x", "v"], output_interval=H, record_events=True)
    x_max = 0.1
    assert result["x"].max() > x_max
    at = np.argmin(np.abs(result["x"] - x_max))
    assert abs(result["x"][at] - x_max) < 1e-9 and result["v"][at] > 1.0


def test_the_spring_switching_times_are_time_events(native_plant_fmu_path: Path,
                                                    tmp_path: Path) -> None:
    me = MePlant(native_plant_fmu_path, tmp_path / "u",
                 {"k_spring": 1e4, "t_spring_on": 0.25, "t_spring_off": 0.75})
    me.fmu.enterEventMode()
    assert me.fmu.newDiscreteStates()[4:] == (True, 0.25)
    me.fmu.setTime(0.25)
    assert me.fmu.newDiscreteStates()[4:] == (True, 0.75)
    me.fmu.setTime(0.75)
    assert me.fmu.newDiscreteStates()[4] is False
    me.close()


def test_sensor_noise_is_refused_in_model_exchange(native_plant_fmu_path: Path,
                                                   tmp_path: Path) -> None:
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        MePlant(native_plant_fmu_path, tmp_path / "u", {"x_noise": 1e-6}, name="noisy")
    md = read_model_description(str(native_plant_fmu_path))
    assert md.modelExchange is not None and md.coSimulation is not None


def test_a_non_finite_input_is_refused_with_its_reason(native_plant_fmu_path: Path,
                                                       tmp_path: Path) -> None:
    me = MePlant(native_plant_fmu_path, tmp_path / "u", name="nan")
    me.set(0.0, me.states_now(), math.nan, 0.0)
    with pytest.raises(Exception, match="fmi2GetDerivatives"):
        me.derivatives_now()
    assert any("non-finite u = nan" in m for m in me.messages), me.messages
    me.fmu.freeInstance()


def test_the_event_indicators_are_the_documented_functions(native_plant_fmu_path: Path,
                                                           tmp_path: Path) -> None:
    """Each indicator is the function its table row names, at a point where every one is
    non-zero (tests/support/me_plant.py sets the state)."""
    from plant_fmu.build import table

    me = MePlant(native_plant_fmu_path, tmp_path / "u", {"k_spring": 1e4,
                                                          "F_spring0": -50.0})
    y = [0.03, 0.01, 1.5e6, 0.5e6, 0.0, 0.0]
    me.set(0.1, y, 2.5, 0.0)
    p = HydraulicPlant().params
    lim = p.Kv * p.u_max
    expected = {"stop_extended": 0.03 - p.x_max, "stop_retracted": 0.03 - p.x_min,
                "command_high": 2.5 - p.u_max, "command_low": 2.5 + p.u_max,
                "spool_sign": p.Kv * 2.5, "stroke_high": p.Kv * 2.5 - lim,
                "stroke_low": p.Kv * 2.5 + lim, "floor_p1": 1.5e6 - p.p0,
                "floor_p2": 0.5e6 - p.p0, "spring_slack": 1e4 * 0.03 - 50.0}
    names = [z.name for z in table().event_indicators]
    assert dict(zip(names, me.indicators_now(), strict=True)) == pytest.approx(expected,
                                                                               rel=1e-15)
    me.close()
