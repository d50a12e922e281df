"""A run, planned and checked: a scenario or a system on its grid, before anything runs.

:func:`plan_run` is the scenario layer's half of :func:`orchestration.api.prepare`: it
loads a scenario (or takes a system as it is), takes its driven inputs as functions of
time (:func:`input_profiles`), builds its system (:func:`build_system`), has the master's
actions sample the inputs on the time grid, and checks everything against the FMUs once
(:func:`~orchestration.master.model_description.check_system`, with the accept rules of
the project's FMUs from :mod:`.project_models`), so that the :class:`RunPlan` it returns
goes to the master's runner as it is. A scenario loaded again equal to one planned
before gets that plan again, unchecked (:data:`_PLANS`).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.errors import UserInputError
from orchestration.master.actions import (
    InputProfile,
    SampledInputs,
    force_samples,
    sampled_inputs,
    trajectory_samples,
)
from orchestration.master.actions.registry import TableFileError
from orchestration.master.algorithm import ALGORITHMS, GAUSS_SEIDEL, exact_steps, time_grid
from orchestration.master.limits import DEFAULT_LIMITS, Limits
from orchestration.master.model_description import FmuInfo, check_system, run_value
from orchestration.master.system import SystemStructure
from orchestration.scenario.loader import Scenario, load_scenario
from orchestration.scenario.project_models import (
    COMMAND_LIMIT,
    CONTROLLER,
    PLANT,
    REFERENCE_INPUTS,
    default_system,
    project_rules,
)


@dataclass
class RunPlan:
    """One checked run: what the master's runner takes, and what judging it needs.

    Attributes:
        system: the system with this run's parameter values; ``infos`` its FMUs' model
            descriptions (from the check).
        inputs: the driven inputs, sampled at every grid time ``times`` [s] (t_0 .. t_n,
            ``step`` [s] apart, ``n_steps`` = n), stepped by ``algorithm``.
        record: ``component.variable`` names to record (None: every Real output; a
            scenario's default is its ``[record]``).
        context: the file or name messages start with; ``limits``: the run's work limits.
        scenario: the resolved scenario (None for a system run); ``name`` and ``label``
            say what ran (the scenario's name and controller algorithm, or the system's
            name and ``"system"``).
        u_max: the controller's command limit [V] for the saturation metrics (None: none).
        driven: component -> the canonical inputs the driven inputs set.
    """

    system: SystemStructure
    infos: dict[str, FmuInfo]
    inputs: list[SampledInputs]
    times: np.ndarray
    step: float
    n_steps: int
    algorithm: str
    record: list[str] | None
    context: str
    limits: Limits
    scenario: Scenario | None
    name: str
    label: str
    u_max: float | None = None
    driven: dict[str, list[str]] = field(default_factory=dict)


def plan_run(scenario_or_system: str | Path | Mapping[str, Any] | Scenario | SystemStructure,
             *, overrides: Mapping[str, Any] | Sequence[str] | None = None,
             start_values: Mapping[str, Mapping[str, float | int | bool]] | None = None,
             record: Sequence[str] | None = None, stop_time: float | None = None,
             step: float | None = None, start_time: float | None = None,
             algorithm: str | None = None, name: str = "system", source: str | None = None,
             limits: Limits = DEFAULT_LIMITS) -> RunPlan:
    """The checked :class:`RunPlan` of a scenario or a system (the keywords as
    :func:`orchestration.api.simulate` takes them). Raises ``UserInputError`` for bad
    input, naming the file and the key, before anything is instantiated."""
    if isinstance(scenario_or_system, SystemStructure):
        if overrides:
            raise ValueError("overrides are scenario keys; a system takes start_values")
        scenario, system = None, scenario_or_system
        context = source or name
        n_steps, num, den, start, algorithm = _system_grid(context, stop_time, step,
                                                           start_time, algorithm)
        label, profiles, key = "system", [], None
    else:
        if any(v is not None for v in (stop_time, step, start_time, algorithm)):
            raise ValueError("a scenario has its own time grid and algorithm: set them "
                             "with overrides")
        scenario = _scenario(scenario_or_system, overrides, limits)
        key = _plan_key(scenario, start_values, record, limits)
        kept = _PLANS.get(key) if key is not None else None
        if kept is not None and kept[0] == scenario:  # checked before: the same run
            return dataclasses.replace(kept[1], scenario=scenario)
        profiles = input_profiles(scenario)
        system = build_system(scenario)
        context, name, label = scenario.source, scenario.name, scenario.controller_algorithm
        n_steps, step, algorithm = scenario.n_steps, scenario.step, scenario.algorithm
        num, den, start = scenario.step_num, scenario.step_den, 0.0
        record = scenario.record if record is None else record
    system.set_start_values(start_values or {})
    limits.check_steps(n_steps, context)
    times = time_grid(n_steps, num, den, start)
    inputs = sampled_inputs(profiles, times)
    driven: dict[str, list[str]] = {}  # component -> the canonical inputs driven
    for sampled in inputs:
        driven.setdefault(sampled.component, []).extend(sampled.variables)
    # every check of the FMUs and the rules before any FMU is loaded
    infos = check_system(system, driven, context, grid=(n_steps, step), limits=limits,
                         rules=project_rules())
    u_max = None if scenario is None else run_value(system, infos, *COMMAND_LIMIT)
    plan = RunPlan(system, infos, inputs, times, step, n_steps, algorithm,
                   None if record is None else list(record), context, limits, scenario,
                   name, label, u_max, driven)
    if key is not None:
        if len(_PLANS) >= _PLANS_MAX:
            del _PLANS[next(iter(_PLANS))]
        _PLANS[key] = (scenario, dataclasses.replace(plan))
    return plan


#: Checked plans of scenarios, by :func:`_plan_key`, with the scenario they were made of:
#: a scenario loaded again equal to one planned before (same values, files and presets as
#: loaded, FMU files unchanged) is not built, sampled and checked again. Bounded: the
#: oldest goes first. The system of a kept plan is never changed: a run with other values
#: runs a copy (:meth:`~orchestration.master.system.SystemStructure.with_start_values`).
_PLANS: dict[tuple[Any, ...], tuple[Scenario, RunPlan]] = {}
_PLANS_MAX = 16


def _plan_key(scenario: Scenario, start_values: Mapping[str, Any] | None,
              record: Sequence[str] | None, limits: Limits) -> tuple[Any, ...] | None:
    """What, besides the scenario itself, decides the plan of a scenario run: the start
    values and record asked for, the limits and the versions (path, modification time,
    size) of its FMU files; None for a scenario that reads a table file (read anew each
    run) or whose FMU files cannot be read (the check reports them)."""
    if _from_file(scenario.trajectory) or _from_file(scenario.forces):
        return None
    try:
        files = tuple((str(p), st.st_mtime_ns, st.st_size) for p in
                      (scenario.plant_fmu, scenario.controller_fmu) for st in (p.stat(),))
    except OSError:
        return None
    return (scenario.source, repr(start_values), None if record is None else tuple(record),
            limits, files)


def checked_values(plan: RunPlan, system: SystemStructure, checked: bool = False
                   ) -> float | None:
    """The command limit ``u_max`` [V] of ``system`` (``plan``'s system with other
    parameter values, :meth:`~orchestration.master.system.SystemStructure.with_start_values`),
    after checking its values against the FMUs and the project's rules as
    :func:`plan_run` checks them (a ``UserInputError``), unless ``checked``."""
    if not checked:
        check_system(system, plan.driven, plan.context, grid=(plan.n_steps, plan.step),
                     limits=plan.limits, rules=project_rules())
    return None if plan.scenario is None else run_value(system, plan.infos, *COMMAND_LIMIT)


def _scenario(source: str | Path | Mapping[str, Any] | Scenario,
              overrides: Mapping[str, Any] | Sequence[str] | None, limits: Limits
              ) -> Scenario:
    """``source`` loaded with ``overrides`` (a loaded :class:`Scenario` takes none)."""
    if not isinstance(source, Scenario):
        return load_scenario(source, overrides, limits=limits)
    if overrides:
        raise ValueError("overrides apply to a scenario file or dict, not to a loaded "
                         "Scenario")
    return source


def _system_grid(source: str, stop_time: float | None, step: float | None,
                 start_time: float | None, algorithm: str | None
                 ) -> tuple[int, int, int, float, str]:
    """(n_steps, the step as a fraction num / den [s], start time [s], algorithm) of a
    system run from the keywords of :func:`plan_run`; ``UserInputError`` naming ``source``
    if they make no grid."""
    start = 0.0 if start_time is None else start_time
    algorithm = GAUSS_SEIDEL if algorithm is None else algorithm
    if algorithm not in ALGORITHMS:
        raise UserInputError(f"{source}: algorithm: expected one of "
                             f"{', '.join(ALGORITHMS)}, got {algorithm!r}")
    if stop_time is None or step is None or not step > 0:
        raise UserInputError(f"{source}: expected stop_time and a step > 0 s for a system run")
    steps = exact_steps(start, stop_time, step)
    if steps is None or steps[0] <= 0:
        raise UserInputError(f"{source}: step {step!r} s does not divide stop_time - "
                             f"start_time = {stop_time - start!r} s into a whole number of "
                             f"steps")
    n_steps, num, den = steps
    return n_steps, num, den, start, algorithm


def build_system(scenario: Scenario) -> SystemStructure:
    """The default two-FMU system with the scenario's FMUs, name maps and parameters."""
    system = default_system(scenario.plant_fmu, scenario.controller_fmu,
                            scenario.plant_name_map, scenario.controller_name_map)
    system.components[CONTROLLER].parameters.update(scenario.controller_parameters)
    system.components[PLANT].parameters.update(scenario.plant_parameters)
    for name, sources in scenario.parameter_sources.items():
        system.components[name].sources.update(sources)
    return system


def input_profiles(scenario: Scenario) -> list[InputProfile]:
    """The default system's driven inputs as functions of time: the controller's reference
    (x_d and three derivatives), and the plant's F_ext if there is any force.

    Sampled, a CSV table that cannot be used, or a profile whose samples are not finite
    numbers (an amplitude or a frequency so large that they overflow), is a
    ``UserInputError`` naming the file and the key.
    """
    profiles = [InputProfile(CONTROLLER, REFERENCE_INPUTS, functools.partial(
        _samples, scenario.source, "trajectory", trajectory_samples, scenario.trajectory))]
    if scenario.forces:
        profiles.append(InputProfile(PLANT, ("F_ext",), functools.partial(
            _samples, scenario.source, "disturbance.force", force_samples, scenario.forces)))
    return profiles


def scenario_inputs(scenario: Scenario, t: np.ndarray) -> list[SampledInputs]:
    """The default system's driven inputs (:func:`input_profiles`) sampled on the grid
    times ``t`` [s]."""
    return sampled_inputs(input_profiles(scenario), t)


#: Samples of a profile by (its key, the profile, the grid's length and ends), with their
#: grid: the runs of a sweep or a tuning that share them sample them once (read-only
#: arrays; the grid is compared whole before they are reused). Profiles read from a table
#: file are sampled anew each time (the file may change). Bounded: the oldest goes first.
_SAMPLED: dict[tuple[Any, ...], tuple[np.ndarray, np.ndarray]] = {}
_SAMPLED_MAX = 32


def _samples(source: str, key: str, sample: Any, spec: Any, t: np.ndarray) -> np.ndarray:
    """``sample(spec, t)`` as a C-contiguous array, finite, or a ``UserInputError`` naming
    ``key`` of the scenario ``source``; kept for the next call with the same profile and
    grid (:data:`_SAMPLED`)."""
    cache = (key, repr(spec), len(t), float(t[0]) if len(t) else 0.0,
             float(t[-1]) if len(t) else 0.0)
    kept = _SAMPLED.get(cache)
    if kept is not None and np.array_equal(kept[0], t):
        return kept[1]
    try:
        with np.errstate(all="ignore"):
            values = np.ascontiguousarray(sample(spec, t))
    except TableFileError as exc:
        raise _table_error(key, exc) from None
    except (OverflowError, ValueError, ZeroDivisionError) as exc:
        raise UserInputError(f"{source}: key '{key}': cannot be sampled on the "
                             f"grid ({exc})") from None
    if not np.all(np.isfinite(values)):
        raise UserInputError(f"{source}: key '{key}': the profile is not finite on "
                             f"the grid (its values or derivatives overflow; expected "
                             f"smaller amplitudes, frequencies or rates)")
    if not _from_file(spec):
        values.flags.writeable = False
        if len(_SAMPLED) >= _SAMPLED_MAX:
            del _SAMPLED[next(iter(_SAMPLED))]
        _SAMPLED[cache] = (np.array(t), values)
    return values


def _from_file(spec: dict[str, Any] | list[dict[str, Any]]) -> bool:
    """True if the profile ``spec`` (a trajectory table, or a list of force tables) reads
    a table file."""
    return "file" in spec if isinstance(spec, dict) else any("file" in f for f in spec)


def _table_error(key: str, exc: TableFileError) -> UserInputError:
    return UserInputError(f"{exc.path}: key '{key}.file': {exc}".replace("\n", " "))
