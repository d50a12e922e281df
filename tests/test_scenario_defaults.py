"""Defaults that do not surprise: the initial position x_d(0), runs without acceptance
rules, disturbances switched on after the run, and messages about ``--set`` values."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import COMPLETED, simulate
from orchestration.apps.ssp.export import export_scenario
from orchestration.apps.ssp.reader import read_ssp
from orchestration.cli.main import main
from orchestration.errors import UserInputError
from orchestration.resources import scenario_file
from orchestration.scenario import load_scenario


def move(initial: float = 0.020, final: float = 0.070, **extra) -> dict:
    """A PID scenario of one smooth 20 -> 70 mm move, without acceptance rules."""
    return {"name": "move", "stop_time": 0.05, "step": 0.001,
            "controller": {"algorithm": "pid", "pid": {"preset": "paper_pid"}},
            "plant": {"parameter_set": "paper"},
            "trajectory": {"type": "smooth_step", "initial": initial, "final": final,
                           "start_time": 0.01, "duration": 0.5},
            **extra}


def test_unset_x0_starts_the_plant_at_the_trajectory_start():
    scenario = load_scenario(move())
    assert scenario.plant_parameters["x0"] == 0.020
    assert scenario.parameter_sources["plant"]["x0"][1] == "trajectory"
    given = load_scenario(move(plant={"parameter_set": "paper", "parameters": {"x0": 0.03}}))
    assert given.plant_parameters["x0"] == 0.03


@pytest.mark.parametrize(("law", "estimator"), [("pid", 0), ("asmc", 1), ("smc", 2)])
def test_the_run_starts_at_x_d0_and_the_controller_sees_no_step(law: str, estimator: int):
    """Every law and estimator starts consistent with the plant: its states start from the
    first measured sample, so a plant at rest on x_d(0) gives no kick."""
    scenario = move(controller={"algorithm": law, "parameters": {"estimator": estimator},
                                law: {"preset": f"paper_{law}"}})
    result = simulate(scenario, record=["plant.x", "controller.e", "controller.u"])
    assert result.frame["plant.x"].iloc[0] == 0.020
    # the plant rests at x_d(0): before the move (t < 10 ms) the error stays in microns,
    # not the 15 mm of a start at the default 35 mm
    before = result.frame["time"].to_numpy() < 0.01
    assert result.frame["controller.e"].iloc[0] == 0.0
    assert np.max(np.abs(result.frame["controller.e"].to_numpy()[before])) < 1e-5


def test_paper_scenarios_keep_their_start():
    for name in ("paper_no_load", "paper_spring", "point_to_point"):
        assert load_scenario(scenario_file(f"{name}.toml")).plant_parameters["x0"] == 0.035


def test_a_start_outside_the_stroke_names_the_trajectory():
    with pytest.raises(UserInputError, match=r"key 'trajectory': starts at x_d\(0\) = 0.2 m.*"
                                             r"plant.parameters.x0 is not set.*x_max"):
        load_scenario(move(initial=0.2))


def test_ssp_export_carries_the_effective_x0(tmp_path: Path):
    ssp = export_scenario(load_scenario(move()), tmp_path / "move.ssp")
    plant = read_ssp(ssp, tmp_path / "x").component("plant")
    assert plant.parameters["x0"] == 0.020


def test_a_run_without_acceptance_rules_is_completed(tmp_path: Path, capsys):
    path = tmp_path / "move.toml"
    path.write_text(SCENARIO_TOML)
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "COMPLETED (no acceptance rules)" in out and "PASSED" not in out
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["status"] == COMPLETED
    assert metrics["acceptance_note"] == "no acceptance rules"
    assert main(["compare", str(path), "--controllers", "pid,smc", "-o",
                 str(tmp_path / "cmp"), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "completed: no acceptance rules" in out
    table = (tmp_path / "cmp" / "comparison.csv").read_text()
    assert "no acceptance rules,completed" in table


SCENARIO_TOML = """
name = "move"
stop_time = 0.05
[controller]
algorithm = "pid"
[controller.pid]
preset = "paper_pid"
[controller.smc]
preset = "paper_smc"
[plant]
parameter_set = "paper"
[trajectory]
type = "smooth_step"
initial = 0.02
final = 0.07
start_time = 0.01
duration = 0.5
"""


def test_events_after_the_end_warn_once_naming_the_key(tmp_path: Path, capsys):
    path = tmp_path / "late.toml"
    path.write_text(SCENARIO_TOML + "[disturbance.spring]\nstiffness = 1000.0\nt_on = 0.05\n"
                    "[[disturbance.force]]\ntype = \"step\"\nvalue = 10.0\nt_on = 0.02\n"
                    "[[disturbance.force]]\ntype = \"pulse\"\nvalue = 10.0\nt_on = 0.3\n"
                    "duration = 0.1\n")
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q", "--no-plots"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"ehss run: warning: {path}: key 'disturbance.spring.t_on': the spring switches on "
        f"at 0.05 s, at or after the end of the run (stop_time = 0.05 s), so it never acts",
        f"ehss run: warning: {path}: key 'disturbance.force[1].t_on': the pulse force "
        f"switches on at 0.3 s, at or after the end of the run (stop_time = 0.05 s), so it "
        f"never acts"]


@pytest.mark.parametrize(("item", "message"), [
    ("plant.parameters.m=abc", "--set plant.parameters.m=abc: key 'plant.parameters.m': "
                               "expected a finite number, got 'abc'"),
    ("controller.parameters.estimator=abc", "--set controller.parameters.estimator=abc: key "
                                            "'controller.parameters.estimator': expected an "
                                            "integer, got 'abc'"),
    ("trajectory.amplitud=0.02", "--set trajectory.amplitud=0.02: unknown key "
                                 "'trajectory.amplitud'"),
    ("plant.parameters.m=-1", "--set plant.parameters.m=-1: key 'plant.parameters.m': "
                              "parameter 'm': must be > 0"),
])
def test_a_bad_set_value_names_the_command_line(item: str, message: str):
    with pytest.raises(UserInputError) as caught:
        load_scenario(scenario_file("paper_no_load.toml"), [item])
    assert str(caught.value).startswith(message)
    assert "paper_no_load.toml" not in str(caught.value)


def test_a_bad_file_value_still_names_the_file(tmp_path: Path):
    path = tmp_path / "bad.toml"
    path.write_text(SCENARIO_TOML.replace("[plant]\n", "[plant]\nparameters = {m = 'x'}\n"))
    with pytest.raises(UserInputError, match=f"^{path}: key 'plant.parameters.m': expected "
                                             f"a finite number, got 'x'"):
        load_scenario(path, ["stop_time=0.1"])
