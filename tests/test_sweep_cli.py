"""``ehss sweep`` bad input: one line naming the file and the key, exit status 2, no run."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestration.cli import main
from support.scenarios import sine_scenario

SWEEP = """
[sweep]
scenario = "base.toml"
controllers = ["asmc"]
samples = 2
[parameters."{key}"]
distribution = "uniform"
low = {low}
high = {high}
"""


def write(tmp_path: Path, plant: Path, controller: Path, key: str, low: float = 1.0,
          high: float = 2.0) -> Path:
    (tmp_path / "base.toml").write_text(sine_scenario("cli_base", 0.1,
                                                      fmus=(plant, controller)))
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP.format(key=key, low=low, high=high))
    return path


@pytest.mark.parametrize(("key", "low", "high", "expected"), [
    ("controller.asmc.parameters.not_a_gain", 1.0, 2.0, "not_a_gain"),
    ("plant.parameters.m", -2.0, -1.0, "plant.parameters.m"),
    ("stop_tme", 1.0, 2.0, "stop_tme"),
])
def test_variants_the_master_rejects_stop_before_any_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], plant_fmu_path: Path,
        controller_fmu_path: Path, key: str, low: float, high: float, expected: str) -> None:
    sweep = write(tmp_path, plant_fmu_path, controller_fmu_path, key, low, high)
    status = main(["sweep", str(sweep), "-o", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"ehss sweep: error: {sweep.resolve()}: run "), err
    assert expected in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("args", "expected"), [
    (["--scheduler", "localhost"], "--scheduler: expected tcp://HOST:PORT"),
    (["--workers", "0"], "--workers: expected an integer >= 1"),
    (["--retry-failed"], "--retry-failed: only together with --resume"),
])
def test_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str], plant_fmu_path: Path,
                     controller_fmu_path: Path, args: list[str], expected: str) -> None:
    sweep = write(tmp_path, plant_fmu_path, controller_fmu_path, "plant.parameters.m", 3.5, 4.5)
    status = main(["sweep", str(sweep), "-o", str(tmp_path / "out"), "--quiet", *args])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and expected in err, err


def test_missing_sweep_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["sweep", str(tmp_path / "nope.toml"), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert status == 2 and err.endswith("nope.toml: file not found"), err


def test_output_below_a_file_stops_before_any_run(tmp_path, capsys, plant_fmu_path,
                                                  controller_fmu_path) -> None:
    sweep = write(tmp_path, plant_fmu_path, controller_fmu_path, "plant.parameters.m", 3.5, 4.5)
    (tmp_path / "file").write_text("x")
    status = main(["sweep", str(sweep), "-o", str(tmp_path / "file" / "out"), "--quiet"])
    assert status == 2 and "is a file" in capsys.readouterr().err


def test_runs_that_fail_acceptance_exit_1_and_name_the_rule(
        tmp_path, capsys, plant_fmu_path, controller_fmu_path) -> None:
    sweep = write(tmp_path, plant_fmu_path, controller_fmu_path, "plant.parameters.m", 3.5, 4.5)
    base = tmp_path / "base.toml"
    base.write_text(base.read_text() + '[[acceptance]]\nname = "impossible"\n'
                                       'signal = "controller.e"\nmax_abs = 1e-12\n')
    status = main(["sweep", str(sweep), "-o", str(tmp_path / "out"), "--quiet",
                   "--workers", "1"])
    err = capsys.readouterr().err
    assert status == 1
    assert "2 successful runs failed acceptance rules: impossible (asmc: 2)" in err
