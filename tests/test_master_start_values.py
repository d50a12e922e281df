"""Start values take effect and stay (orchestration/master/start_values.py): on an FMU
that puts its parameters back in fmi2SetupExperiment (as 20-sim's do), on one that changes
a parameter when it initialises, through a scenario, a system and an SSP package."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import COMPLETED, FAILED, ScenarioRunner, simulate
from orchestration.apps.ssp.fmu_info import fmu_component
from orchestration.apps.ssp.model import Connection, SystemDescription
from orchestration.apps.ssp.writer import write_ssp
from orchestration.cli import main
from orchestration.master.actions import SampledInputs
from orchestration.master.actions.trajectories import sine
from orchestration.master.algorithm import time_grid
from orchestration.master.execution import OK, Runner
from orchestration.master.start_values import StartValues
from orchestration.scenario.project_models import REFERENCE_INPUTS, default_system
from support.tiny_fmus import build_tiny_controller, build_tiny_plant

#: Values other than the tiny plant's start values (m = 2, gain = 1, x0 = 0).
GIVEN = {"m": 4.0, "gain": 1.25, "x0": 0.01}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    dest = tmp_path_factory.mktemp("start_values")
    return {"plain": build_tiny_plant(dest, suffix="Plain"),
            "resets": build_tiny_plant(dest, suffix="Resets",
                                       quirk="resets_parameters_in_setup"),
            "clamps": build_tiny_plant(dest, suffix="Clamps", quirk="clamps_gain"),
            "fixes": build_tiny_plant(dest, suffix="Fixes", quirk="fixes_parameters_at_enter"),
            "controller": build_tiny_controller(dest, suffix="Start")}


def run(tiny: dict[str, Path], plant: str, values: dict[str, float],
        runner: ScenarioRunner | None = None):
    system = default_system(tiny[plant], tiny["controller"])
    system.components["plant"].parameters.update(values)
    return simulate(system, stop_time=0.3, step=0.001, runner=runner)


def test_parameters_take_effect_on_an_fmu_that_resets_them_in_setup(tiny):
    """The resetting FMU gives, bit for bit, what the plain one gives with the same
    values, and not what it gives with its own start values; on a reused runner too."""
    with ScenarioRunner() as runner:
        for values in (GIVEN, {**GIVEN, "gain": 0.5}, GIVEN):
            theirs = run(tiny, "resets", values, runner)
            assert theirs.status == COMPLETED, theirs.message
            assert theirs.frame["plant.x"].iloc[0] == values["x0"]
            np.testing.assert_array_equal(theirs.frame.to_numpy(),
                                          run(tiny, "plain", values).frame.to_numpy())
            assert theirs.run_info["parameters"]["plant"] == values
    untouched = run(tiny, "resets", {}).frame["plant.x"]
    assert not np.allclose(untouched, theirs.frame["plant.x"])


def test_values_are_in_place_before_initialisation_mode(tiny):
    """An FMU that fixes its parameters at fmi2EnterInitializationMode (a structural
    use) runs with the values given."""
    theirs = run(tiny, "fixes", GIVEN)
    assert theirs.status == COMPLETED, theirs.message
    np.testing.assert_array_equal(theirs.frame.to_numpy(),
                                  run(tiny, "plain", GIVEN).frame.to_numpy())


def test_a_parameter_the_fmu_changes_stops_the_run_with_one_line(tiny):
    result = run(tiny, "clamps", {**GIVEN, "gain": 3.0})
    assert result.status == FAILED
    assert result.message == ("plant: after fmi2ExitInitializationMode the FMU holds other "
                              "values than the master set: gain = 1.5 (set 3.0)")
    assert len(result.frame) == 0
    # run.json: the values the FMU holds, beside the ones set
    assert result.run_info["parameters"]["plant"] == {**GIVEN, "gain": 1.5}
    assert result.run_info["parameters_set"]["plant"] == {**GIVEN, "gain": 3.0}
    kept = run(tiny, "clamps", GIVEN)  # a value the FMU keeps passes
    assert kept.status == COMPLETED and kept.run_info["parameters"]["plant"] == GIVEN


def package(tiny: dict[str, Path], plant: str, path: Path) -> Path:
    p = fmu_component("plant", tiny[plant], dict(GIVEN))
    c = fmu_component("controller", tiny["controller"], {"Kp": 40.0})
    system = SystemDescription(
        name="quirks", components=[c, p],
        connections=[Connection("plant", "x_meas", "controller", "x_meas"),
                     Connection("controller", "u", "plant", "u")],
        start_time=0.0, stop_time=0.1, step_size=0.001, algorithm="gauss-seidel",
        order=["controller", "plant"])
    return write_ssp(system, path)


def test_ssv_values_take_effect_and_a_changed_one_fails_the_ssp_run(tiny, tmp_path, capsys):
    """``ehss run PACKAGE.ssp``: the .ssv values reach the resetting FMU (run.json holds
    them read back); a package whose FMU changes one exits 1 with one line."""
    out = tmp_path / "resets"
    assert main(["run", str(package(tiny, "resets", tmp_path / "r.ssp")), "-o", str(out),
                 "--quiet", "--no-plots"]) == 0
    run_json = json.loads((out / "run.json").read_text())
    assert run_json["parameters"]["plant"] == GIVEN
    x = json.loads((out / "metrics.json").read_text())
    assert x["status"] == COMPLETED
    capsys.readouterr()
    assert main(["run", str(package(tiny, "clamps", tmp_path / "c.ssp")), "-o",
                 str(tmp_path / "clamps"), "--quiet", "--no-plots",
                 "--set", "plant.gain=2.0"]) == 1
    err = capsys.readouterr().err
    assert err == ("ehss run: plant: after fmi2ExitInitializationMode the FMU holds other "
                   "values than the master set: gain = 1.5 (set 2.0)\n")


class CountingSlave:
    """An FMU2Slave stand-in that records its calls and holds what it is given."""

    def __init__(self) -> None:
        self.calls: list[str] = []
        self.store: dict[tuple[str, int], object] = {}

    def __getattr__(self, name: str):
        kind = name[3:]
        if name.startswith("set"):
            def setter(vrs, values):
                self.calls.append(name)
                self.store.update({(kind, vr): v for vr, v in zip(vrs, values, strict=True)})
            return setter

        def getter(vrs):
            self.calls.append(name)
            return [self.store[(kind, vr)] for vr in vrs]
        return getter


def test_values_are_set_and_read_back_with_one_call_per_type():
    values = StartValues([("a", 0, "Real", 1), ("n", 1, "Integer", 2.0),
                          ("b", 2, "Real", 0.5), ("e", 3, "Enumeration", 1),
                          ("on", 4, "Boolean", 1), ("u", 5, "Real", 0.25)],
                         checked=["a", "n", "b", "e", "on"])
    slave = CountingSlave()
    values.apply(slave)
    assert slave.calls == ["setReal", "setInteger", "setBoolean"]
    assert slave.store == {("Real", 0): 1.0, ("Integer", 1): 2, ("Real", 2): 0.5,
                           ("Integer", 3): 1, ("Boolean", 4): True, ("Real", 5): 0.25}
    slave.calls.clear()
    held = values.held(slave)
    assert slave.calls == ["getReal", "getInteger", "getBoolean"]
    assert list(held) == ["a", "n", "b", "e", "on"]  # u (driven) is not read back
    assert values.changed(held) == []
    slave.store[("Boolean", 4)] = 2  # fmpy gives the fmi2Boolean itself: any non-zero
    assert values.held(slave)["on"] is True and values.changed(values.held(slave)) == []
    slave.store[("Integer", 3)] = 2
    changed = values.changed(values.held(slave))
    assert [str(c) for c in changed] == ["e = 2 (set 1)"]


def test_a_driven_input_given_a_start_value_is_not_read_back(tiny):
    """The scenario's input of t_0 replaces the start value in initialisation mode: the
    master's own doing, not the FMU's."""
    times = time_grid(50, 1, 1000)
    reference = sine(times, offset=0.01, amplitude=0.02, frequency=0.5)
    system = default_system(tiny["plain"], tiny["controller"])
    system.components["controller"].parameters.update({"x_ref": 0.5, "Kp": 30.0})
    with Runner(system) as runner:
        sim = runner.simulate(None, [SampledInputs("controller", list(REFERENCE_INPUTS),
                                                   reference)], times, 0.001)
    assert sim.status == OK, sim.message
    assert sim.parameters["controller"] == {"Kp": 30.0}
    assert sim.frame["controller.x_ref"].iloc[0] == reference[0, 0]
