"""One run, one check: ``api.simulate`` checks a system against its FMUs once, with the
model rules it hands the master by model identifier."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from orchestration.api import ScenarioRunner, simulate
from orchestration.errors import UserInputError
from orchestration.master import model_description
from orchestration.master.model_description import check_system
from orchestration.scenario.project_models import default_system, project_rules

SCENARIO = {
    "name": "t", "stop_time": 0.05,
    "controller": {"algorithm": "pid"},
    "trajectory": {"type": "sine", "offset": 0.03, "amplitude": 0.01, "frequency": 1.0},
}


class CheckCounter:
    """Counts the calls of ``check_system`` however it was imported (a profile hook sees
    every call of its code object)."""

    def __init__(self) -> None:
        self.calls = 0
        self._code = model_description.check_system.__code__

    def _hook(self, frame, event, arg) -> None:
        if event == "call" and frame.f_code is self._code:
            self.calls += 1

    def __enter__(self) -> CheckCounter:
        sys.setprofile(self._hook)
        return self

    def __exit__(self, *exc: object) -> None:
        sys.setprofile(None)


def _scenario(plant: Path, controller: Path) -> dict:
    return {**SCENARIO, "fmus": {"plant": str(plant), "controller": str(controller)}}


def test_a_scenario_run_checks_its_system_once(native_plant_fmu_path: Path,
                                                native_controller_fmu_path: Path) -> None:
    """Once per run at most: a fresh runner, the same one reused (the same scenario again:
    its checked plan is reused, no check), another value (checked again)."""
    scenario = _scenario(native_plant_fmu_path, native_controller_fmu_path)
    with ScenarioRunner() as runner:
        calls = []
        for overrides in ({}, {}, {"trajectory.amplitude": 0.02}):
            with CheckCounter() as counter:
                result = simulate(scenario, runner=runner, overrides=overrides)
            assert result.status == "completed"
            calls.append(counter.calls)
    assert calls == [1, 0, 1]


def test_a_system_run_checks_its_system_once(native_plant_fmu_path: Path,
                                              native_controller_fmu_path: Path) -> None:
    system = default_system(native_plant_fmu_path, native_controller_fmu_path)
    with CheckCounter() as counter:
        result = simulate(system, stop_time=0.01, step=0.001)
    assert result.status == "completed" and len(result.frame) == 11
    assert counter.calls == 1


def test_the_project_rules_reach_the_check_by_model_identifier(
        native_plant_fmu_path: Path, native_controller_fmu_path: Path) -> None:
    """A step the controller refuses (not a whole multiple of Ts) is refused before the
    run through the rules of the controller's model identifier, and only through them."""
    system = default_system(native_plant_fmu_path, native_controller_fmu_path)
    system.components["controller"].parameters["Ts"] = 0.0015
    check_system(system, grid=(10, 0.001))  # no rules: the generic checks pass it
    rules = project_rules()
    with pytest.raises(UserInputError, match=r"parameter controller\.Ts: .*refuses"):
        check_system(system, grid=(10, 0.001), rules=rules)
    identifier = check_system(system)["controller"].model_identifier
    others = {k: v for k, v in rules.items() if k != identifier}
    check_system(system, grid=(10, 0.001), rules=others)


def test_a_third_party_fmu_gets_its_rules_the_same_way(native_plant_fmu_path: Path,
                                                       native_controller_fmu_path: Path
                                                       ) -> None:
    class Refuses:
        def value_problems(self, component, given):
            return [("x0", f"{given.get('x0')!r} is not welcome")] if "x0" in given else []

        def inner_steps(self, component, given, step, problems):
            return 1

    system = default_system(native_plant_fmu_path, native_controller_fmu_path)
    system.components["plant"].parameters["x0"] = 0.02
    identifier = check_system(system)["plant"].model_identifier
    with pytest.raises(UserInputError, match=r"parameter plant\.x0: 0\.02 is not welcome"):
        check_system(system, rules={identifier: Refuses()})


def test_start_values_are_set_over_the_system_or_refused(native_plant_fmu_path: Path,
                                                         native_controller_fmu_path: Path
                                                         ) -> None:
    system = default_system(native_plant_fmu_path, native_controller_fmu_path)
    result = simulate(system, stop_time=0.002, step=0.001,
                      start_values={"plant": {"x0": 0.02}})
    assert result.frame["plant.x"].iloc[0] == 0.02
    assert result.run_info["parameters"]["plant"]["x0"] == 0.02
    with pytest.raises(UserInputError, match=r"start_values: no component 'valve' "
                                             r"\(expected one of controller, plant\)"):
        simulate(system, stop_time=0.002, step=0.001, start_values={"valve": {"x0": 0.0}})
