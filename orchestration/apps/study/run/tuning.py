"""Robust tuning of the registry's laws: a candidate's robust cost and the seeded search.

Each law is searched in the coordinates of its entry in
:data:`~orchestration.apps.study.define.spaces.SEARCH_SPACES` (ranges, units, the maps to the FMU's
gains and what a bound means).

The objective is robust (:class:`TuningProblem`): the worst tracking cost J
(:mod:`orchestration.apps.study.judge.cost`) over the plants
of :data:`~orchestration.apps.study.define.plants.ROBUST_CASES` (nominal, beta_e, ps, m and Kv
each +/- 20 %, the tension spring), plus a penalty for every run of that set, and of the
nominal plant with every gain of the law x
:data:`~orchestration.apps.study.define.plants.GAIN_CHECK` (the space's
:attr:`~orchestration.apps.study.define.spaces.SearchSpace.gain_names`), that diverges or holds a
limit cycle (:mod:`orchestration.apps.study.judge.oscillation`). The search is
:func:`scipy.optimize.differential_evolution` over the log of each coordinate, seeded,
with the same population and generation count for every controller, each generation
evaluated as one batch (``updating="deferred"``), so the same number of candidates for
every law and a batch can run in parallel on the sweep engine's workers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from orchestration.apps.study.define.plants import (
    GAIN_CHECK,
    GAIN_CHECK_CASE,
    ROBUST_CASES,
    case_by_name,
)
from orchestration.apps.study.define.runs import Items, RunSpec
from orchestration.apps.study.define.spaces import (
    Scales,
    coordinate_record,
    gains_from_coordinates,
    scale_gains,
    search_space,
)
from orchestration.apps.study.judge.cost import (
    COST_DESCRIPTION,
    FAILED_COST,
    W_VIOLATION,
    tuning_cost,
)
from orchestration.apps.study.judge.metrics import compute_run_metrics
from orchestration.apps.study.judge.oscillation import DIVERGED_STATUS, FAILED, LIMIT_CYCLE
from orchestration.apps.study.run.execute import run_spec


@dataclass(frozen=True)
class CaseResult:
    """One run of a candidate's robust evaluation: case name, J and stability."""

    case: str
    cost: float
    status: str


@dataclass(frozen=True)
class CandidateResult:
    """A candidate's robust cost (see :class:`TuningProblem`), its worst case and every
    run's J and stability (in evaluation order; cut short after a failed run)."""

    cost: float
    worst_case: str
    cases: tuple[CaseResult, ...]

    @property
    def violations(self) -> list[CaseResult]:
        """The runs that diverged, failed or held a limit cycle."""
        return [c for c in self.cases if c.status in (FAILED, DIVERGED_STATUS, LIMIT_CYCLE)]

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {"cost": self.cost, "worst_case": self.worst_case,
                "cases": [{"case": c.case, "cost": c.cost, "status": c.status}
                          for c in self.cases]}


@dataclass(frozen=True)
class TuningProblem:
    """What a candidate is judged on: the law, the plant set, the base run (experiment,
    chain, h_max, horizon), the robust cases (names of
    :data:`~orchestration.apps.study.define.plants.ROBUST_CASES`; an empty tuple tunes on the
    nominal plant alone), the nominal values of the perturbed parameters, the search
    scales and the transient window (s).

    Robust cost of a candidate: the largest :func:`tuning_cost` over the cases' runs, plus
    :data:`W_VIOLATION` for every run (cases and, with ``gain_check``, the nominal plant
    with the gains x :data:`GAIN_CHECK`) that diverges or holds a limit cycle. A run that
    fails makes the cost :data:`FAILED_COST` and ends the evaluation.
    """

    controller: str
    base: RunSpec
    scales: Scales
    nominal_plant: Items
    cases: tuple[str, ...] = tuple(c.name for c in ROBUST_CASES)
    gain_check: bool = True

    def gains(self, coords: Mapping[str, float]) -> dict[str, float]:
        """The FMU gains of one point of the search."""
        return gains_from_coordinates(self.controller, coords, self.scales)

    def runs(self, gains: Mapping[str, float]) -> list[tuple[str, RunSpec]]:
        """(case name, spec) of every run of one candidate, in evaluation order: the
        nominal plant first, then the gain check, then the other cases."""
        nominal = dict(self.nominal_plant)
        out = []
        names = list(self.cases) or ["nominal"]
        for name in names[:1]:
            case = case_by_name(name)
            out.append((name, self._spec(case, gains, nominal)))
        if self.gain_check:
            out.append((GAIN_CHECK_CASE, self.base.with_(
                parameters=scale_gains(self.controller, gains, GAIN_CHECK))))
        for name in names[1:]:
            out.append((name, self._spec(case_by_name(name), gains, nominal)))
        return out

    def _spec(self, case, gains: Mapping[str, float], nominal: Mapping[str, float]) -> RunSpec:
        experiment = self.base.experiment if case.experiment == "no_load" else case.experiment
        return self.base.with_(experiment=experiment, parameters=dict(gains),
                               plant=case.plant_overrides(nominal))


