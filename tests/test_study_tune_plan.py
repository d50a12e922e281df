"""``ehss tune``'s request as library functions (orchestration.apps.study.run.tune_plan):
the budget, the plant set a scenario names, the presets it may write, and the recorded
command line that repeats each job. Nothing here runs an FMU."""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from orchestration.apps.study import TuneJob, plan_tuning, preset_name
from orchestration.apps.study.define.runs import STUDY_H_MAX
from orchestration.apps.study.run.tune_plan import (
    MIN_POPULATION,
    check_budget,
    scenario_plant_set,
)
from orchestration.cli.main import make_parser
from orchestration.errors import UserInputError
from orchestration.resources import SCENARIOS_DIR

SCENARIO = SCENARIOS_DIR / "paper_no_load.toml"


@pytest.mark.parametrize(("budget", "option"), [
    ((MIN_POPULATION - 1, 6, 5.0), "--population"),
    ((10, -1, 5.0), "--generations"),
    ((10, 6, 0.0), "--horizon"),
])
def test_a_budget_out_of_range_names_its_option(budget: tuple, option: str) -> None:
    with pytest.raises(UserInputError, match=f"^{option}: expected"):
        check_budget(*budget)
    check_budget(MIN_POPULATION, 0, 1e-3)  # the smallest budget accepted


def test_the_plant_set_is_read_from_the_scenario(tmp_path: Path) -> None:
    named = tmp_path / "named.toml"
    named.write_text('[plant]\nparameter_set = "realistic"\n')
    bare = tmp_path / "bare.toml"
    bare.write_text('stop_time = 2.0\n')
    odd = tmp_path / "odd.toml"
    odd.write_text('plant = "not a table"\n')
    assert scenario_plant_set(named) == "realistic"
    assert scenario_plant_set(bare) == "paper"
    assert scenario_plant_set(odd, default="x") == "x"
    assert plan_tuning(named, ["pid"], [1], preset_dir=tmp_path / "p").param_set == "realistic"
    assert plan_tuning(named, ["pid"], [1], preset_dir=tmp_path / "p",
                       param_set="paper").param_set == "paper"


def test_one_job_per_law_and_seed_in_order(tmp_path: Path) -> None:
    plan = plan_tuning(SCENARIO, ["smc", "pid"], [2, 1], preset_dir=tmp_path,
                       population=7, generations=2, horizon=3.0, nominal=True)
    assert [(j.law, j.seed, j.name) for j in plan.jobs] == [
        ("smc", 2, preset_name("paper", "smc", 2)), ("smc", 1, preset_name("paper", "smc", 1)),
        ("pid", 2, preset_name("paper", "pid", 2)), ("pid", 1, preset_name("paper", "pid", 1))]
    assert plan.candidates == 4 * 7 * 3 and plan.preset_dir == tmp_path
    assert [j.candidates for j in plan.jobs] == [7 * 3] * 4
    options = plan.jobs[0].options
    assert (options.population, options.generations, options.seed, options.horizon,
            options.h_max, options.robust) == (7, 2, 2, 3.0, STUDY_H_MAX, False)


def test_the_population_per_coordinate_gives_every_law_the_same_budget_per_dimension(
        tmp_path: Path) -> None:
    from orchestration.apps.study.define.spaces import SEARCH_SPACES

    plan = plan_tuning(SCENARIO, ["pid", "smc", "asmc"], [1], preset_dir=tmp_path,
                       per_coordinate=4, generations=10, horizon=16.0)
    for job in plan.jobs:
        n = len(SEARCH_SPACES[job.law].coordinates)
        assert job.options.population == 4 * n and job.options.generations == 10
        assert job.options.per_coordinate == 4
        assert "--population-per-coordinate 4" in job.command
    assert plan.candidates == (20 + 20 + 24) * 11
    with pytest.raises(UserInputError, match="^--population-per-coordinate: expected"):
        plan_tuning(SCENARIO, ["pid"], [1], preset_dir=tmp_path, per_coordinate=0)
    # the second objective writes presets of its own names
    rms = plan_tuning(SCENARIO, ["pid"], [2], preset_dir=tmp_path, objective="rms")
    assert rms.jobs[0].name == "rms_paper_pid_s2" and "--objective rms" in rms.jobs[0].command
    with pytest.raises(UserInputError, match="^--objective: expected"):
        plan_tuning(SCENARIO, ["pid"], [1], preset_dir=tmp_path, objective="ise")


@pytest.mark.parametrize("budget", [{"population": 6}, {"per_coordinate": 2}])
@pytest.mark.parametrize("objective", ["robust", "rms"])
def test_the_recorded_command_repeats_its_job(tmp_path: Path, budget: dict,
                                              objective: str) -> None:
    """Each job's command, parsed by ``ehss``'s own parser and planned again, gives the
    same job (one law, one seed, the same options)."""
    plan = plan_tuning(SCENARIO, ["asmc", "pid"], [3, 4], preset_dir=tmp_path,
                       source="paper_no_load", param_set="realistic", **budget,
                       generations=1, horizon=2.5, h_max=5e-5, nominal=True,
                       objective=objective)
    parser = make_parser()
    for job in plan.jobs:
        argv = shlex.split(job.command)
        assert argv[:3] == ["ehss", "tune", "paper_no_load"]
        args = parser.parse_args(argv[1:])
        again = plan_tuning(SCENARIO, [args.controllers], [int(args.seeds)],
                            preset_dir=tmp_path, source=str(args.scenario),
                            param_set=args.param_set, population=args.population,
                            generations=args.generations, horizon=args.horizon,
                            h_max=args.h_max, chain=args.chain, nominal=args.nominal,
                            per_coordinate=args.population_per_coordinate,
                            objective=args.objective)
        assert again.jobs == (TuneJob(job.law, job.seed, job.name, job.options,
                                      job.command),)


def test_presets_are_never_overwritten_by_accident(tmp_path: Path) -> None:
    existing = tmp_path / f"{preset_name('paper', 'pid', 1)}.toml"
    existing.write_text("# an earlier tuning\n")
    with pytest.raises(UserInputError, match="exists; .* --force"):
        plan_tuning(SCENARIO, ["pid"], [1, 2], preset_dir=tmp_path)
    assert len(plan_tuning(SCENARIO, ["pid"], [1, 2], preset_dir=tmp_path,
                           force=True).jobs) == 2
    assert existing.read_text() == "# an earlier tuning\n"
    with pytest.raises(UserInputError, match="^--name '../escape'"):
        plan_tuning(SCENARIO, ["pid"], [1], preset_dir=tmp_path, name="../escape")
    with pytest.raises(UserInputError, match="^--name: only with a single law and seed"):
        plan_tuning(SCENARIO, ["pid", "smc"], [1], preset_dir=tmp_path, name="mine")
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(UserInputError, match=f"^--preset-dir .*{blocker.name} exists and is "
                                             "not a directory"):
        plan_tuning(SCENARIO, ["pid"], [1], preset_dir=blocker / "presets")
    assert [j.name for j in plan_tuning(SCENARIO, ["pid"], [7], preset_dir=tmp_path,
                                        name="mine").jobs] == ["mine"]
