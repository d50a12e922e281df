"""Robust tuning of the registry's laws: a candidate's robust cost and the seeded search.

Each law is searched in the coordinates of its entry in
:data:`~orchestration.apps.study.define.spaces.SEARCH_SPACES` (ranges, units, the maps to the FMU's
gains and what a bound means).

The objective is robust (:class:`TuningProblem`): the worst tracking cost J
(:mod:`orchestration.apps.study.judge.cost`) over the plants
of :data:`~orchestration.apps.study.define.plants.ROBUST_CASES` (nominal, beta_e, ps, m and Kv
each +/- 20 %, the tension spring), plus a penalty for every run of that set, and of the
nominal plant with every gain of the law x1.3 and x0.7
(:data:`~orchestration.apps.study.define.plants.GAIN_CHECKS`, the space's
:attr:`~orchestration.apps.study.define.spaces.SearchSpace.gain_names`: the upper and the
lower gain margin), that diverges or holds a
limit cycle (:mod:`orchestration.apps.study.judge.oscillation`). The second objective,
``rms``, is the worst RMS error alone over the same runs, a candidate with any unstable
run disqualified (:data:`~orchestration.apps.study.judge.cost.RMS_DESCRIPTION`).

The search is :func:`scipy.optimize.differential_evolution` over the log of each
coordinate, seeded, each generation evaluated as one batch (``updating="deferred"``), so
a batch can run in parallel on the sweep engine's workers. The budget rule: every law gets
:data:`~orchestration.apps.study.define.spaces.POPULATION_PER_COORDINATE` candidates per
coordinate in each generation and the same number of generations (equal budget per
dimension), and starts from a documented rule-based design (the first initial point).
The record keeps the best cost after each generation (``history``: the initial population,
then every generation) and the number of candidates whose runs were all stable, and calls
a search converged only when its last
:data:`~orchestration.apps.study.judge.convergence.CONVERGENCE_GENERATIONS` generations
together improved the best cost by less than
:data:`~orchestration.apps.study.judge.convergence.CONVERGENCE_TOLERANCE` (relative), and
"no stable candidate" when none was stable
(:func:`~orchestration.apps.study.judge.convergence.convergence`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from orchestration.apps.study.define.plants import (
    GAIN_CHECK_CASES,
    GAIN_CHECKS,
    ROBUST_CASES,
    case_by_name,
    gain_check_case,
)
from orchestration.apps.study.define.runs import Items, RunSpec
from orchestration.apps.study.define.spaces import (
    Scales,
    coordinate_record,
    gains_from_coordinates,
    scale_gains,
    search_space,
)
from orchestration.apps.study.judge.convergence import convergence, penalty_floor
from orchestration.apps.study.judge.cost import (
    DISQUALIFIED_COST,
    FAILED_COST,
    OBJECTIVES,
    W_VIOLATION,
    cost_parts,
    objective_description,
    tuning_cost,
)
from orchestration.apps.study.judge.metrics import compute_run_metrics
from orchestration.apps.study.judge.oscillation import DIVERGED_STATUS, FAILED, LIMIT_CYCLE
from orchestration.apps.study.run.execute import run_spec


@dataclass(frozen=True)
class CaseResult:
    """One run of a candidate's robust evaluation: case name, J, stability and the parts
    of J (:func:`~orchestration.apps.study.judge.cost.cost_parts`; None for a failed
    run)."""

    case: str
    cost: float
    status: str
    parts: dict[str, float] | None = None


@dataclass(frozen=True)
class CandidateResult:
    """A candidate's robust cost (see :class:`TuningProblem`), its worst case and every
    run's J and stability (in evaluation order; cut short after a failed run)."""

    cost: float
    worst_case: str
    cases: tuple[CaseResult, ...]
    objective: str = "robust"

    @property
    def violations(self) -> list[CaseResult]:
        """The runs that diverged, failed or held a limit cycle."""
        return [c for c in self.cases if c.status in (FAILED, DIVERGED_STATUS, LIMIT_CYCLE)]

    def parts(self) -> dict[str, float]:
        """The cost's parts, summing to :attr:`cost` (up to rounding): for ``robust`` the
        worst case's ``rms``, ``saturation`` and ``chattering`` parts and ``violations``
        (W_VIOLATION per unstable run); for ``rms`` the worst case's ``rms`` and the
        ``disqualification`` (a disqualified candidate's cost is that part alone; its RMS
        errors stay in its cases); a failed run: ``failed`` alone."""
        if any(c.status == FAILED for c in self.cases) or self.cost >= FAILED_COST:
            return {"failed": self.cost}
        worst = next(c for c in self.cases if c.case == self.worst_case)
        bad = sum(1 for c in self.cases if c.status in (DIVERGED_STATUS, LIMIT_CYCLE))
        if self.objective == "rms":
            if bad:  # disqualified: the cost is the disqualification alone
                return {"rms": 0.0, "disqualification": DISQUALIFIED_COST + bad}
            return {"rms": worst.parts["rms"], "disqualification": 0.0}
        return {**worst.parts, "violations": W_VIOLATION * bad}

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {"cost": self.cost, "worst_case": self.worst_case, "parts": self.parts(),
                "cases": [{"case": c.case, "cost": c.cost, "status": c.status,
                           "parts": c.parts} for c in self.cases]}


