"""Plant presets: ``[plant] preset = NAME`` names ``presets/NAME.toml`` beside the scenario
(then the shipped presets), a file with ``kind = "plant"``, an optional parameter set and
plant parameters; the values merge as parameter set, preset, then the scenario's own."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestration.errors import UserInputError
from orchestration.scenario import load_scenario
from orchestration.scenario.plant_presets import read_plant_preset, write_plant_preset
from plant_fmu.parameters import PARAMETER_SETS, PlantParameters

BASE = {"name": "rig", "stop_time": 0.01, "step": 0.001,
        "controller": {"algorithm": "pid", "pid": {"preset": "paper_pid"}},
        "trajectory": {"type": "sine", "offset": 0.035, "amplitude": 0.01,
                       "frequency": 1.0}}


def scenario(plant: dict) -> dict:
    return {**BASE, "plant": plant}


def write(tmp_path: Path, name: str, text: str) -> Path:
    folder = tmp_path / "presets"
    folder.mkdir(exist_ok=True)
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


def test_a_preset_merges_between_its_parameter_set_and_the_scenario(tmp_path: Path) -> None:
    write(tmp_path, "rig", 'kind = "plant"\ndescription = "our rig"\n'
                           'parameter_set = "realistic_valve"\n'
                           '[parameters]\nbeta_e = 7.0e8\nKv = 1.1e-3\n')
    loaded = load_scenario(scenario({"preset": "rig",
                                               "parameters": {"Kv": 1.2e-3}}),
                           base_dir=tmp_path)
    values = loaded.plant_parameters
    realistic = PARAMETER_SETS["realistic_valve"].as_dict()
    assert values["beta_e"] == 7.0e8  # the preset's
    assert values["Kv"] == 1.2e-3  # the scenario's, over the preset's
    assert values["omega_v"] == realistic["omega_v"] != PlantParameters().omega_v  # the set's
    sources = loaded.parameter_sources["plant"]
    assert sources["beta_e"] == (str(tmp_path / "presets" / "rig.toml"), "parameters.beta_e")
    assert sources["Kv"][1] == "plant.parameters.Kv"


def test_a_written_preset_reads_back(tmp_path: Path) -> None:
    path = write_plant_preset("fitted", "fitted to run 3", {"Kv": 1.1e-3, "F_c": 35.0},
                              ["written by a test"], tmp_path / "presets", "paper")
    preset = read_plant_preset(path)
    assert (preset.name, preset.parameter_set, preset.parameters) == (
        "fitted", "paper", {"Kv": 1.1e-3, "F_c": 35.0})
    loaded = load_scenario(scenario({"preset": "fitted"}), base_dir=tmp_path)
    assert loaded.plant_parameters["F_c"] == 35.0


def test_refusals_name_the_preset(tmp_path: Path) -> None:
    with pytest.raises(UserInputError, match=r"key 'plant.preset': no plant preset 'nope'"):
        load_scenario(scenario({"preset": "nope"}), base_dir=tmp_path)
    write(tmp_path, "gains", 'algorithm = "pid"\n[parameters]\nKp = 1.0\n')
    with pytest.raises(UserInputError, match=r"this is a controller preset, expected a plant "
                                             r"preset"):
        load_scenario(scenario({"preset": "gains"}), base_dir=tmp_path)
    path = write(tmp_path, "bad", 'kind = "plant"\n[parameters]\nKv = -1.0\n')
    with pytest.raises(UserInputError, match=rf"plant preset {path}: key 'parameters.Kv': "
                                             r".*Kv"):
        load_scenario(scenario({"preset": "bad"}), base_dir=tmp_path)
    write(tmp_path, "valve", 'kind = "plant"\nparameter_set = "realistic_valve"\n')
    with pytest.raises(UserInputError, match=r"key 'plant.parameter_set': 'paper', but plant "
                                             r"preset 'valve'"):
        load_scenario(scenario({"preset": "valve", "parameter_set": "paper"}),
                      base_dir=tmp_path)
