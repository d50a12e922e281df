"""A run prepared once and executed many times: ``api.prepare`` and ``PreparedRun.run``
give what ``api.simulate`` gives, bit for bit, with the values checked as it checks them;
a scenario planned before is planned again when what it was made of changes."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestration.api import ScenarioRunner, prepare, simulate
from orchestration.errors import UserInputError

SCENARIO = {
    "name": "t", "stop_time": 0.2,
    "controller": {"algorithm": "asmc"},
    "plant": {"parameter_set": "paper"},
    "trajectory": {"type": "sine", "offset": 0.03, "amplitude": 0.01, "frequency": 1.0},
}


def _scenario(plant: Path, controller: Path) -> dict:
    return {**SCENARIO, "fmus": {"plant": str(plant), "controller": str(controller)}}


def test_a_prepared_run_with_other_values_is_the_run_of_those_values(
        native_plant_fmu_path: Path, native_controller_fmu_path: Path) -> None:
    scenario = _scenario(native_plant_fmu_path, native_controller_fmu_path)
    with ScenarioRunner() as runner:
        prepared = prepare(scenario, runner=runner)
        heavier = prepared.run({"plant": {"m": 4.4}})
        again = prepared.run()
        alone = simulate(scenario, overrides={"plant.parameters.m": 4.4})
        base = simulate(scenario)
    assert heavier.frame.equals(alone.frame) and heavier.metrics == alone.metrics
    assert again.frame.equals(base.frame) and again.metrics == base.metrics
    assert not heavier.frame.equals(base.frame)
    assert heavier.run_info["parameters_set"]["plant"]["m"] == 4.4
    assert again.run_info["parameters_set"]["plant"]["m"] == 4.0


def test_the_values_of_a_prepared_run_are_checked_unless_the_caller_did(
        native_plant_fmu_path: Path, native_controller_fmu_path: Path) -> None:
    scenario = _scenario(native_plant_fmu_path, native_controller_fmu_path)
    with ScenarioRunner() as runner:
        prepared = prepare(scenario, runner=runner)
        with pytest.raises(UserInputError, match=r"parameter plant\.m"):
            prepared.run({"plant": {"m": -1.0}})
        unchecked = prepared.run({"plant": {"m": -1.0}}, checked=True)  # the FMU refuses
        assert unchecked.status == "failed" and "plant" in unchecked.message
        assert prepared.run().status == "completed"  # the FMUs run on after it


def test_a_scenario_file_changed_between_runs_is_planned_again(
        tmp_path: Path, native_plant_fmu_path: Path,
        native_controller_fmu_path: Path) -> None:
    path = tmp_path / "s.toml"
    text = (f'name = "t"\nstop_time = 0.1\n[controller]\nalgorithm = "pid"\n'
            f'[trajectory]\ntype = "sine"\noffset = 0.03\namplitude = AMPLITUDE\n'
            f'frequency = 1.0\n[fmus]\nplant = "{native_plant_fmu_path}"\n'
            f'controller = "{native_controller_fmu_path}"\n')
    with ScenarioRunner() as runner:
        path.write_text(text.replace("AMPLITUDE", "0.01"))
        first = simulate(path, runner=runner)
        path.write_text(text.replace("AMPLITUDE", "0.02"))
        second = simulate(path, runner=runner)
    swing = [float(r.frame["controller.x_ref"].max()) - 0.03 for r in (first, second)]
    assert swing[0] > 0 and swing[1] == pytest.approx(2 * swing[0], rel=1e-12)
