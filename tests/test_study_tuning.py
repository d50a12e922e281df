"""The tuning's coordinates, cost and search; one small tuning through the FMUs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.study.presets import tune_to_preset
from orchestration.apps.study.run_metrics import compute_run_metrics
from orchestration.apps.study.simulate import StudySession, load_preset, scenario_path
from orchestration.apps.study.tuning import (
    CHATTER_CAP,
    FAILED_COST,
    PAPER_VEL_PER_VOLT,
    SPACES,
    W_CHATTER,
    W_SAT,
    Scales,
    coordinates_from_gains,
    default_start,
    gains_from_coordinates,
    reference_gammas,
    tune,
    tuning_cost,
)
from orchestration.scenario import load_scenario

PAPER_NOMINAL = (0.0, 0.7440537574151553, 8.171924848052229e-06, 5.163852418828192e-07)
SCALES = Scales(vel_per_volt=PAPER_VEL_PER_VOLT, nominal=PAPER_NOMINAL)


@pytest.mark.parametrize("controller", ["pid", "smc", "asmc"])
def test_coordinates_round_trip(controller: str) -> None:
    coords = {c.name: math.sqrt(c.low * c.high) for c in SPACES[controller]}
    gains = gains_from_coordinates(controller, coords, SCALES)
    back = coordinates_from_gains(controller, gains, SCALES)
    assert back == pytest.approx(coords, rel=1e-12)


def test_default_start_reproduces_the_fmu_defaults() -> None:
    from controller_fmu.controller import ControllerConfig

    cfg = ControllerConfig()
    gains = gains_from_coordinates("asmc", default_start("asmc"), SCALES)
    for name, value in gains.items():
        assert value == pytest.approx(getattr(cfg, name), rel=1e-9, abs=1e-30), name
    pid = gains_from_coordinates("pid", default_start("pid"), SCALES)
    assert pid == pytest.approx({"Kp": cfg.Kp, "Ki": cfg.Ki, "Kd": cfg.Kd}, rel=1e-9)


def test_reference_gammas_scale_with_the_nominal_coefficients() -> None:
    base = reference_gammas(PAPER_NOMINAL)
    scaled = reference_gammas(tuple(50.0 * p for p in PAPER_NOMINAL))
    assert base[0] == scaled[0] == 0.0
    for b, s in zip(base[1:], scaled[1:], strict=True):
        assert s == pytest.approx(50.0 * b, rel=1e-12)


def test_cost_terms() -> None:
    m = {"rms_e_after": 0.5e-3, "sat_fraction": 0.0, "chattering_ratio": 1.5}
    assert tuning_cost(m) == pytest.approx(0.5)
    assert tuning_cost({**m, "sat_fraction": 0.1}) == pytest.approx(0.5 + 0.1 * W_SAT)
    assert tuning_cost({**m, "chattering_ratio": 12.0}) == pytest.approx(0.5 + 10 * W_CHATTER)
    assert tuning_cost({**m, "chattering_ratio": 1e9}) == pytest.approx(
        0.5 + CHATTER_CAP * W_CHATTER)
    assert tuning_cost({**m, "rms_e_after": float("nan")}) == FAILED_COST


def test_search_finds_a_known_optimum_with_the_stated_budget() -> None:
    """A synthetic 'plant' whose RMS error is a bowl in log(omega_c) with its floor at 40."""
    t = np.arange(0, 3001) * 1e-3
    calls: list[dict] = []

    def evaluate(gains):
        calls.append(dict(gains))
        wc = gains["Kp"] * PAPER_VEL_PER_VOLT
        amp = 1e-3 * (0.1 + math.log(wc / 40.0) ** 2)
        x_ref = np.sin(t)
        if wc > 150:
            return None  # "unstable"
        return {"t": t, "x": x_ref + amp * math.sqrt(2) * np.sin(2 * np.pi * t),
                "x_ref": x_ref, "u": 0.01 * np.cos(t)}

    res = tune("pid", evaluate, SCALES, u_max=10.0, t_transient=1.0, seed=3,
               population=8, generations=5)
    assert res.evaluations == len(calls) == 8 * 6
    assert res.coordinates["omega_c"] == pytest.approx(40.0, rel=0.15)
    assert res.cost == pytest.approx(min(res.history))
    assert res.cost < 0.13
    failed = [g["Kp"] * PAPER_VEL_PER_VOLT > 150 for g in calls]
    assert any(failed)  # the search visited the "unstable" corner ...
    assert [h == FAILED_COST for h in res.history] == failed  # ... and priced it as failed
    again = tune("pid", evaluate, SCALES, u_max=10.0, t_transient=1.0, seed=3,
                 population=8, generations=5)
    assert again.history == res.history  # seeded: the same search twice


def test_tuning_through_the_fmus_writes_a_preset_the_master_loads(
        tmp_path: Path, plant_fmu_path: Path, controller_fmu_path: Path) -> None:
    preset_dir = tmp_path / "presets"
    with StudySession(plant_fmu_path.parent) as session:
        res, path = tune_to_preset(session, scenario_path("no_load"), "smc", name="t_smc",
                                   param_set="paper", horizon=1.5, population=5,
                                   generations=0, preset_dir=preset_dir)
        assert res.evaluations == 5
        start_cost = res.history[0]  # the first initial point is the FMU defaults
        assert res.cost <= start_cost
        # the saved gains reproduce the saved cost on the same (reused) FMU instances
        sc = session.scenario("no_load", "paper", "smc", 1.5)
        out = session.run(sc, load_preset("t_smc", preset_dir)["parameters"])
        m = compute_run_metrics(out.series, u_max=10.0, t_transient=1.0)
        assert tuning_cost(m) == pytest.approx(res.cost, rel=1e-12)
    # the header says what wrote the preset, never when
    header = path.read_text().splitlines()
    assert header[0] == "# Written by `ehss tune`."
    assert header[1].startswith("# Cost J = ") and header[2] == "# Record: t_smc.tuning.json"
    record = json.loads((preset_dir / "t_smc.tuning.json").read_text())
    assert record["tuned_parameters"] == sorted(res.gains)
    assert record["cost"] == res.cost
    raw = {"name": "check", "stop_time": 1.0, "controller": {"algorithm": "smc",
                                                            "smc": {"preset": "t_smc"}},
           "trajectory": {"type": "sine", "offset": 0.035, "amplitude": 0.025,
                          "frequency": 0.25}}
    sc = load_scenario(raw, base_dir=tmp_path)
    for k, v in res.gains.items():
        assert sc.controller_parameters[k] == v
    assert sc.controller_parameters["phi2_0"] == pytest.approx(PAPER_NOMINAL[1], rel=1e-9)
    assert path.name == "t_smc.toml"


def test_tuning_at_a_given_h_max_evaluates_every_run_there(
        tmp_path: Path, plant_fmu_path: Path, controller_fmu_path: Path) -> None:
    """``h_max`` reaches every tuning run: the preset's cost is reproduced exactly at that
    h_max and not at the plant's default; the record says which was used."""
    preset_dir = tmp_path / "presets"
    with StudySession(plant_fmu_path.parent) as session:
        res, _ = tune_to_preset(session, scenario_path("spring"), "asmc", name="t_asmc",
                                param_set="paper", horizon=1.3, population=5,
                                generations=0, preset_dir=preset_dir, h_max=2.5e-4)
        sc = session.scenario("spring", "paper", "asmc", 1.3)
        gains = load_preset("t_asmc", preset_dir)["parameters"]

        def cost(plant: dict | None) -> float:
            out = session.run(sc, gains, plant)
            return tuning_cost(compute_run_metrics(out.series, u_max=10.0, t_transient=1.0))

        assert cost({"h_max": 2.5e-4}) == res.cost
        assert cost(None) != res.cost
    record = json.loads((preset_dir / "t_asmc.tuning.json").read_text())
    assert record["plant_h_max_s"] == 2.5e-4