def evaluate_candidate(session, job: tuple[TuningProblem, Mapping[str, float]]
                       ) -> CandidateResult:
    """The robust cost of one candidate (``job`` = (problem, coordinates)) on ``session``
    (an executor's work function)."""
    problem, coords = job
    gains = problem.gains(coords)
    results: list[CaseResult] = []
    worst, worst_case = -math.inf, ""
    for name, spec in problem.runs(gains):
        summary = run_spec(session, spec)
        if summary.metrics is None:
            results.append(CaseResult(name, FAILED_COST, FAILED))
            return CandidateResult(FAILED_COST, name, tuple(results))
        j = tuning_cost(summary.metrics)
        results.append(CaseResult(name, j, summary.status))
        if name != GAIN_CHECK_CASE and j > worst:
            worst, worst_case = j, name
    bad = sum(1 for r in results if r.status in (DIVERGED_STATUS, LIMIT_CYCLE))
    return CandidateResult(min(FAILED_COST, worst + W_VIOLATION * bad), worst_case,
                           tuple(results))


#: Scores a batch of candidates (search coordinates): one robust cost (or a
#: :class:`CandidateResult`) per candidate, in order.
BatchEvaluator = Callable[[list[dict[str, float]]], Sequence["float | CandidateResult"]]


def series_evaluator(controller: str, evaluate: Callable[[Mapping[str, float]], object],
                     scales: Scales, *, u_max: float, t_transient: float) -> BatchEvaluator:
    """A batch evaluator from a function that runs one closed loop on the gains and
    returns its series (``t``, ``x``, ``x_ref``, ``u``) or None: the nominal-plant cost
    :func:`tuning_cost` of each candidate, :data:`FAILED_COST` for a failed run."""
    def batch(candidates: list[dict[str, float]]) -> list[float]:
        out = []
        for coords in candidates:
            series = evaluate(gains_from_coordinates(controller, coords, scales))
            out.append(FAILED_COST if series is None else tuning_cost(
                compute_run_metrics(series, u_max=u_max, t_transient=t_transient)))
        return out
    return batch


@dataclass
class TuningResult:
    """Best point found, its gains and cost, and the search's bookkeeping."""

    controller: str
    gains: dict[str, float]
    coordinates: dict[str, float]
    cost: float
    evaluations: int
    seed: int
    wall_time_s: float
    history: list[float] = field(default_factory=list)
    best: CandidateResult | None = None

    def as_dict(self) -> dict:
        """JSON-ready form (the ``tuning`` table of a preset): every coordinate with its
        search range and bound contact (:func:`coordinate_record`)."""
        out = {
            "controller": self.controller, "cost": self.cost,
            "evaluations": self.evaluations, "seed": self.seed,
            "wall_time_s": round(self.wall_time_s, 2),
            "coordinates": coordinate_record(self.controller, self.coordinates),
            "cost_definition": COST_DESCRIPTION,
        }
        if self.best is not None:
            out["robust_evaluation"] = self.best.as_dict()
        return out


def tune(
    controller: str,
    evaluate: BatchEvaluator,
    scales: Scales,
    *,
    seed: int = 1,
    population: int = 10,
    generations: int = 6,
    start: Mapping[str, float] | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> TuningResult:
    """Search ``controller``'s coordinates minimising the costs ``evaluate`` returns.

    ``evaluate`` scores one batch of candidates (a generation; it may run them in
    parallel). ``population`` initial points from a seeded Latin hypercube, then
    ``generations`` generations of differential evolution (deferred updating, no gradient
    polish): ``population * (generations + 1)`` candidates. ``progress(n, total, best)``
    is called after each batch. ``start`` (search coordinates, e.g. :func:`default_start`)
    replaces the first initial point, clipped into the bounds, so the search never ends
    worse than that hand-tuned point.
    """
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    space = search_space(controller).coordinates
    lo = np.log([c.low for c in space])
    hi = np.log([c.high for c in space])
    init = qmc.scale(qmc.LatinHypercube(d=len(space), seed=seed).random(population), lo, hi)
    if start is not None:
        init[0] = np.log([min(max(start[c.name], c.low), c.high) for c in space])
    history: list[float] = []
    results: list[tuple[float, dict[str, float], CandidateResult | None]] = []
    total = population * (generations + 1)

    def objective(z: np.ndarray) -> np.ndarray:
        zs = np.atleast_2d(z.T)  # (S, N)
        batch = [{c.name: float(math.exp(v)) for c, v in zip(space, row, strict=True)}
                 for row in zs]
        scored = evaluate(batch)
        costs = []
        for coords, r in zip(batch, scored, strict=True):
            cost = r.cost if isinstance(r, CandidateResult) else float(r)
            costs.append(cost)
            results.append((cost, coords, r if isinstance(r, CandidateResult) else None))
        history.extend(costs)
        if progress is not None:
            progress(len(history), total, min(history))
        return np.asarray(costs)

    t0 = time.perf_counter()
    res = differential_evolution(
        objective, list(zip(lo, hi, strict=True)), init=init, maxiter=generations,
        rng=seed, polish=False, tol=0.0, atol=0.0, updating="deferred", vectorized=True,
    )
    cost, coords, best = min(results, key=lambda r: r[0])  # the first of the cheapest
    assert cost == float(res.fun)
    return TuningResult(
        controller=controller,
        gains=gains_from_coordinates(controller, coords, scales),
        coordinates=coords,
        cost=cost,
        evaluations=len(history),
        seed=seed,
        wall_time_s=time.perf_counter() - t0,
        history=history,
        best=best,
    )
