"""Tune a controller through the FMUs and save it as a named preset (``ehss tune``).

A preset is the master's format (:mod:`orchestration.scenario.presets`, docs/master.md):
``scenarios/presets/<name>.toml`` with ``algorithm``, ``description`` and ``[parameters]``.
A tuned preset also carries the nominal estimates of its plant set (``phi*_0``,
``phi*_min``, ``phi*_max``, Eq. 12 / Eq. 27) so that it runs correctly on its own, and a
``<name>.tuning.json`` beside it records how it was made: the cost and its robust
evaluation (every case's J and stability), every coordinate beside its search range and
whether it ended on a bound, the budget (and the population rule), the seed, the
measurement chain, the FMU pair, the plant's h_max, the start design (its rule and cost),
the history (best cost per generation) with the convergence verdict, the parts of the
best candidate's cost, every candidate's cost and the command that repeats it.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestration.apps.study.define.chain import CHAINS
from orchestration.apps.study.define.plants import (
    ROBUST_CASES,
    ROBUST_PARAMETERS,
    nominal_estimates,
    speed_per_volt,
)
from orchestration.apps.study.define.runs import DEFAULT_T_TRANSIENT, STUDY_H_MAX, RunSpec, items
from orchestration.apps.study.define.spaces import (
    POPULATION_PER_COORDINATE,
    Scales,
    default_start,
    search_space,
)
from orchestration.apps.study.judge.cost import OBJECTIVES, objective_description
from orchestration.apps.study.run.session import Executor, StudySession
from orchestration.apps.study.run.tuning import (
    TuningProblem,
    TuningResult,
    evaluate_candidate,
    tune,
)
from orchestration.errors import UserInputError
from orchestration.resources import PRESETS_DIR
from orchestration.scenario import Scenario
from orchestration.scenario.presets import read_preset, write_preset

#: The preset name's prefix per objective: the study's presets are ``tuned_...``, the
#: second objective's ``rms_...`` (never read as the study's presets).
NAME_PREFIX = {"robust": "tuned", "rms": "rms"}


def preset_name(param_set: str, controller: str, seed: int, objective: str = "robust"
                ) -> str:
    """Name of the preset tuned with ``seed`` for ``controller`` on ``param_set``:
    ``tuned_<set>_<ctrl>_s<seed>`` (``rms_<set>_<ctrl>_s<seed>`` for the ``rms``
    objective)."""
    return f"{NAME_PREFIX[objective]}_{param_set}_{controller}_s{seed}"


def tuning_record_path(name: str, preset_dir: Path = PRESETS_DIR) -> Path:
    """The JSON beside a tuned preset that records how it was tuned."""
    return preset_dir / f"{name}.tuning.json"


def load_preset(name: str, preset_dir: Path = PRESETS_DIR) -> dict[str, Any]:
    """A tuned preset: ``{"name", "algorithm", "gains", "tuning"}``.

    ``gains`` are the preset's tuned parameters only (not the nominal estimates it also
    sets); ``tuning`` is its ``.tuning.json`` record. A missing preset is a UserInputError
    that says how to make it.
    """
    path = preset_dir / f"{name}.toml"
    if not path.is_file():
        raise UserInputError(f"{path}: preset {name!r} not found; create it with "
                             f"'ehss tune' (see docs/study.md)")
    preset = read_preset(path)
    rec_path = tuning_record_path(name, preset_dir)
    tuning = json.loads(rec_path.read_text()) if rec_path.is_file() else {}
    params = preset.parameters
    tuned = tuning.get("tuned_parameters", sorted(params))
    return {"name": name, "algorithm": preset.algorithm,
            "gains": {k: params[k] for k in tuned if k in params},
            "parameters": params, "tuning": tuning}


def scales_for(scenario: Scenario) -> Scales:
    """Search scales of a resolved scenario: its valve's linearised speed per volt and the
    nominal Eq. (12) coefficients of its plant."""
    p = scenario.plant_parameters
    est = nominal_estimates(p)
    return Scales(vel_per_volt=speed_per_volt(p)["symmetric"],
                  nominal=tuple(est[f"phi{i}_0"] for i in range(1, 5)))


@dataclass(frozen=True)
class TuningOptions:
    """How to tune: the budget (population, generations), the seed, the horizon (s; None:
    the scenario's stop_time), the plant's h_max (s), the measurement chain, whether the
    cases are robust (:data:`~orchestration.apps.study.define.plants.ROBUST_CASES` and the
    gain checks) or the nominal plant alone, the objective (one of
    :data:`~orchestration.apps.study.judge.cost.OBJECTIVES`) and, when the population was
    given per coordinate, that number (recorded as the population rule)."""

    population: int = 10
    generations: int = 6
    seed: int = 1
    horizon: float | None = 5.0
    h_max: float = STUDY_H_MAX
    chain: str = "default"
    robust: bool = True
    objective: str = "robust"
    per_coordinate: int | None = None


def tuning_problem(session: StudySession, source: str | Path, controller: str,
                   plant_set: str | None, options: TuningOptions) -> TuningProblem:
    """The robust (or nominal) problem of tuning ``controller`` on ``source``."""
    search_space(controller)  # a UserInputError for an unknown law or one without a space
    if options.chain not in CHAINS:
        raise UserInputError(f"--chain: expected one of {', '.join(CHAINS)}, "
                             f"got {options.chain!r}")
    if options.objective not in OBJECTIVES:
        raise UserInputError(f"--objective: expected one of {', '.join(OBJECTIVES)}, "
                             f"got {options.objective!r}")
    src = str(source)
    sc = session.scenario(src, plant_set, controller, options.horizon)
    if sc.stop_time <= DEFAULT_T_TRANSIENT:
        raise UserInputError(f"--horizon: expected more than the {DEFAULT_T_TRANSIENT:g} s "
                             f"transient, got {sc.stop_time:g} s")
    base = RunSpec(experiment=src, plant_set=plant_set, controller=controller,
                   chain=options.chain, h_max=options.h_max, horizon=options.horizon)
    nominal = {p: float(sc.plant_parameters[p]) for p in ROBUST_PARAMETERS}
    cases = tuple(c.name for c in ROBUST_CASES) if options.robust else ("nominal",)
    return TuningProblem(controller=controller, base=base, scales=scales_for(sc),
                         nominal_plant=items(nominal), cases=cases,
                         gain_check=options.robust, objective=options.objective)


def _population_rule(controller: str, options: TuningOptions) -> str:
    """How the population was set, for the record."""
    n = len(search_space(controller).coordinates)
    if options.per_coordinate is not None:
        return (f"{options.per_coordinate} per coordinate x {n} coordinates = "
                f"{options.population}; {options.generations} generations for every law")
    return (f"{options.population} for every law ({n} coordinates here; the equal budget "
            f"per dimension is {POPULATION_PER_COORDINATE} per coordinate); "
            f"{options.generations} generations")


def tune_to_preset(
    session: StudySession,
    source: str | Path,
    controller: str,
    *,
    name: str,
    param_set: str | None = None,
    options: TuningOptions = TuningOptions(),
    preset_dir: Path = PRESETS_DIR,
    executor: Executor | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    command: str = "",
    start: Mapping[str, Any] | None = None,
) -> tuple[TuningResult, Path]:
    """Tune ``controller`` on scenario ``source`` through the FMUs, save preset ``name``.

    Every candidate is judged by :func:`~orchestration.apps.study.run.tuning.evaluate_candidate`
    (closed-loop runs of ``options.horizon`` s through the FMUs); a generation's
    candidates go to ``executor`` as one batch (default: ``session``, one after the
    other). ``command`` is recorded as the command line that repeats the tuning.
    ``start``: the search's first point, ``{"values": coordinates, "rule": text, ...}``
    (a rule-based design, ``orchestration.apps.linear.design``; ``ehss tune`` passes
    it); None starts from the controller FMU's documented defaults.
    """
    problem = tuning_problem(session, source, controller, param_set, options)
    run = executor if executor is not None else session
    sc = session.scenario(str(source), param_set, controller, options.horizon)

    def batch(candidates: list[dict[str, float]]):
        return run.map(evaluate_candidate, [(problem, c) for c in candidates])

    if start is None:
        start = {"values": default_start(controller),
                 "rule": "the controller FMU's documented default gains"}
    result = tune(controller, batch, problem.scales, seed=options.seed,
                  population=options.population, generations=options.generations,
                  start=start["values"], progress=progress, objective=options.objective)
    set_name = param_set or sc.resolved.get("plant", {}).get("parameter_set", "scenario")
    params: dict[str, Any] = dict(result.gains)
    if controller != "pid":
        params.update(nominal_estimates(sc.plant_parameters))
    cases = "robust" if options.robust else "nominal-plant"
    objective = cases if options.objective == "robust" else f"{options.objective} ({cases})"
    desc = (f"{controller.upper()} tuned by ehss tune on {Path(str(source)).name} "
            f"(plant set {set_name}, {sc.stop_time:g} s, {objective} cost): cost "
            f"{result.cost:.4g} after {result.evaluations} candidates, seed {options.seed}")
    header = ["Written by `ehss tune`.",
              objective_description(options.objective)[:200] + " ...",
              f"Record: {name}.tuning.json"]
    path = write_preset(name, controller, desc, params, header, preset_dir)
    runs_per = len(problem.runs(result.gains))
    record = {**result.as_dict(), "scenario": Path(str(source)).name, "param_set": set_name,
              "horizon_s": sc.stop_time, "population": options.population,
              "generations": options.generations, "objective": objective,
              "objective_name": options.objective,
              "population_rule": _population_rule(controller, options),
              "robust_cases": list(problem.cases),
              "gain_check": list(problem.gain_checks) if problem.gain_check else None,
              "runs_per_candidate": runs_per,
              "chain": options.chain, "fmu_pair": session.pair,
              "tuned_parameters": sorted(result.gains), "gains": result.gains,
              "plant_h_max_s": options.h_max, "command": command,
              "start": {**{k: v for k, v in start.items() if k != "values"},
                        "coordinates": dict(start["values"]), "cost": result.start_cost,
                        "is_best": result.start_cost == result.cost},
              "history": list(result.history),
              "candidate_costs": [round(h, 6) for h in result.candidate_costs]}
    tuning_record_path(name, preset_dir).write_text(json.dumps(record, indent=2) + "\n")
    return result, path


def start_inputs(session: StudySession, source: str | Path, controller: str,
                 plant_set: str | None, options: TuningOptions) -> dict[str, Any]:
    """What a rule-based start design of ``controller`` needs from the tuning's scenario
    (``orchestration.apps.linear.design``; ``ehss tune`` passes it on): the resolved
    ``scenario``, the operating position ``x_op`` [m] (the trajectory's ``offset``, else
    the middle of its range over the horizon), the speed per volt ``vel_per_volt``
    [m/s/V] of the search scales, the trajectory's ``peak_speed`` [m/s] over the horizon,
    the robust set's relative ``spread`` and the chain's position resolution ``x_res`` [m]
    (the default chain's where the chain's sensor is ideal)."""
    import numpy as np

    from orchestration.apps.study.define.chain import POSITION_RESOLUTION
    from orchestration.apps.study.define.plants import ROBUST_SPREAD
    from orchestration.master.actions.trajectories import TRAJECTORIES

    sc = session.scenario(str(source), plant_set, controller, options.horizon)
    t = np.arange(sc.n_steps + 1) * sc.step
    samples = TRAJECTORIES.sample(sc.trajectory, t)
    offset = sc.trajectory.get("offset")
    x_op = float(offset) if offset is not None else \
        0.5 * (float(samples[:, 0].min()) + float(samples[:, 0].max()))
    return {"scenario": sc, "x_op": x_op, "vel_per_volt": scales_for(sc).vel_per_volt,
            "peak_speed": float(np.max(np.abs(samples[:, 1]))), "spread": ROBUST_SPREAD,
            "x_res": CHAINS[options.chain].plant.get("x_res", 0.0) or POSITION_RESOLUTION}


def time_candidate(session: StudySession, source: str | Path, controller: str,
                   plant_set: str | None, options: TuningOptions,
                   coords: Mapping[str, float] | None = None, *,
                   executor: Executor | None = None, copies: int = 1) -> tuple[float, int]:
    """(wall time per candidate [s], runs per candidate) of robust evaluations of
    ``coords`` (default: the FMU's documented defaults): ``copies`` of them as one batch
    on ``executor`` (default ``session``, in this process), timed on the second of two
    batches (the first loads the FMUs), divided by ``copies``. ``ehss tune``'s time
    estimate, with ``copies`` = the number of workers."""
    import time

    problem = tuning_problem(session, source, controller, plant_set, options)
    point = dict(coords) if coords is not None else default_start(controller)
    run = executor if executor is not None else session
    jobs = [(problem, point)] * max(1, copies)
    run.map(evaluate_candidate, jobs)
    t0 = time.perf_counter()
    run.map(evaluate_candidate, jobs)
    return (time.perf_counter() - t0) / len(jobs), len(problem.runs(problem.gains(point)))
