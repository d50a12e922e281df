"""The master's stepping semantics, checked against independent references on tiny FMUs."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from orchestration.errors import UserInputError
from orchestration.master.actions import SampledInputs
from orchestration.master.actions.trajectories import sine
from orchestration.master.algorithm import GAUSS_SEIDEL, JACOBI, time_grid
from orchestration.master.execution import FAILED, OK, Runner
from orchestration.master.system import Component, SystemStructure
from orchestration.scenario.project_models import REFERENCE_INPUTS, default_system
from support.tiny_fmus import build_tiny_pair, build_tiny_plant

M, GAIN, KP, KD, KFF = 2.0, 1.0, 40.0, 12.0, 2.0  # tiny FMU defaults


@pytest.fixture(autouse=True, params=["C loop", "Python loop"])
def step_loop(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Every test here runs on both step loops (orchestration.master.native_loop)."""
    if request.param == "Python loop":
        monkeypatch.setenv("EHSS_STEPPER", "python")
    else:
        monkeypatch.delenv("EHSS_STEPPER", raising=False)
    return request.param


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    dest = tmp_path_factory.mktemp("tiny")
    return build_tiny_pair(dest)


def reference_inputs(times: np.ndarray) -> list[SampledInputs]:
    reference = sine(times, offset=0.01, amplitude=0.02, frequency=0.5)
    return [SampledInputs("controller", list(REFERENCE_INPUTS), reference)]


def expected_loop(times: np.ndarray, ref: np.ndarray, force: np.ndarray, jacobi: bool):
    """The documented timing, written out independently of the master."""
    h = times[1] - times[0]
    x = v = 0.0
    u_prev = 0.0
    xs, us = [x], [0.0]
    for k in range(len(times) - 1):
        u = -KP * (x - ref[k, 0]) - KD * (v - ref[k, 1]) + KFF * ref[k, 2]
        u_applied = u_prev if jacobi else u
        a = (GAIN * u_applied - force[k]) / M
        x, v = x + v * h + 0.5 * a * h * h, v + a * h
        u_prev = u
        xs.append(x)
        us.append(u)
    return np.array(xs), np.array(us)


