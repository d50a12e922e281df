"""Scenarios: declarative TOML files, validated and turned into a system and its actions.

- :mod:`.schema`: the one schema engine (scenarios, presets and sweep files), and TOML
  reading;
- :mod:`.loader`: scenario files: overrides, validation, resolution into a
  :class:`Scenario`;
- :mod:`.presets`: named controller presets, read and written;
- :mod:`.project_models`: this project's FMUs as the master sees them (the closed loop,
  the driven reference inputs, the accept rules by model identifier, ``u_max``);
- :mod:`.plan`: a run planned and checked once (the master's system structure and
  the sampled inputs of a scenario), the scenario layer's half of ``api.prepare``;
- :mod:`.profiles`: the trajectory and force tables, from the master's registries.
"""

from orchestration.scenario.loader import (
    PATH_KEYS,
    Scenario,
    load_scenario,
    parse_override,
    scenario_schema,
)
from orchestration.scenario.plan import build_system, scenario_inputs
from orchestration.scenario.presets import CONTROLLER_ALGORITHMS
from orchestration.scenario.schema import read_toml

__all__ = ["CONTROLLER_ALGORITHMS", "PATH_KEYS", "Scenario", "build_system", "load_scenario",
           "parse_override", "read_toml", "scenario_inputs", "scenario_schema"]
