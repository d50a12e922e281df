"""Actions of the master: the inputs a scenario drives, sampled on the time grid.

:mod:`.trajectories` and :mod:`.forces` hold the profiles a scenario names, each
module with its registry (:mod:`.registry`: a new profile is one registered function);
:mod:`.inputs` the input profiles a scenario hands over (functions of time) and their
samples on the grid, which the runner sets every step.
"""

from orchestration.master.actions.forces import FORCES
from orchestration.master.actions.inputs import (
    InputProfile,
    SampledInputs,
    force_samples,
    sampled_inputs,
    trajectory_samples,
)
from orchestration.master.actions.trajectories import TRAJECTORIES

__all__ = ["FORCES", "TRAJECTORIES", "InputProfile", "SampledInputs", "force_samples",
           "sampled_inputs", "trajectory_samples"]
