"""The master calls fmi2Terminate only on an initialised instance: FMI 2.0 (4.2.4) allows
it after fmi2ExitInitializationMode, not in the Instantiated state an instance is left in
when another component's initialisation failed first (the native FMUs refuse that call
with an "illegal call sequence" error in their log)."""

from __future__ import annotations

from pathlib import Path

from orchestration.master.fmi import extract_for_loading, open_instance
from orchestration.master.model_description import read_fmu_info
from orchestration.resources import fmu_file


def plant_instance(tmp_path: Path):
    problems: list[str] = []
    info = read_fmu_info(fmu_file("EhssPlantNative.fmu"), problems, "plant", binaries=True)
    assert info is not None, problems
    unzip = extract_for_loading(info.path, tmp_path / "plant")
    return open_instance("plant", info, unzip)


def test_an_instance_left_before_initialisation_is_not_terminated(tmp_path: Path) -> None:
    inst = plant_instance(tmp_path)
    try:
        inst.setup_experiment(0.0, 1.0)
        inst.terminate()  # the run's cleanup after another component failed to initialise
        assert not [m for m in inst.messages if "illegal call sequence" in m], inst.messages
        inst.reset()  # the instance is still usable for the next run
        inst.setup_experiment(0.0, 1.0)
        inst.enter_initialization()
        inst.exit_initialization()
    finally:
        inst.free()
    assert not [m for m in inst.messages if "illegal call sequence" in m], inst.messages


def test_an_initialised_instance_is_terminated_once(tmp_path: Path) -> None:
    inst = plant_instance(tmp_path)
    try:
        inst.setup_experiment(0.0, 1.0)
        inst.enter_initialization()
        inst.exit_initialization()
        assert inst.initialised
        inst.terminate()
        assert not inst.initialised
        inst.terminate()  # a second cleanup call sends nothing
    finally:
        inst.free()
    assert not [m for m in inst.messages if "illegal call sequence" in m], inst.messages
