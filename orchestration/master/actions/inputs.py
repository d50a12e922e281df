"""Scenario actions: inputs driven over time, sampled on the time grid before the run.

A trajectory (a position and its first three derivatives) and the force profiles are
evaluated once, vectorised, for every grid time t_k, into :class:`SampledInputs` of the
inputs the scenario names; the step loop then finds row k in the FMU's input block of the
record at each step (the runner copies the samples into the record once, before step 0:
no per-step evaluation or allocation). Driven from the master rather than from a source
FMU, the signals are exact closed forms at the communication points.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from orchestration.master.actions.forces import FORCES
from orchestration.master.actions.trajectories import TRAJECTORIES


@dataclass
class SampledInputs:
    """Inputs of one component driven by the scenario.

    ``values[k, j]`` is the value of ``variables[j]`` (canonical name) for the step that
    starts at t_k; shape (n_steps + 1, len(variables)), C-contiguous float64.
    """

    component: str
    variables: list[str]
    values: np.ndarray


@dataclass(frozen=True)
class InputProfile:
    """Inputs of one component that a scenario drives, as a function of time.

    ``sample(t)`` gives the values of ``variables`` (canonical names) at the grid times
    ``t`` [s], one row per time: shape (len(t), len(variables)), or (len(t),) for one
    variable; it may raise ``UserInputError`` naming what cannot be sampled.
    """

    component: str
    variables: tuple[str, ...]
    sample: Callable[[np.ndarray], np.ndarray]


def sampled_inputs(profiles: Sequence[InputProfile], times: np.ndarray
                   ) -> list[SampledInputs]:
    """Each of ``profiles`` sampled once on the grid ``times`` [s], as the
    :class:`SampledInputs` the runner copies into the record before step 0."""
    out = []
    for profile in profiles:
        values = profile.sample(times)
        out.append(SampledInputs(profile.component, list(profile.variables),
                                 values.reshape(len(times), len(profile.variables))))
    return out


def trajectory_samples(spec: dict[str, Any], t: np.ndarray) -> np.ndarray:
    """x_d, dx_d, ddx_d, dddx_d at times ``t`` for a validated trajectory table, (n, 4)."""
    return TRAJECTORIES.sample(spec, t)


def force_samples(specs: list[dict[str, Any]], t: np.ndarray) -> np.ndarray:
    """The sum of the force profiles at times ``t``, N."""
    total = np.zeros(len(t))
    for spec in specs:
        total += FORCES.sample(spec, t)
    return total
