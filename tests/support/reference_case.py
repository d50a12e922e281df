"""The short closed-loop scenario the interop tests and benchmark run in every master.

ASMC with the paper's preset on the paper's plant, tracking 35 + 25 sin(pi t / 2) mm,
with a 50 N load step and the tension spring switched on, both at times off the 1 ms
grid (so accumulated time t += h in ecos and fmpy cannot move them by a step), and seeded
sensor noise (so the native plant's replica of CPython's generator is exercised).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orchestration.resources import SCENARIOS_DIR
from orchestration.scenario import Scenario, load_scenario

#: Components' variables compared between masters: (instance, variable).
TRACE = ("plant", "x")
#: The shared SSP package of the reference case (tests/conftest.py ``interop_package``):
#: its stop time, s, its communication step, s, and its number of steps.
PACKAGE_STOP, PACKAGE_STEP, PACKAGE_STEPS = 0.3, 1e-3, 300


def interop_dict(plant_fmu: Path, controller_fmu: Path, stop_time: float = 0.3,
                 algorithm: str = "jacobi",
                 plant_name_map: dict[str, str] | None = None) -> dict[str, Any]:
    """The scenario as a dict (the structure of a scenario TOML file)."""
    return {
        "name": "interop_reference",
        "description": "interop check: ASMC, sine, load step and spring off the grid",
        "stop_time": stop_time, "step": 0.001, "algorithm": algorithm,
        "controller": {"algorithm": "asmc",
                       "parameters": {"Ts": 0.001, "u_max": 10.0, "estimator": 0},
                       "asmc": {"preset": "paper_asmc"}},
        "plant": {"parameter_set": "paper"},
        "trajectory": {"type": "sine", "offset": 0.035, "amplitude": 0.025,
                       "frequency": 0.25, "phase": 0.0},
        "disturbance": {
            "spring": {"stiffness": 2000.0, "unstretched_position": 0.03, "preload": 0.0,
                       "t_on": 0.1505, "t_off": 1.0e9},
            "force": [{"type": "step", "value": 50.0, "t_on": 0.1005}]},
        "sensors": {"x_noise": 2.0e-6, "x_res": 1.0e-7, "seed": 7},
        "fmus": {"plant": str(plant_fmu), "controller": str(controller_fmu),
                 "plant_name_map": dict(plant_name_map or {})},
    }


def interop_scenario(plant_fmu: Path, controller_fmu: Path, stop_time: float = 0.3,
                     algorithm: str = "jacobi",
                     plant_name_map: dict[str, str] | None = None) -> Scenario:
    """The loaded scenario (presets resolved from the repository's ``scenarios/``)."""
    return load_scenario(interop_dict(plant_fmu, controller_fmu, stop_time, algorithm,
                                      plant_name_map), base_dir=SCENARIOS_DIR)
