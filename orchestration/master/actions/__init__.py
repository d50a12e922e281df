"""Actions of the master: the inputs a scenario drives, sampled on the time grid.

:mod:`.trajectories` and :mod:`.forces` hold the profiles a scenario names, each
module with its registry (:mod:`.registry`: a new profile is one registered function);
:mod:`.inputs` the sampled inputs the runner sets every step.
"""

from orchestration.master.actions.forces import FORCES
from orchestration.master.actions.inputs import (
    SampledInputs,
    force_samples,
    trajectory_samples,
)
from orchestration.master.actions.trajectories import TRAJECTORIES

__all__ = ["FORCES", "TRAJECTORIES", "SampledInputs", "force_samples",
           "trajectory_samples"]
