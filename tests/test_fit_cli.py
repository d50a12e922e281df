"""``ehss fit`` end to end on the shipped example: the files it writes, the summary, and
the plant preset it writes, named by a scenario as ``[plant] preset = NAME``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import simulate
from orchestration.cli.main import main
from orchestration.scenario import load_scenario
from orchestration.scenario.plant_presets import read_plant_preset

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "fit_example"
NAMES = ("beta_e", "Kv", "F_c", "B")


def first_seconds(name: str, seconds: float, folder: Path) -> Path:
    """The example's ``name``.csv cut to its first ``seconds`` (the scenario then runs
    with ``stop_time`` = ``seconds``: data longer than the scenario are refused)."""
    lines = (EXAMPLE / f"{name}.csv").read_text().splitlines()
    kept = [lines[0], *(row for row in lines[1:] if float(row.split(",")[0]) <= seconds)]
    path = folder / f"{name}.csv"
    path.write_text("\n".join(kept) + "\n")
    return path


@pytest.fixture(scope="module")
def fitted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("fit")
    out = folder / "out"

    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        status = main(["fit", str(EXAMPLE / "multisine.toml"),
                       "--data", str(first_seconds("multisine", 4.0, folder)),
                       "--parameters", ",".join(NAMES), "--set", "stop_time=4.0",
                       "--validate", f"{EXAMPLE / 'validate.toml'}:"
                                     f"{first_seconds('validate', 4.0, folder)}",
                       "--name", "my_cylinder", "-o", str(out), "-q"])
    assert status == 0
    return out, stdout.getvalue()


def test_fit_json_holds_values_errors_bounds_correlations_and_rms(
        fitted: tuple[Path, str]) -> None:
    out, _ = fitted
    data = json.loads((out / "fit.json").read_text())
    assert set(data["parameters"]) == set(NAMES)
    for entry in data["parameters"].values():
        assert {"value", "std", "low", "high", "initial"} <= set(entry)
        assert entry["determined"] is True
        assert entry["std"] > 0
    assert data["parameters"]["B"]["low"] == 0.0 and data["parameters"]["B"]["high"] is None
    assert data["parameters"]["beta_e"]["initial"] == 8.0e8
    assert data["correlation"]["Kv"]["Kv"] == 1.0
    assert data["correlation"]["Kv"]["B"] == data["correlation"]["B"]["Kv"]
    assert set(data["rms"]) >= {"x", "p1", "p2", "u"}
    (experiment,) = data["experiments"]
    assert experiment["fitted_signals"] == ["x", "p1", "p2"]
    assert experiment["rms"]["x"] < experiment["rms_initial"]["x"] / 5
    (held,) = data["validation"]
    assert held["rms"]["x"] < held["rms_initial"]["x"] / 5
    assert data["simulations"] > 30


def test_plots_and_preset_are_written(fitted: tuple[Path, str]) -> None:
    out, _ = fitted
    for name in ("fit_multisine", "fit_multisine_residuals", "validate_validate",
                 "validate_validate_residuals"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    preset = read_plant_preset(out / "my_cylinder.toml")
    assert preset.parameter_set == "realistic_valve"
    values = json.loads((out / "fit.json").read_text())["parameters"]
    assert preset.parameters == {n: values[n]["value"] for n in NAMES}


def test_a_scenario_runs_on_the_fitted_preset(fitted: tuple[Path, str],
                                              tmp_path: Path) -> None:
    out, _ = fitted
    (tmp_path / "presets").mkdir()
    shutil.copy(out / "my_cylinder.toml", tmp_path / "presets")
    scenario = tmp_path / "rig.toml"
    scenario.write_text((EXAMPLE / "validate.toml").read_text().replace(
        'parameter_set = "realistic_valve"', 'preset = "my_cylinder"'))
    loaded = load_scenario(scenario, ["stop_time=0.5"])
    fitted_values = read_plant_preset(out / "my_cylinder.toml").parameters
    for name, value in fitted_values.items():
        assert loaded.plant_parameters[name] == value
    assert loaded.plant_parameters["omega_v"] != 0  # the realistic_valve set beneath it
    assert simulate(loaded).ok


def test_the_summary_fits_one_screen(tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["fit", str(EXAMPLE / "multisine.toml"), "--data",
                   str(first_seconds("multisine", 2.0, tmp_path)), "--parameters", "Kv,k_stop",
                   "--set", "stop_time=2.0", "--no-plots", "-o", str(tmp_path / "o")])
    text = capsys.readouterr().out
    lines = text.strip().splitlines()
    assert status == 0 and len(lines) <= 24 and max(map(len, lines)) <= 200
    assert lines[0].startswith("ehss fit: 2 parameters, 1 experiment(s), ")
    row = next(line for line in lines if line.startswith("k_stop"))
    assert row.endswith("NOT DETERMINED")
    assert next(line for line in lines if line.startswith("Kv ")).endswith("determined")
    preset = (tmp_path / "o" / "fitted_fit_multisine.toml").read_text()
    assert "k_stop = " in preset and "NOT DETERMINED" in preset
    assert "\nk_stop" not in preset  # left out of the values


def test_two_experiments_are_fitted_together(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    first = first_seconds("multisine", 2.0, tmp_path)
    second = first_seconds("validate", 2.0, tmp_path)
    status = main(["fit", str(EXAMPLE / "multisine.toml"), "--data", str(first),
                   "--data", f"{EXAMPLE / 'validate.toml'}:{second}", "--parameters",
                   "Kv,B", "--set", "stop_time=2.0", "--no-plots", "--json",
                   "-o", str(tmp_path / "o")])
    data = json.loads(capsys.readouterr().out)
    assert status == 0
    assert [e["label"] for e in data["experiments"]] == ["multisine:multisine.csv",
                                                         "validate:validate.csv"]
    assert [e["scenario"] for e in data["experiments"]] == [
        str(EXAMPLE / "multisine.toml"), str(EXAMPLE / "validate.toml")]
    assert all(e["rms"]["x"] < e["rms_initial"]["x"] for e in data["experiments"])
    # the rig's Kv (1.6e-5 m/V) from 2 s of each experiment
    kv = data["parameters"]["Kv"]
    assert abs(kv["value"] - 1.6e-5) < 4 * kv["std"] and kv["determined"]


def test_the_same_data_twice_is_refused(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    data = first_seconds("multisine", 2.0, tmp_path)
    status = main(["fit", str(EXAMPLE / "multisine.toml"), "--data", str(data), "--data",
                   str(data), "--parameters", "Kv", "--set", "stop_time=2.0",
                   "-o", str(tmp_path / "o")])
    assert status == 2
    assert capsys.readouterr().err.strip() == f"ehss fit: error: --data {data}: given twice"


def test_a_measured_load_force_drives_the_plant(tmp_path: Path) -> None:
    from orchestration.apps.fit.experiment import ClosedLoop, load_experiment

    plain = first_seconds("multisine", 2.0, tmp_path)
    lines = plain.read_text().splitlines()
    loaded = [f"{lines[0]},F_ext"] + [f"{row},{150.0 if float(row.split(',')[0]) >= 1.0 else 0.0}"
                                      for row in lines[1:]]
    with_force = tmp_path / "force.csv"
    with_force.write_text("\n".join(loaded) + "\n")
    runs = []
    with ClosedLoop() as loop:
        for data in (plain, with_force):
            exp = load_experiment(EXAMPLE / "multisine.toml", data, ["stop_time=2.0"])
            runs.append((exp, loop.run(exp, {})))
    (exp0, free), (exp1, pushed) = runs
    assert exp0.scenario.forces == [] and exp1.scenario.forces[0]["type"] == "table"
    t = exp1.data.time
    assert np.array_equal(free["p1"][t < 1.0], pushed["p1"][t < 1.0])
    # 150 N against the cap side, held by about 150 N / A1 = 3 bar more load pressure
    late = t > 1.5
    d_load = (pushed["p1"] - 0.592 * pushed["p2"]) - (free["p1"] - 0.592 * free["p2"])
    assert 1.5e5 < float(np.mean(d_load[late])) < 4.5e5


def test_the_readme_command_names_the_shipped_example() -> None:
    import shlex

    from orchestration.cli.main import make_parser

    readme = (ROOT / "README.md").read_text()
    (line,) = [row for row in readme.splitlines() if row.startswith("ehss fit scenarios/")]
    args = make_parser().parse_args(shlex.split(line)[1:])
    assert args.func.__module__ == "orchestration.cli.commands.fit"
    paths = [args.scenario, *(p for item in args.data + args.validate
                              for p in item.split(":"))]
    assert all((ROOT / p).is_file() for p in map(str, paths)), paths
    assert args.parameters == "beta_e,Kv,F_c,B" and args.validate
