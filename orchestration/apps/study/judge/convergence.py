"""The verdict on a search: converged, not converged, or no stable candidate.

A search's ``history`` is its best cost after the initial population and after each
generation. Three verdicts (:data:`VERDICTS`):

- :data:`NO_STABLE`: no candidate of the search had every run stable, so the best cost is a
  penalty (``rms`` objective: :data:`~orchestration.apps.study.judge.cost.DISQUALIFIED_COST`
  + the number of unstable runs; any objective: a failed run,
  :data:`~orchestration.apps.study.judge.cost.FAILED_COST`). A flat history of penalties is
  not convergence, so this verdict comes before the rule below.
- :data:`CONVERGED`: at least :data:`CONVERGENCE_GENERATIONS` generations, and the last
  that many of them together improved the best cost by less than
  :data:`CONVERGENCE_TOLERANCE` of the cost before them.
- :data:`NOT_CONVERGED`: otherwise.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from orchestration.apps.study.judge.cost import DISQUALIFIED_COST, FAILED_COST

#: A search is converged when its last this many generations ...
CONVERGENCE_GENERATIONS = 3
#: ... together improved the best cost by less than this share of it.
CONVERGENCE_TOLERANCE = 0.01

CONVERGED = "converged"
NOT_CONVERGED = "not converged"
NO_STABLE = "no stable candidate"
#: The verdicts, in the order the module docstring defines them.
VERDICTS = (NO_STABLE, CONVERGED, NOT_CONVERGED)


def penalty_floor(objective: str) -> float:
    """The lowest cost a candidate with an unstable (``rms``) or failed (any objective)
    run can have: every cost at or above it is a penalty, every stable candidate's below."""
    return DISQUALIFIED_COST if objective == "rms" else FAILED_COST


def convergence(history: Sequence[float], generations: int = CONVERGENCE_GENERATIONS,
                tolerance: float = CONVERGENCE_TOLERANCE, *,
                stable_candidates: int | None = None, objective: str = "robust") -> dict:
    """The verdict on a search from ``history`` (the best cost after the initial
    population and after each generation) and, when counted, ``stable_candidates`` (the
    candidates whose runs were all stable); without the count, a best cost at or above
    :func:`penalty_floor` of ``objective`` means no stable candidate.

    Returns ``verdict`` (one of :data:`VERDICTS`), ``converged`` (bool), ``improvement``
    (the last ``generations`` generations' relative gain, None when there are fewer),
    the ``rule``, ``last_improving_generation``, ``stable_candidates`` (as given), and a
    ``reason`` unless converged or not converged by the rule itself."""
    rule = (f"converged when the last {generations} generations improved the best cost by "
            f"less than {100 * tolerance:g} % together; no stable candidate when no "
            "candidate had every run stable")
    last_gain = max((i for i in range(1, len(history)) if history[i] < history[i - 1]),
                    default=0)
    out: dict[str, Any] = {"rule": rule, "last_improving_generation": last_gain,
                           "stable_candidates": stable_candidates}
    if len(history) > generations:
        before, after = history[-1 - generations], history[-1]
        out["improvement"] = (before - after) / abs(before) if before != 0.0 else 0.0
    else:
        out["improvement"] = None
    if stable_candidates is not None:
        none_stable = stable_candidates == 0
    else:
        none_stable = bool(history) and history[-1] >= penalty_floor(objective)
    if none_stable:
        return {**out, "verdict": NO_STABLE, "converged": False,
                "reason": "every candidate had an unstable or failed run"}
    if out["improvement"] is None:
        return {**out, "verdict": NOT_CONVERGED, "converged": False,
                "reason": f"fewer than {generations} generations"}
    converged = bool(out["improvement"] < tolerance)
    return {**out, "verdict": CONVERGED if converged else NOT_CONVERGED,
            "converged": converged}


def record_convergence(record: Mapping[str, Any]) -> dict | None:
    """The verdict on the search a tuning record describes, from its ``history``, its
    objective (``objective_name``) and its ``stable_candidates`` (or, in a record without
    the count, its ``candidate_costs`` under the ``rms`` objective, where a cost below
    :data:`~orchestration.apps.study.judge.cost.DISQUALIFIED_COST` is a stable candidate).
    A record without a history per generation keeps what it holds (None without a
    ``convergence``)."""
    history = record.get("history")
    if record.get("convergence") is None or not history:
        return record.get("convergence")
    objective = record.get("objective_name") or record.get("objective") or "robust"
    objective = "rms" if str(objective).startswith("rms") else "robust"
    stable = record.get("stable_candidates")
    costs = record.get("candidate_costs")
    if stable is None and costs and objective == "rms":
        stable = sum(1 for c in costs if c < DISQUALIFIED_COST)
    return convergence(history, stable_candidates=stable, objective=objective)
