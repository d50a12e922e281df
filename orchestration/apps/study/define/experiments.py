"""What the study compares: its laws, its plant sets and the paper's two experiments.

The laws are every law of the controller's registry (the paper's three, in registry
order); the plant sets are defined in :mod:`.plants`; each experiment is a shipped
scenario file (Section 4.2: the sinusoid without load, and with the tension spring).
"""

from __future__ import annotations

from pathlib import Path

from orchestration.resources import scenario_file
from orchestration.scenario import CONTROLLER_ALGORITHMS

#: The laws the study compares: every law of the controller's registry (the paper's three).
CONTROLLERS: tuple[str, ...] = tuple(CONTROLLER_ALGORITHMS)
#: The study's plant sets (:data:`orchestration.apps.study.define.plants.PLANT_SETS`).
PARAM_SETS: tuple[str, ...] = ("paper", "realistic")
EXPERIMENTS: tuple[str, ...] = ("no_load", "spring")
EXPERIMENT_TITLES = {"no_load": "without load", "spring": "with the tension spring"}
#: Scenario file of each experiment of the paper study (Section 4.2).
EXPERIMENT_SCENARIOS = {"no_load": "paper_no_load.toml", "spring": "paper_spring.toml"}


def scenario_path(experiment: str) -> Path:
    """The scenario file of ``experiment`` (``no_load`` or ``spring``)."""
    return scenario_file(EXPERIMENT_SCENARIOS[experiment])
