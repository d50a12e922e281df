"""Scenario files: schema validation, overrides, presets, the exact step count."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestration.errors import UserInputError
from orchestration.scenario import (
    CONTROLLER_ALGORITHMS,
    build_system,
    load_scenario,
    parse_override,
)

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
SHIPPED = sorted(SCENARIO_DIR.glob("*.toml"))

MINIMAL = {
    "name": "t", "stop_time": 1.0,
    "controller": {"algorithm": "pid"},
    "trajectory": {"type": "sine", "offset": 0.03, "amplitude": 0.01, "frequency": 1.0},
}


def problems(source, overrides=None) -> str:
    with pytest.raises(UserInputError) as exc:
        load_scenario(source, overrides)
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_required_scenarios_are_shipped():
    names = {p.stem for p in SHIPPED}
    assert {"paper_no_load", "paper_spring", "point_to_point", "multisine"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
@pytest.mark.parametrize("law", list(CONTROLLER_ALGORITHMS))
def test_shipped_scenarios_resolve_for_every_law(path, law):
    scenario = load_scenario(path, {"controller.algorithm": law})
    assert scenario.controller_parameters["algorithm"] == CONTROLLER_ALGORITHMS[law]
    assert scenario.n_steps * scenario.step == pytest.approx(scenario.stop_time)
    assert scenario.plant_parameters, "shipped scenarios name a plant parameter set"
    assert len(scenario.controller_parameters) > 4, "gains come from the preset"
    system = build_system(scenario)
    assert system.stepping_order() == ["controller", "plant"]


def test_paper_scenarios_follow_section_4_2():
    s = load_scenario(SCENARIO_DIR / "paper_no_load.toml")
    assert s.trajectory == {"type": "sine", "offset": 0.035, "amplitude": 0.025,
                            "frequency": 0.25, "phase": 0.0}
    assert s.stop_time >= 12.0  # at least three periods of 4 s
    spring = load_scenario(SCENARIO_DIR / "paper_spring.toml").plant_parameters
    assert spring["k_spring"] > 0 and spring["F_spring0"] > 0


def test_exact_step_count_and_bad_divisor():
    s = load_scenario(MINIMAL, {"stop_time": 10.0, "step": 0.001})
    assert (s.n_steps, s.step_num, s.step_den) == (10_000, 1, 1000)
    text = problems(MINIMAL, {"stop_time": 1.0, "step": 0.003})
    assert "key 'step'" in text and "does not divide stop_time" in text


def test_unknown_key_suggests_the_nearest(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('name = "x"\nstop_time = 1.0\n[controller]\nalgorithm = "pid"\n'
                    '[trajectory]\ntype = "sine"\noffset = 0.0\namplitud = 0.01\n'
                    'frequency = 1.0\n')
    text = problems(path)
    assert text.startswith(str(path))
    assert "unknown key 'trajectory.amplitud' (did you mean 'trajectory.amplitude'?)" in text
    assert "missing key 'trajectory.amplitude'" in text


def test_every_problem_is_reported_with_its_key():
    bad = {**MINIMAL, "stop_time": "long", "algorithm": "jakobi",
           "controller": {"algorithm": "asmc", "parameters": {"c1": "big"}}}
    text = problems(bad)
    assert "key 'stop_time': expected a number > 0, got 'long'" in text
    assert "key 'algorithm'" in text and "did you mean 'jacobi'" in text
    assert "key 'controller.parameters.c1'" in text


def test_malformed_and_missing_files(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("name = \n")
    assert "malformed TOML" in problems(broken)
    assert "file not found" in problems(tmp_path / "nope.toml")


def test_overrides_parse_toml_values_and_apply_before_validation():
    assert parse_override("plant.parameters.ps=5e6") == ("plant.parameters.ps", 5e6)
    assert parse_override('controller.algorithm="smc"') == ("controller.algorithm", "smc")
    assert parse_override("controller.algorithm=smc") == ("controller.algorithm", "smc")
    assert parse_override("trajectory.amplitudes=[0.1, 0.2]")[1] == [0.1, 0.2]
    s = load_scenario(MINIMAL, ["controller.parameters.Kp=12.5", "step=0.002"])
    assert s.controller_parameters["Kp"] == 12.5 and s.n_steps == 500
    with pytest.raises(UserInputError, match="KEY=VALUE"):
        parse_override("novalue")
    assert "did you mean 'stop_time'" in problems(MINIMAL, {"stop_tme": 2.0})


def test_presets_merge_under_inline_gains(tmp_path):
    (tmp_path / "presets").mkdir()
    (tmp_path / "presets" / "mine.toml").write_text(
        'algorithm = "pid"\n[parameters]\nKp = 3.0\nKi = 1.0\n')
    data = {**MINIMAL, "controller": {"algorithm": "pid", "parameters": {"Ts": 0.001},
                                      "pid": {"preset": "mine", "parameters": {"Ki": 2.0}}}}
    s = load_scenario(data, base_dir=tmp_path)
    assert s.controller_parameters == {"Kp": 3.0, "Ki": 2.0, "Ts": 0.001, "algorithm": 3}
    data["controller"]["pid"]["preset"] = "absent"
    assert "no preset 'absent'" in problems_with_base(data, tmp_path)
    data["controller"]["algorithm"] = "smc"
    data["controller"]["smc"] = {"preset": "mine"}
    mine = tmp_path / "presets" / "mine.toml"
    assert f"preset 'mine' ({mine}) is for pid" in problems_with_base(data, tmp_path)
    # a folder named like a preset is no preset, and not listed as one
    (tmp_path / "presets" / "dir.toml").mkdir()
    data["controller"]["smc"] = {"preset": "dir"}
    message = problems_with_base(data, tmp_path)
    assert "no preset 'dir' (known: mine, paper_asmc" in message, message


def problems_with_base(data, base) -> str:
    with pytest.raises(UserInputError) as exc:
        load_scenario(data, base_dir=base)
    return str(exc.value)


def test_plant_parameter_set_is_validated_by_the_plant():
    data = {**MINIMAL, "plant": {"parameter_set": "paper", "parameters": {"ps": -1.0}}}
    assert "plant.parameters.ps" in problems(data)
    data["plant"] = {"parameter_set": "papr"}
    assert "key 'plant.parameter_set'" in problems(data)


def test_spring_sensors_and_acceptance_filter():
    data = {**MINIMAL, "controller": {"algorithm": "smc"},
            "disturbance": {"spring": {"stiffness": 1e4, "preload": 50.0, "t_on": 0.5}},
            "sensors": {"x_res": 1e-5, "seed": 7},
            "acceptance": [{"signal": "controller.e", "max_abs": 1e-3,
                            "controllers": ["asmc"]},
                           {"metric": "rms_e", "max": 1e-3}]}
    s = load_scenario(data)
    assert s.plant_parameters == {"k_spring": 1e4, "F_spring0": 50.0, "t_spring_on": 0.5,
                                  "x_res": 1e-5, "seed": 7,
                                  "x0": 0.03}  # unset: the trajectory's x_d(0)
    assert [r.get("metric") for r in s.acceptance] == ["rms_e"]
    bad = {**data, "acceptance": [{"signal": "controller.e", "metric": "rms_e",
                                   "max": 1.0}]}
    assert "exactly one of signal, metric" in problems(bad)


def test_plant_rk4_core_maps_to_the_fmu_integer():
    for name, value in (("auto", 0), ("python", 1), ("native", 2)):
        s = load_scenario({**MINIMAL, "plant": {"parameter_set": "paper", "rk4_core": name}})
        assert s.plant_parameters["rk4_core"] == value
        assert build_system(s).components["plant"].parameters["rk4_core"] == value
    assert "rk4_core" not in load_scenario(MINIMAL).plant_parameters  # the FMU's default
    text = problems({**MINIMAL, "plant": {"rk4_core": "fast"}})
    assert "key 'plant.rk4_core'" in text and "'native'" in text and "'fast'" in text
