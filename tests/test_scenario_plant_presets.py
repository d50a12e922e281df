"""Plant presets: ``[plant] preset = NAME`` finds ``NAME.toml`` like a controller preset
(beside the scenario first), merges its values between the parameter set and the
scenario's own, and refuses what does not fit with the file and the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestration.errors import UserInputError
from orchestration.scenario import load_scenario
from orchestration.scenario.plant_presets import read_plant_preset, write_plant_preset
from plant_fmu.parameters import PARAMETER_SETS

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1]
BASE = (ROOT / "scenarios" / "point_to_point.toml").read_text()


def scenario(tmp_path: Path, plant: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(BASE.replace('[plant]\nparameter_set = "paper"', f"[plant]\n{plant}"))
    return path


def preset(tmp_path: Path, name: str = "rig", parameter_set: str | None = "realistic_valve",
           **values: float) -> Path:
    return write_plant_preset(name, "a test rig", values or {"B": 500.0, "beta_e": 7e8},
                              ["written by a test"], tmp_path / "presets", parameter_set)


def test_preset_values_sit_between_the_parameter_set_and_the_scenario(tmp_path: Path) -> None:
    preset(tmp_path)
    s = load_scenario(scenario(tmp_path, 'preset = "rig"\n[plant.parameters]\nB = 900.0'))
    realistic = PARAMETER_SETS["realistic_valve"]
    assert s.plant_parameters["Kv"] == realistic.Kv          # the preset's parameter set
    assert s.plant_parameters["beta_e"] == 7e8               # the preset
    assert s.plant_parameters["B"] == 900.0                  # the scenario over the preset
    assert s.parameter_sources["plant"]["beta_e"] == (str(tmp_path / "presets" / "rig.toml"),
                                                      "parameters.beta_e")


def test_the_written_preset_reads_back(tmp_path: Path) -> None:
    p = read_plant_preset(preset(tmp_path, F_c=12.5))
    assert (p.name, p.description, p.parameter_set, p.parameters) == (
        "rig", "a test rig", "realistic_valve", {"F_c": 12.5})
    assert p.path.read_text().startswith("# written by a test\n")


def test_an_unknown_preset_lists_the_known_ones(tmp_path: Path) -> None:
    preset(tmp_path, "known_rig")
    with pytest.raises(UserInputError, match=r"key 'plant.preset': no plant preset 'other' "
                                             r"\(known: known_rig\)"):
        load_scenario(scenario(tmp_path, 'preset = "other"'))


def test_a_parameter_set_other_than_the_presets_is_refused(tmp_path: Path) -> None:
    preset(tmp_path)
    with pytest.raises(UserInputError, match="completes 'realistic_valve'"):
        load_scenario(scenario(tmp_path, 'preset = "rig"\nparameter_set = "paper"'))


def test_a_refused_preset_value_names_the_preset_file(tmp_path: Path) -> None:
    path = preset(tmp_path, B=-1.0)
    with pytest.raises(UserInputError) as info:
        load_scenario(scenario(tmp_path, 'preset = "rig"'))
    assert f"plant preset {path}: key 'parameters.B'" in str(info.value)


def test_a_controller_preset_is_not_a_plant_preset(tmp_path: Path) -> None:
    folder = tmp_path / "presets"
    folder.mkdir()
    (folder / "gains.toml").write_text('algorithm = "pid"\n[parameters]\nKp = 1.0\n')
    with pytest.raises(UserInputError, match="this is a controller preset"):
        load_scenario(scenario(tmp_path, 'preset = "gains"'))


def test_a_preset_name_must_be_a_file_name(tmp_path: Path) -> None:
    with pytest.raises(UserInputError, match="expected a plain file name"):
        write_plant_preset("../x", "", {}, [], tmp_path)
