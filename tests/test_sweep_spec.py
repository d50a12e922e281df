"""Sweep file validation: good files load, every bad one names the file and the key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from orchestration.apps.sweep.spec import load_sweep
from orchestration.errors import UserInputError

GOOD = """
[sweep]
name = "demo"
scenario = "base.toml"
controllers = ["asmc", "pid"]
samples = 4
seed = 7
sampling = "latin_hypercube"
set = { stop_time = 0.5, "plant.parameters.rho" = 870.0 }

[parameters."plant.parameters.beta_e"]
distribution = "uniform"
low = 6e8
high = 1e9

[parameters.plant.parameters.m]
distribution = "normal"
mean = 4.0
std = 0.4
min = 3.0

[parameters."plant.parameters.Ci"]
distribution = "lognormal"
median = 5e-13
sigma = 0.5
max = 5e-12

[parameters."sensors.seed"]
values = [1, 2, 3]

[parameters."controller.asmc.parameters.eta"]
start = 0.5
stop = 1.5
num = 3

[summary]
rank_by = "rms_e"
worst = 3
"""


def write(tmp_path: Path, text: str) -> Path:
    (tmp_path / "base.toml").write_text('name = "base"\n')
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


def test_good_file_loads_with_every_kind_of_parameter(tmp_path: Path) -> None:
    spec = load_sweep(write(tmp_path, GOOD))
    assert spec.name == "demo"
    assert spec.scenario == (tmp_path / "base.toml").resolve()
    assert spec.controllers == ("asmc", "pid")
    assert spec.fixed == {"stop_time": 0.5, "plant.parameters.rho": 870.0}
    assert [a.name for a in spec.grid] == ["sensors.seed", "controller.asmc.parameters.eta"]
    assert spec.grid[1].values == (0.5, 1.0, 1.5)
    by_name = {r.name: r for r in spec.random}
    # the nested TOML form [parameters.plant.parameters.m] gives the same dotted key
    assert set(by_name) == {"plant.parameters.beta_e", "plant.parameters.m",
                            "plant.parameters.Ci"}
    m = by_name["plant.parameters.m"]
    assert (m.distribution, m.a, m.b, m.lower, m.upper) == ("normal", 4.0, 0.4, 3.0, math.inf)
    ci = by_name["plant.parameters.Ci"]
    assert (ci.lower, ci.upper) == (0.0, 5e-12)
    assert spec.run_count == 3 * 3 * 4 * 2
    assert spec.summary.rank_by == "rms_e" and spec.summary.worst == 3


@pytest.mark.parametrize(("edit", "key", "expected"), [
    (('samples = 4', 'samples = 0'), "sweep.samples", "an integer in [1, 1000000]"),
    (('samples = 4', 'samples = "4"'), "sweep.samples", "an integer in [1, 1000000]"),
    (('sampling = "latin_hypercube"', 'sampling = "sobol"'), "sweep.sampling",
     "one of 'random', 'latin_hypercube'"),
    (('seed = 7', 'sede = 7'), "sweep.sede", "did you mean 'sweep.seed'"),
    (('scenario = "base.toml"', 'scenario = "missing.toml"'), "sweep.scenario",
     "existing scenario file"),
    (('controllers = ["asmc", "pid"]', 'controllers = ["asmc", "asmc"]'),
     "sweep.controllers", "without repeats"),
    (('high = 1e9', 'high = 5e8'), 'parameters."plant.parameters.beta_e".high',
     "greater than low"),
    (('std = 0.4', 'std = -0.4'), 'parameters."plant.parameters.m".std', "a number > 0"),
    (('distribution = "uniform"', 'distribution = "beta"'),
     'parameters."plant.parameters.beta_e".distribution',
     "one of 'uniform', 'normal', 'lognormal'"),
    (('median = 5e-13', 'median = 5e-13\nmean = 1.0'),
     'parameters."plant.parameters.Ci".mean', "unknown key"),
    (('max = 5e-12', 'max = -1.0'), 'parameters."plant.parameters.Ci".max',
     "greater than min"),
    # bounds 25 standard deviations from the mean: nothing to draw (a traceback before)
    (('mean = 4.0', 'mean = -6.0'), 'parameters."plant.parameters.m"',
     "no probability mass in [3.0, inf]"),
    # a required key missing or of the wrong type (a traceback of the random variable)
    (('high = 1e9', ''), 'parameters."plant.parameters.beta_e".high', "missing key"),
    (('mean = 4.0', ''), 'parameters."plant.parameters.m".mean', "missing key"),
    (('min = 3.0', 'min = "3"'), 'parameters."plant.parameters.m".min', "a number"),
    (('sigma = 0.5', 'sigma = [0.5]'), 'parameters."plant.parameters.Ci".sigma', "a number"),
    (('values = [1, 2, 3]', 'values = []'), 'parameters."sensors.seed".values',
     "with at least 1 item"),
    (('values = [1, 2, 3]', 'values = [1, 2, 2]'), 'parameters."sensors.seed".values',
     "without repeats"),
    (('num = 3', 'num = 1'), 'parameters."controller.asmc.parameters.eta".num',
     "an integer in [2, 1000000]"),
    (('rank_by = "rms_e"', 'rank_by = 3'), "summary.rank_by", "a string"),
    (('[summary]', '[sumary]'), "sumary", "did you mean 'summary'"),
    (('set = { stop_time = 0.5, "plant.parameters.rho" = 870.0 }',
      'set = { "sensors.seed" = 1 }'), 'parameters."sensors.seed"', "not also fixed"),
])
def test_bad_values_name_file_key_and_expectation(tmp_path: Path, edit: tuple[str, str],
                                                  key: str, expected: str) -> None:
    old, new = edit
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(UserInputError) as info:
        load_sweep(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path.resolve())), message
    assert key in message, message
    assert expected in message, message


def test_pure_grid_needs_no_samples_and_rejects_them(tmp_path: Path) -> None:
    grid = ('[sweep]\nscenario = "base.toml"\n'
            '[parameters."sensors.seed"]\nvalues = [1, 2]\n')
    spec = load_sweep(write(tmp_path, grid))
    assert spec.samples == 1 and spec.run_count == 2 and spec.controllers == ()
    with pytest.raises(UserInputError, match="sweep.samples': expected no 'samples'"):
        load_sweep(write(tmp_path, grid.replace("[parameters", "samples = 3\n[parameters")))


def test_missing_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(UserInputError, match="nope.toml: file not found"):
        load_sweep(tmp_path / "nope.toml")
    path = write(tmp_path, "[sweep\nscenario = 1")
    with pytest.raises(UserInputError, match="malformed TOML"):
        load_sweep(path)
    path = write(tmp_path, "[parameters.x]\nvalues = [1]\n")
    with pytest.raises(UserInputError, match="missing key 'sweep': expected a table"):
        load_sweep(path)