@pytest.mark.parametrize("algorithm", [GAUSS_SEIDEL, JACOBI])
def test_loop_matches_documented_timing(tiny, algorithm):
    plant, ctrl = tiny
    times = time_grid(600, 1, 1000)
    inputs = reference_inputs(times)
    force = np.where(times >= 0.3, 0.4, 0.0)
    inputs.append(SampledInputs("plant", ["F_ext"], force.reshape(-1, 1).copy()))
    with Runner(default_system(plant, ctrl)) as runner:
        sim = runner.simulate(None, inputs, times, 0.001, algorithm)
    assert sim.status == OK, sim.message
    xs, us = expected_loop(times, inputs[0].values, force, algorithm == JACOBI)
    np.testing.assert_allclose(sim.frame["plant.x"], xs, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sim.frame["controller.u"], us, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(sim.frame["plant.F_ext"], force)


def test_gauss_seidel_is_zero_order_hold_against_radau(tiny):
    """The plant integrates [t_k, t_k+1] with controller.u of row k+1 held (scipy, 1e-10)."""
    plant, ctrl = tiny
    times = time_grid(300, 1, 1000)
    with Runner(default_system(plant, ctrl)) as runner:
        sim = runner.simulate(None, reference_inputs(times), times, 0.001)
    u = sim.frame["controller.u"].to_numpy()
    state = np.zeros(2)
    x_radau = [0.0]
    for k in range(len(times) - 1):
        sol = solve_ivp(lambda _t, y, uk=u[k + 1]: [y[1], GAIN * uk / M],
                        (times[k], times[k + 1]), state, method="Radau", rtol=1e-10,
                        atol=1e-14)
        state = sol.y[:, -1]
        x_radau.append(state[0])
    np.testing.assert_allclose(sim.frame["plant.x"], x_radau, rtol=1e-8, atol=1e-12)


def test_time_grid_is_an_exact_counter():
    t = time_grid(10_000, 1, 1000)
    assert len(t) == 10_001 and t[-1] == 10.0 and t[0] == 0.0
    assert t[1234] == 1.234  # correctly rounded k/1000
    assert time_grid(3, 1, 10)[-1] == 0.3  # 3 * 0.1 would be 0.30000000000000004


def test_reused_runner_gives_identical_results(tiny):
    times = time_grid(400, 1, 1000)
    system = default_system(*tiny)
    with Runner(system) as runner:
        first = runner.simulate(None, reference_inputs(times), times, 0.001).frame
        system.components["controller"].parameters["Kp"] = 80.0
        other = runner.simulate(system, reference_inputs(times), times, 0.001).frame
        system.components["controller"].parameters["Kp"] = KP
        again = runner.simulate(system, reference_inputs(times), times, 0.001).frame
    assert not np.allclose(first["plant.x"], other["plant.x"])
    np.testing.assert_array_equal(first.to_numpy(), again.to_numpy())


def _half_second_with(tiny, **plant_parameters: float):
    """A 0.5 s run (1 ms steps) of the tiny pair, the plant's ``plant_parameters`` set."""
    times = time_grid(500, 1, 1000)
    system = default_system(*tiny)
    system.components["plant"].parameters.update(plant_parameters)
    with Runner(system) as runner:
        return runner.simulate(None, reference_inputs(times), times, 0.001)


def test_fmu_error_stops_the_run_with_time_and_rows(tiny):
    sim = _half_second_with(tiny, fail_at=0.25)
    assert sim.status == FAILED
    assert "plant" in sim.message and "fmi2DoStep" in sim.message and "0.25" in sim.message
    assert "failure requested by fail_at = 0.25" in sim.message  # the FMU's own message
    assert len(sim.frame) == 251 and sim.frame["time"].iloc[-1] == 0.25
    assert np.isfinite(sim.frame.to_numpy()).all()


def test_nan_stops_the_run_at_its_first_row(tiny):
    sim = _half_second_with(tiny, nan_at=0.1)
    assert sim.status == FAILED and "plant.x is NaN" in sim.message
    # the step from t = 0.1 writes NaN into row 101 (t = 0.101): rows 0..100 are kept
    assert len(sim.frame) == 101 and np.isfinite(sim.frame["plant.x"]).all()


def test_name_map_swaps_in_a_vendor_plant(tiny, tmp_path):
    plant, ctrl = tiny
    vendor = build_tiny_plant(tmp_path, suffix="Vendor",
                              names={"u": "cmd_V", "x": "pos", "x_meas": "pos_sensor"})
    times = time_grid(300, 1, 1000)
    with Runner(default_system(plant, ctrl)) as runner:
        ours = runner.simulate(None, reference_inputs(times), times, 0.001).frame
    mapped = default_system(vendor, ctrl, plant_name_map={"u": "cmd_V", "x": "pos",
                                                          "x_meas": "pos_sensor"})
    with Runner(mapped) as runner:
        theirs = runner.simulate(None, reference_inputs(times), times, 0.001).frame
    assert list(ours.columns) == list(theirs.columns)
    np.testing.assert_array_equal(ours.to_numpy(), theirs.to_numpy())


def test_load_time_check_reports_every_problem(tiny, tmp_path):
    plant, ctrl = tiny
    system = default_system(plant, ctrl, plant_name_map={"u": "nope"})
    system.connect("controller", "e", "plant", "v")          # output -> output
    system.components["plant"].parameters["no_such_param"] = 1.0
    missing = SystemStructure()
    missing.add_component(Component("a", tmp_path / "missing.fmu"))
    with pytest.raises(UserInputError) as exc:
        Runner(system)
    text = str(exc.value)
    assert "'u' (mapped to 'nope')" in text
    assert "target 'v' has causality output, expected input" in text
    assert "no_such_param" in text
    assert "\n" not in text
    with pytest.raises(UserInputError, match="missing.fmu not found"):
        Runner(missing)


def test_record_selection_and_unknown_variable(tiny):
    plant, ctrl = tiny
    times = time_grid(50, 1, 1000)
    with Runner(default_system(plant, ctrl)) as runner:
        sim = runner.simulate(None, reference_inputs(times), times, 0.001,
                              record=["plant.x", "controller.u"])
        assert list(sim.frame.columns) == ["time", *[f"controller.{v}" for v in
                                                     REFERENCE_INPUTS],
                                           "controller.u", "plant.x"]
        with pytest.raises(UserInputError, match="plant.nope"):
            runner.simulate(None, reference_inputs(times), times, 0.001,
                            record=["plant.nope"])


def test_realtime_pacing_holds_the_wall_clock(tiny):
    plant, ctrl = tiny
    times = time_grid(200, 1, 1000)  # 0.2 s simulated
    with Runner(default_system(plant, ctrl)) as runner:
        start = time.perf_counter()
        sim = runner.simulate(None, reference_inputs(times), times, 0.001, realtime=2.0)
        wall = time.perf_counter() - start
    assert sim.status == OK
    assert wall >= 0.1 * 0.95  # 0.2 s at 2x real time


def test_fatal_fmu_is_abandoned_and_the_runner_recovers(tiny):
    """An exception inside the FMU is fmi2Fatal: no further call on it, a new instance."""
    times = time_grid(100, 1, 1000)
    system = default_system(*tiny)
    with Runner(system) as runner:
        fresh = runner.simulate(None, reference_inputs(times), times, 0.001).frame
        system.components["plant"].parameters["m"] = 0.0  # ZeroDivisionError in do_step
        broken = runner.simulate(system, reference_inputs(times), times, 0.001)
        assert broken.status == FAILED and "fmi2Fatal" in broken.message
        assert "float division by zero" in broken.message
        system.components["plant"].parameters["m"] = M
        again = runner.simulate(system, reference_inputs(times), times, 0.001)
    assert again.status == OK
    np.testing.assert_array_equal(fresh.to_numpy(), again.frame.to_numpy())
