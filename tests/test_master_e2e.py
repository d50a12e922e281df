"""The shipped scenarios through the project's real FMUs, with each of the three laws.

Short horizons keep this fast: every scenario for 1 s with asmc, smc and pid, and the
paper scenario long enough (4 s, one period) to check the ASMC acceptance criterion.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestration.api import FAILED, PASSED, ScenarioRunner, simulate
from orchestration.cli import main

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"
SHIPPED = sorted(SCENARIO_DIR.glob("*.toml"))


@pytest.fixture(scope="module")
def runner():
    with ScenarioRunner() as shared:
        yield shared


def run(runner: ScenarioRunner, scenario: Path, overrides: dict):
    """One run of ``scenario`` with ``overrides`` on the shared FMU instances."""
    return simulate(scenario, overrides=overrides, runner=runner)


def fmus(plant: Path, ctrl: Path) -> dict:
    """The FMUs under test; no acceptance rules (their windows outlast these short runs)."""
    return {"fmus.plant": str(plant), "fmus.controller": str(ctrl), "acceptance": []}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scenario_is_stable_with_every_law(path, runner, plant_fmu_path,
                                                   controller_fmu_path):
    for law in ("asmc", "smc", "pid"):
        result = run(runner, path, {**fmus(plant_fmu_path, controller_fmu_path),
                                   "stop_time": 1.0, "controller.algorithm": law})
        assert result.status != FAILED, f"{law}: {result.message}"
        frame = result.frame
        assert len(frame) == 1001 and frame["time"].iloc[-1] == 1.0
        assert np.isfinite(frame.to_numpy()).all()
        assert result.metrics["max_abs_e"] < 0.01, law  # within 10 mm: no divergence
        for p in ("plant.p1", "plant.p2"):
            # a decelerating trapped chamber may exceed ps a little (PID on the multisine
            # peaks at 1.1 ps); beyond 1.5 ps would mean a numerical or wiring fault
            assert frame[p].min() >= 0.0 and frame[p].max() <= 1.5 * 4.0e6, (law, p)
        # every shipped scenario starts on its trajectory (no initial jump of the error)
        assert abs(frame["controller.x_ref"].iloc[0] - frame["plant.x"].iloc[0]) < 1e-3


def test_paper_asmc_meets_its_acceptance(runner, plant_fmu_path, controller_fmu_path):
    over = {**fmus(plant_fmu_path, controller_fmu_path), "stop_time": 4.0}
    del over["acceptance"]
    result = run(runner, SCENARIO_DIR / "paper_no_load.toml", over)
    assert result.status == PASSED, result.metrics["acceptance"]
    assert len(result.metrics["acceptance"]) == 4
    assert result.metrics["max_abs_e_after_transient"] < 1.5e-3
    assert {"final_phi2_hat", "final_phi4_hat"} <= set(result.metrics)
    assert result.run_info["fmus"]["plant"]["model_identifier"] == "EhssPlant"


def test_jacobi_delays_the_command_by_one_step(runner, plant_fmu_path, controller_fmu_path):
    over = {**fmus(plant_fmu_path, controller_fmu_path), "stop_time": 0.5}
    gs = run(runner, SCENARIO_DIR / "paper_no_load.toml", over)
    jac = run(runner, SCENARIO_DIR / "paper_no_load.toml", {**over, "algorithm": "jacobi"})
    assert gs.status != FAILED and jac.status != FAILED
    assert not np.array_equal(gs.frame["plant.x"], jac.frame["plant.x"])
    assert jac.metrics["max_abs_e"] < 0.01


def test_compare_on_the_real_fmus(tmp_path, plant_fmu_path, controller_fmu_path, capsys):
    out = tmp_path / "cmp"
    argv = ["compare", str(SCENARIO_DIR / "paper_spring.toml"), "-o", str(out), "--quiet",
            "--set", "stop_time=0.5", "--set", "acceptance=[]",
            "--set", f'fmus.plant="{plant_fmu_path}"',
            "--set", f'fmus.controller="{controller_fmu_path}"']
    assert main(argv) == 0
    for law in ("asmc", "smc", "pid"):
        assert (out / law / "results.parquet").is_file()
        assert (out / law / "estimates.png").is_file()
    assert (out / "comparison.csv").is_file() and (out / "compare_tracking.png").is_file()


def test_vendor_plant_swaps_in_by_name_map_alone(tmp_path, runner, plant_fmu_path,
                                                 controller_fmu_path):
    """The native plant under vendor names (plant_fmu/c) replaces the project's."""
    from plant_fmu.build import VENDOR_NAMES, build_native_fmu

    vendor = build_native_fmu(tmp_path, vendor=True)
    over = {**fmus(plant_fmu_path, controller_fmu_path), "stop_time": 1.0}
    ours = run(runner, SCENARIO_DIR / "multisine.toml", over)
    theirs = run(runner, SCENARIO_DIR / "multisine.toml", {
        **over, "fmus.plant": str(vendor), "fmus.plant_name_map": dict(VENDOR_NAMES)})
    assert theirs.status != FAILED, theirs.message
    assert theirs.run_info["fmus"]["plant"]["model_identifier"] == "AcmeServoCylinder"
    assert list(theirs.frame.columns) == list(ours.frame.columns)
    # same physics in C: the trajectories agree to well below the tracking error
    assert np.max(np.abs(theirs.frame["plant.x"] - ours.frame["plant.x"])) < 1e-5


def test_project_fmus_pass_validation_and_record_every_output(runner, plant_fmu_path,
                                                               controller_fmu_path, capsys):
    from orchestration.scenario.project_models import project_contracts

    outputs = {fmu: [n for n, causality in names.items() if causality == "output"]
               for fmu, names in project_contracts().items()}

    assert main(["validate", str(plant_fmu_path), str(controller_fmu_path)]) == 0
    assert capsys.readouterr().out.count(": OK") == 2
    result = run(runner, SCENARIO_DIR / "paper_spring.toml",
                        {**fmus(plant_fmu_path, controller_fmu_path), "stop_time": 0.2})
    columns = set(result.frame.columns)
    assert {f"plant.{v}" for v in outputs["EhssPlant"]} <= columns
    assert {f"controller.{v}" for v in outputs["EhssController"]} <= columns
    assert result.frame["plant.F_spring"].iloc[-1] > 100.0  # preload + 10 N/mm * 35 mm


def test_both_rk4_cores_give_the_same_run(runner, plant_fmu_path, controller_fmu_path):
    """plant.rk4_core chooses EhssPlant's RK4 core: the recorded runs are identical."""
    over = {**fmus(plant_fmu_path, controller_fmu_path), "stop_time": 0.5}
    runs = {core: run(runner, SCENARIO_DIR / "paper_spring.toml",
                             {**over, "plant.rk4_core": core})
            for core in ("python", "native")}
    assert all(r.status != FAILED for r in runs.values())
    assert runs["python"].frame.equals(runs["native"].frame)
