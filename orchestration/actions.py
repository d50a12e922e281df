"""Scenario actions: inputs driven over time, sampled on the time grid before the run.

The fourth of the master's separated parts. The trajectory (x_d and three derivatives) and
the external force profiles are evaluated once, vectorised, for every grid time t_k;
the stepping loop then copies row k into the FMU's input buffer at each step (one memmove,
no per-step evaluation or allocation). This is the documented choice of feeding the
controller's ``x_ref .. dddx_ref`` from the master rather than from a trajectory FMU: the
signals are exact closed forms at the communication points, and the sampled controller
reads them only there.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from orchestration import forces as force_profiles
from orchestration import trajectories as traj
from orchestration.errors import UserInputError
from orchestration.system import CONTROLLER, PLANT

REFERENCE_INPUTS = ("x_ref", "dx_ref", "ddx_ref", "dddx_ref")


@dataclass
class SampledInputs:
    """Inputs of one component driven by the scenario.

    ``values[k, j]`` is the value of ``variables[j]`` (canonical name) for the step that
    starts at t_k; shape (n_steps + 1, len(variables)), C-contiguous float64.
    """

    component: str
    variables: list[str]
    values: np.ndarray


def trajectory_samples(spec: dict[str, Any], t: np.ndarray) -> np.ndarray:
    """x_d, dx_d, ddx_d, dddx_d at times ``t`` for a validated trajectory table, (n, 4)."""
    kind = spec["type"]
    if kind == "sine":
        return traj.sine(t, spec["offset"], spec["amplitude"], spec["frequency"], spec["phase"])
    if kind == "multisine":
        return traj.multisine(t, spec["offset"], spec["amplitudes"], spec["frequencies"],
                           spec.get("phases"))
    if kind == "point_to_point":
        return traj.point_to_point(t, spec["positions"], spec["move_time"], spec["dwell_time"],
                                spec["start_time"])
    if kind == "smooth_step":
        return traj.point_to_point(t, [spec["initial"], spec["final"]], spec["duration"], 0.0,
                                spec["start_time"])
    if kind == "ramp":
        return traj.ramp(t, spec["initial"], spec["rate"], spec["start_time"], spec["end_time"],
                      spec["blend_time"])
    if kind == "table":
        times, pos = _csv(spec["file"], spec["time_column"], spec["position_column"],
                          "trajectory")
        if len(times) < 6 or np.any(np.diff(times) <= 0):
            raise UserInputError(f"{spec['file']}: key 'trajectory.file': expected at least 6 "
                                 f"rows with strictly increasing {spec['time_column']}")
        return traj.table(t, times, pos)
    raise ValueError(f"unknown trajectory type {kind!r}")


def force_samples(specs: list[dict[str, Any]], t: np.ndarray) -> np.ndarray:
    """The sum of the force profiles at times ``t``, N."""
    total = np.zeros(len(t))
    for spec in specs:
        kind = spec["type"]
        if kind == "step":
            total += force_profiles.step(t, spec["value"], spec.get("t_on", 0.0))
        elif kind == "pulse":
            total += force_profiles.pulse(t, spec["value"], spec["t_on"], spec["duration"])
        elif kind == "sine":
            total += force_profiles.sine(t, spec["amplitude"], spec["frequency"], spec["offset"],
                            spec["phase"], spec["t_on"])
        elif kind == "table":
            times, force = _csv(spec["file"], spec["time_column"], spec["force_column"],
                                "disturbance.force")
            total += force_profiles.table(t, times, force)
        else:
            raise ValueError(f"unknown force type {kind!r}")
    return total


def _csv(path: str, t_col: str, v_col: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        times, values = traj.read_csv_columns(Path(path), [t_col, v_col])
    except (KeyError, ValueError, OSError) as exc:
        raise UserInputError(f"{path}: key '{key}.file': {exc}".replace("\n", " ")) from None
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
        raise UserInputError(f"{path}: key '{key}.file': expected finite numbers")
    return times, values


def scenario_inputs(scenario: Any, t: np.ndarray) -> list[SampledInputs]:
    """The default system's driven inputs: controller reference, plant F_ext if any force."""
    inputs = [SampledInputs(CONTROLLER, list(REFERENCE_INPUTS),
                            np.ascontiguousarray(trajectory_samples(scenario.trajectory, t)))]
    if scenario.forces:
        inputs.append(SampledInputs(PLANT, ["F_ext"],
                                    np.ascontiguousarray(force_samples(scenario.forces, t)
                                                         .reshape(-1, 1))))
    return inputs