@dataclass(frozen=True)
class TuningProblem:
    """What a candidate is judged on: the law, the plant set, the base run (experiment,
    chain, h_max, horizon), the robust cases (names of
    :data:`~orchestration.apps.study.define.plants.ROBUST_CASES`; an empty tuple tunes on the
    nominal plant alone), the nominal values of the perturbed parameters, the search
    scales and the transient window (s).

    Robust cost of a candidate (``objective`` ``"robust"``): the largest
    :func:`tuning_cost` over the cases' runs, plus :data:`W_VIOLATION` for every run (cases
    and, with ``gain_check``, the nominal plant with the gains x each of
    :data:`GAIN_CHECKS`) that diverges or holds a limit cycle. ``"rms"``: the largest RMS
    error (mm) over the cases' runs, and a candidate with any such run disqualified
    (:data:`DISQUALIFIED_COST` + their number). A run that fails makes the cost
    :data:`FAILED_COST` and ends the evaluation.
    """

    controller: str
    base: RunSpec
    scales: Scales
    nominal_plant: Items
    cases: tuple[str, ...] = tuple(c.name for c in ROBUST_CASES)
    gain_check: bool = True
    objective: str = "robust"
    gain_checks: tuple[float, ...] = GAIN_CHECKS

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective {self.objective!r}: expected one of {OBJECTIVES}")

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
            for factor in self.gain_checks:
                out.append((gain_check_case(factor), self.base.with_(
                    parameters=scale_gains(self.controller, gains, factor))))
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
        parts = cost_parts(summary.metrics)
        results.append(CaseResult(name, j, summary.status, parts))
        score = j if problem.objective == "robust" else parts["rms"]
        if not math.isfinite(score):
            score = FAILED_COST
        if name not in GAIN_CHECK_CASES and score > worst:
            worst, worst_case = score, name
    bad = sum(1 for r in results if r.status in (DIVERGED_STATUS, LIMIT_CYCLE))
    if problem.objective == "rms":
        cost = DISQUALIFIED_COST + bad if bad else worst
    else:
        cost = worst + W_VIOLATION * bad
    return CandidateResult(min(FAILED_COST, cost), worst_case, tuple(results),
                           problem.objective)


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
    """Best point found, its gains and cost, and the search's bookkeeping: ``history``
    is the best cost after the initial population and after each generation,
    ``candidate_costs`` every candidate's cost in evaluation order (the first is the
    start point's, ``start_cost``), ``stable_candidates`` how many of them had every run
    stable (None: not counted)."""

    controller: str
    gains: dict[str, float]
    coordinates: dict[str, float]
    cost: float
    evaluations: int
    seed: int
    wall_time_s: float
    history: list[float] = field(default_factory=list)
    best: CandidateResult | None = None
    candidate_costs: list[float] = field(default_factory=list)
    population: int = 0
    generations: int = 0
    objective: str = "robust"
    stable_candidates: int | None = None

    @property
    def start_cost(self) -> float | None:
        """The start point's cost (the first candidate)."""
        return self.candidate_costs[0] if self.candidate_costs else None

    def convergence(self) -> dict:
        """:func:`~orchestration.apps.study.judge.convergence.convergence` of
        :attr:`history` and :attr:`stable_candidates` under :attr:`objective`."""
        return convergence(self.history, stable_candidates=self.stable_candidates,
                           objective=self.objective)

    def as_dict(self) -> dict:
        """JSON-ready form (the ``tuning`` table of a preset): every coordinate with its
        search range and bound contact (:func:`coordinate_record`), the best candidate's
        evaluation and its cost's parts, the history and the convergence verdict."""
        out = {
            "controller": self.controller, "cost": self.cost,
            "evaluations": self.evaluations, "seed": self.seed,
            "wall_time_s": round(self.wall_time_s, 2),
            "coordinates": coordinate_record(self.controller, self.coordinates),
            "objective": self.objective,
            "cost_definition": objective_description(self.objective),
            "start_cost": self.start_cost,
            "history": list(self.history),
            "stable_candidates": self.stable_candidates,
            "convergence": self.convergence(),
        }
        if self.best is not None:
            out["robust_evaluation"] = self.best.as_dict()
            out["cost_parts"] = self.best.parts()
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
    objective: str = "robust",
) -> TuningResult:
    """Search ``controller``'s coordinates minimising the costs ``evaluate`` returns.

    ``evaluate`` scores one batch of candidates (a generation; it may run them in
    parallel). ``population`` initial points from a seeded Latin hypercube, then
    ``generations`` generations of differential evolution (deferred updating, no gradient
    polish): ``population * (generations + 1)`` candidates. ``progress(n, total, best)``
    is called after each batch. ``start`` (search coordinates: a rule-based design, or
    :func:`default_start`) replaces the first initial point, clipped into the bounds, so
    the search never ends worse than that point. ``objective`` names the cost
    ``evaluate`` computes (recorded).
    """
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    space = search_space(controller).coordinates
    lo = np.log([c.low for c in space])
    hi = np.log([c.high for c in space])
    init = qmc.scale(qmc.LatinHypercube(d=len(space), seed=seed).random(population), lo, hi)
    if start is not None:
        init[0] = np.log([min(max(start[c.name], c.low), c.high) for c in space])
    history: list[float] = []   # every candidate's cost
    best_after: list[float] = []  # the best cost after each batch (generation)
    results: list[tuple[float, dict[str, float], CandidateResult | None]] = []
    stable = [0]  # candidates with every run stable
    floor = penalty_floor(objective)
    total = population * (generations + 1)

    def score(z: np.ndarray) -> np.ndarray:
        zs = np.atleast_2d(z.T)  # (S, N)
        batch = [{c.name: float(math.exp(v)) for c, v in zip(space, row, strict=True)}
                 for row in zs]
        scored = evaluate(batch)
        costs = []
        for coords, r in zip(batch, scored, strict=True):
            cost = r.cost if isinstance(r, CandidateResult) else float(r)
            costs.append(cost)
            ok = (not r.violations if isinstance(r, CandidateResult) else True)
            stable[0] += int(ok and cost < floor)
            results.append((cost, coords, r if isinstance(r, CandidateResult) else None))
        history.extend(costs)
        best_after.append(min(history))
        if progress is not None:
            progress(len(history), total, min(history))
        return np.asarray(costs)

    t0 = time.perf_counter()
    res = differential_evolution(
        score, list(zip(lo, hi, strict=True)), init=init, maxiter=generations,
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
        history=best_after,
        best=best,
        candidate_costs=history,
        population=population,
        generations=generations,
        objective=objective,
        stable_candidates=stable[0],
    )
