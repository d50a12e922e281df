"""The C step loop (orchestration/master/native_loop.py) against the Python loop.

tests/test_master_stepping.py runs every stepping semantic (timing, zero-order hold, FMU
error, NaN, fmi2Fatal, reuse) on both loops against independent references; this file
checks that the two loops give the same record bit for bit on the project FMUs, that a
missing compiler is reported and falls back to the Python loop, and the profiled run.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from orchestration.master import c_build, native_loop
from orchestration.master.algorithm import GAUSS_SEIDEL, JACOBI, StepProfile, time_grid
from orchestration.master.execution import OK, Runner, run_steps
from orchestration.resources import SCENARIOS_DIR
from orchestration.scenario import build_system, load_scenario, scenario_inputs


def _paper(plant: Path, controller: Path, algorithm: str, stop: float = 0.6):
    sc = load_scenario(SCENARIOS_DIR / "paper_no_load.toml", {
        "stop_time": stop, "algorithm": algorithm, "fmus.plant": str(plant),
        "fmus.controller": str(controller), "acceptance": []})
    times = time_grid(sc.n_steps, sc.step_num, sc.step_den)
    return sc, times, scenario_inputs(sc, times)


@pytest.mark.parametrize("algorithm", [GAUSS_SEIDEL, JACOBI])
def test_c_loop_equals_python_loop_bit_for_bit(plant_fmu_path: Path, controller_fmu_path: Path,
                                               algorithm: str,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    sc, times, inputs = _paper(plant_fmu_path, controller_fmu_path, algorithm)
    frames = {}
    with Runner(build_system(sc)) as runner:
        for loop in ("python", "c"):
            monkeypatch.setenv("EHSS_STEPPER", loop)
            sim = runner.simulate(None, inputs, times, sc.step, algorithm)
            assert sim.status == OK, sim.message
            frames[loop] = sim.frame.to_numpy()
    assert native_loop.native_stepper() is not None
    assert frames["c"].shape == (sc.n_steps + 1, frames["c"].shape[1])
    np.testing.assert_array_equal(frames["c"], frames["python"])
    assert np.ptp(frames["c"][:, 1:], axis=0).max() > 0.0  # the run does move


def test_missing_compiler_warns_and_keeps_the_python_loop(
        plant_fmu_path: Path, controller_fmu_path: Path, tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("EHSS_STEPPER", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # nothing compiled yet
    monkeypatch.setattr(c_build.sysconfig, "get_config_var",
                        lambda name: "/nonexistent/cc" if name == "CC" else None)
    monkeypatch.setattr(native_loop, "_loaded", None)
    monkeypatch.setattr(native_loop, "_unavailable", None)
    with pytest.raises(RuntimeError, match="/nonexistent/cc"):
        native_loop.compile_stepper()
    sc, times, inputs = _paper(plant_fmu_path, controller_fmu_path, GAUSS_SEIDEL, 0.2)
    with Runner(build_system(sc)) as runner:
        with pytest.warns(RuntimeWarning, match="C step loop is unavailable"):
            sim = runner.simulate(None, inputs, times, sc.step)
        assert sim.status == OK
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            again = runner.simulate(None, inputs, times, sc.step)
        assert not [w for w in caught if "C step loop" in str(w.message)]  # warned once
    np.testing.assert_array_equal(sim.frame.to_numpy(), again.frame.to_numpy())


def test_profiled_run_times_the_fmi_calls(plant_fmu_path: Path, controller_fmu_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("EHSS_STEPPER", raising=False)
    sc, times, inputs = _paper(plant_fmu_path, controller_fmu_path, GAUSS_SEIDEL, 0.3)
    with Runner(build_system(sc)) as runner:
        _, comps, record = runner.prepare(build_system(sc), inputs, times)
        profile = StepProfile()
        assert run_steps(comps, record, times, sc.step, profile=profile) == sc.n_steps
        assert profile.steps == sc.n_steps
        assert 0.0 < profile.other_fmi < profile.do_step  # the physics is in doStep
        monkeypatch.setenv("EHSS_STEPPER", "python")
        with pytest.raises(RuntimeError, match="C step loop"):
            run_steps(comps, record, times, sc.step, profile=StepProfile())


def test_an_fmi_1_component_goes_to_the_python_loop() -> None:
    """The C loop makes FMI 2.0 calls (an int where fmiDoStep takes a char): it refuses
    an FMI 1.0 component, fixed_step_loop gives such a run to the Python loop, and a
    profiled run (C loop only) says why it cannot be one."""
    import ctypes

    from orchestration.master.algorithm import fixed_step_loop, python_loop_reason
    from orchestration.master.fmi import ComponentStep

    def step(fmi_version: str) -> ComponentStep:
        noop = native_loop.native_stepper().noop_functions()
        return ComponentStep(name="integ", handle=0, set_real=noop[0], do_step=noop[1],
                             get_real=noop[2], in_vrs=(ctypes.c_uint * 0)(), n_in=0,
                             in_col=0, out_vrs=(ctypes.c_uint * 0)(), n_out=0, out_col=0,
                             links=[], fmi_version=fmi_version)

    one, two = step("1.0"), step("2.0")
    assert python_loop_reason([two]) == ""
    assert python_loop_reason([two, one]) == "FMI 1.0 FMUs (integ is one)"
    assert one.calls == ("fmiSetReal", "fmiDoStep", "fmiGetReal")
    with pytest.raises(ValueError,
                       match="the C step loop steps FMI 2.0 and 3.0 FMUs only, not integ"):
        native_loop.Plan([one])
    record, times = np.zeros((3, 1)), np.array([0.0, 0.5, 1.0])
    assert type(fixed_step_loop([one], record, times, 0.5)).__name__ == "_PythonLoop"
    assert type(fixed_step_loop([two], record, times, 0.5)).__name__ == "_NativeLoop"
    with pytest.raises(RuntimeError, match="steps no FMI 1.0 FMUs"):
        fixed_step_loop([one], record, times, 0.5, profile=StepProfile())
