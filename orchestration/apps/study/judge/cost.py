"""The tuning cost: how one run is priced (J) and how a candidate's runs over the robust
set add up to its robust cost (:data:`COST_DESCRIPTION`, also printed in the report).

The search that minimises it is :mod:`orchestration.apps.study.run.tuning`; the report
recomputes a preset's robust cost from ``results.json`` with the same weights
(:meth:`orchestration.apps.study.judge.index.Index.robust`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from orchestration.apps.study.define.plants import GAIN_CHECKS

#: One millimetre, m (J counts the RMS error in mm).
MM = 1e-3

#: Cost weights: J = rms_e_after_transient / 1 mm + W_SAT * saturation_share (the run's
#: time_in_saturation over its duration)
#: + W_CHATTER * min(max(0, chattering ratio - CHATTER_FREE), CHATTER_CAP); a failed run
#: costs FAILED_COST.
W_SAT = 10.0
W_CHATTER = 0.05
CHATTER_FREE = 2.0
CHATTER_CAP = 200.0
FAILED_COST = 1e3
#: Added to the robust cost for each run of the robust set (and of the gain check) that
#: diverges or holds a limit cycle.
W_VIOLATION = 5.0

COST_DESCRIPTION = (
    f"Cost J = rms_e_after_transient / 1 mm + {W_SAT:g} x saturation_share (the run's "
    "time_in_saturation, |u| within 0.1 % of u_max, over its duration) "
    f"+ {W_CHATTER:g} x min(max(0, chattering ratio - {CHATTER_FREE:g}), {CHATTER_CAP:g}), "
    "where the chattering "
    "ratio is the total variation of u over that of its 20 ms moving average (1 for a "
    f"smooth command). A run that fails (fmi2Error, NaN, end stop) costs {FAILED_COST:g}. "
    "Robust cost = the largest J over the robust set (nominal plant; beta_e, ps, m, Kv "
    f"each x0.8 and x1.2; the tension spring) + {W_VIOLATION:g} for every run of that "
    "set and of the gain checks (nominal plant, the law's gains "
    f"{' and '.join(f'x{g:g}' for g in GAIN_CHECKS)}) that "
    "diverges or holds a limit cycle. "
    "Searched by scipy.optimize.differential_evolution over the log of each coordinate, "
    "seeded, with the same population per coordinate and the same generation count for "
    "every controller."
)

#: The tuning objectives ``ehss tune --objective`` offers: ``robust`` (the study's,
#: :data:`COST_DESCRIPTION`) and ``rms`` (pure RMS with a stability constraint,
#: :data:`RMS_DESCRIPTION`).
OBJECTIVES: tuple[str, ...] = ("robust", "rms")
#: The ``rms`` objective's cost of a disqualified candidate: above any RMS error a stable
#: candidate reaches (in mm), plus one per violating run, so that fewer violations rank
#: first among the disqualified.
DISQUALIFIED_COST = 100.0

RMS_DESCRIPTION = (
    "Cost = the largest rms_e_after_transient / 1 mm over the robust set (nominal plant; "
    "beta_e, ps, m, Kv each x0.8 and x1.2; the tension spring), no saturation or "
    "chattering terms; a candidate with any run of that set or of the gain checks "
    f"(the law's gains {' and '.join(f'x{g:g}' for g in GAIN_CHECKS)}) that diverges or "
    f"holds a limit cycle is disqualified: cost {DISQUALIFIED_COST:g} + the number of such "
    f"runs. A run that fails costs {FAILED_COST:g}."
)


def cost_parts(metrics: Mapping[str, float]) -> dict[str, float]:
    """The three parts of J (:data:`COST_DESCRIPTION`) from one run's metrics: ``rms``
    (rms_e_after_transient / 1 mm), ``saturation`` (W_SAT x saturation_share) and
    ``chattering`` (W_CHATTER x the capped chattering excess); dimensionless."""
    return {"rms": float(metrics["rms_e_after_transient"] / MM),
            "saturation": float(W_SAT * metrics["saturation_share"]),
            "chattering": float(W_CHATTER * min(max(0.0, metrics["chattering_ratio"]
                                                    - CHATTER_FREE), CHATTER_CAP))}


def tuning_cost(metrics: Mapping[str, float]) -> float:
    """J of :data:`COST_DESCRIPTION` from one run's metrics (dimensionless): the sum of
    :func:`cost_parts`, in that order."""
    parts = cost_parts(metrics)
    j = parts["rms"] + parts["saturation"]
    j += parts["chattering"]
    return float(j) if math.isfinite(j) else FAILED_COST


def objective_description(objective: str) -> str:
    """The text of ``objective`` (one of :data:`OBJECTIVES`)."""
    return COST_DESCRIPTION if objective == "robust" else RMS_DESCRIPTION
