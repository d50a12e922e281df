"""The one public run entry of the orchestrator: :func:`simulate`, as FMPy's ``simulate_fmu``.

    from orchestration.api import ScenarioRunner, simulate

    result = simulate("scenarios/paper_no_load.toml", overrides={"stop_time": 2.0})
    print(result.status, result.metrics["rms_e"])

    with ScenarioRunner() as runner:                      # keeps its FMU instances
        for ps in (3e6, 4e6, 5e6):
            result = simulate("scenarios/paper_no_load.toml", runner=runner,
                              overrides={"plant.parameters.ps": ps, "stop_time": 2.0})

A scenario (a TOML file, a dict of its content, or a loaded
:class:`~orchestration.scenario.Scenario`) runs on the system it describes with its driven
inputs, metrics and acceptance rules; a
:class:`~orchestration.master.system.SystemStructure` (for example one read from an SSP
package) runs on its own on the time grid the keywords give. Reuse is a keyword:
``runner`` (a :class:`ScenarioRunner`) keeps one
:class:`~orchestration.master.execution.Runner` per set of FMU files, so repeated runs
(tuning, sweeps, the study) reuse the instantiated FMUs through ``fmi2Reset``. Results are
identical between a fresh runner and a reused one (tested).
"""

from __future__ import annotations

import difflib
import functools
import platform
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from orchestration.errors import UserInputError, shown
from orchestration.files import jsonable
from orchestration.master.actions import SampledInputs
from orchestration.master.algorithm import ALGORITHMS, GAUSS_SEIDEL, exact_steps, time_grid
from orchestration.master.execution import FAILED, Runner, SimulationResult
from orchestration.master.limits import DEFAULT_LIMITS, Limits
from orchestration.master.model_description import check_system, output_names
from orchestration.master.observers import Observer
from orchestration.master.system import CONTROLLER, SystemStructure
from orchestration.results.acceptance import check_acceptance
from orchestration.results.metrics import compute_metrics, metric_names
from orchestration.scenario import Scenario, build_system, load_scenario, scenario_inputs

#: ``RunResult.status`` values.
PASSED = "passed"          # ran to the stop time and every acceptance rule passed
COMPLETED = "completed"    # ran to the stop time, and the scenario has no acceptance rules
REJECTED = "rejected"      # ran to the stop time, some acceptance rule failed
# FAILED = "failed"        # stopped early: an FMU error or a NaN (``message`` says which)

#: The note beside :data:`COMPLETED` (metrics ``acceptance_note``, the CLI summaries).
NO_ACCEPTANCE_RULES = "no acceptance rules"

__all__ = ["COMPLETED", "FAILED", "NO_ACCEPTANCE_RULES", "PASSED", "REJECTED", "RunResult",
           "ScenarioRunner", "simulate"]


@dataclass
class RunResult:
    """One run.

    Attributes:
        scenario: the resolved :class:`~orchestration.scenario.Scenario` (None for a
            system run).
        frame: results, one row per step, ``time`` first (see SimulationResult.frame).
        metrics: :func:`~orchestration.results.metrics.compute_metrics` plus ``status``
            (and, for a scenario, ``acceptance`` and ``acceptance_passed``).
        status: ``"passed"`` (every acceptance rule passed), ``"completed"`` (ran to the
            stop time, the scenario has no acceptance rules), ``"rejected"`` (an
            acceptance rule failed) or ``"failed"``.
        message: why it failed (time and the FMU's message), else "".
        run_info: the provenance written to run.json (scenario, FMUs, versions, timing).
        name: the scenario's or the system's name; ``label`` says what ran (the
            controller algorithm of a scenario).
        simulation: the master's own result (wall time, FMU log, overruns).
    """

    scenario: Scenario | None
    frame: pd.DataFrame
    metrics: dict[str, Any]
    status: str
    message: str
    run_info: dict[str, Any] = field(default_factory=dict)
    name: str = ""
    label: str = ""
    simulation: SimulationResult | None = None

    @property
    def ok(self) -> bool:
        """Ran to the stop time, and no acceptance rule failed (passed or completed)."""
        return self.status in (PASSED, COMPLETED)


@functools.cache
def package_versions() -> dict[str, str]:
    """Versions of the packages a run depends on (looked up once per process)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("ehss-cosim", "fmpy", "pythonfmu", "numpy", "pandas", "scipy"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


class ScenarioRunner:
    """Keeps FMU instances between runs: pass it as :func:`simulate`'s ``runner``.

    One :class:`~orchestration.master.execution.Runner` per set of FMU files (path and
    modification time); use as a context manager, or call :meth:`close`.
    """

    def __init__(self) -> None:
        self._runners: dict[tuple, Runner] = {}

    def runner_for(self, system: SystemStructure, context: str) -> Runner:
        """The runner of ``system``'s FMU files (instantiated on first use)."""
        key = tuple(sorted((n, str(c.fmu_path.resolve()), c.fmu_path.stat().st_mtime_ns)
                           for n, c in system.components.items()
                           if c.fmu_path.is_file()))
        runner = self._runners.get(key)
        if runner is None or len(key) != len(system.components):
            runner = Runner(system, context=context)
            self._runners[key] = runner
        runner.context = context
        return runner

    def close(self) -> None:
        """Free every FMU instance."""
        for runner in self._runners.values():
            runner.close()
        self._runners.clear()

    def __enter__(self) -> ScenarioRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def simulate(scenario_or_system: str | Path | Mapping[str, Any] | Scenario | SystemStructure,
             *, overrides: Mapping[str, Any] | Sequence[str] | None = None,
             start_values: Mapping[str, Mapping[str, float | int | bool]] | None = None,
             runner: ScenarioRunner | None = None, record: Sequence[str] | None = None,
             observers: Sequence[Observer] = (), realtime: float | None = None,
             transient_time: float = 1.0, stop_time: float | None = None,
             step: float | None = None, start_time: float | None = None,
             algorithm: str | None = None, name: str = "system",
             source: str | None = None, limits: Limits = DEFAULT_LIMITS) -> RunResult:
    """Run a scenario or a system once and return its :class:`RunResult`.

    Args:
        scenario_or_system: a scenario TOML path, a dict of a scenario's content, a loaded
            :class:`~orchestration.scenario.Scenario`, or a
            :class:`~orchestration.master.system.SystemStructure` (its components'
            parameters as start values, no driven inputs).
        overrides: for a scenario file or dict: dotted keys applied before validation
            (``{"plant.parameters.ps": 5e6}``, or ``'key=value'`` strings as
            ``ehss run --set`` takes them).
        start_values: per component, parameter values set on top of the scenario's
            (``{"controller": {"Kp": 10.0}}``), as FMPy's ``start_values``.
        runner: a :class:`ScenarioRunner` whose FMU instances the run reuses (default: a
            fresh one, freed afterwards).
        record: ``component.variable`` names to record (default: the scenario's
            ``[record]``, else every Real output).
        observers: called between chunks of steps (see
            :class:`~orchestration.master.observers.Observer`).
        realtime: pace to the wall clock at this factor (1.0 = real time).
        transient_time: start of the window of ``max_abs_e_after_transient``, s.
        stop_time, step, start_time, algorithm: the time grid (s) and ``"gauss-seidel"``
            or ``"jacobi"`` of a system run (a scenario has its own; set them through
            ``overrides``).
        name: the name of a system run (in its results); ``source``: where it comes from
            (a file, for messages; default ``name``).
        limits: the work the run may ask for (steps, record memory, inner steps of the
            project's FMUs), see :class:`~orchestration.master.limits.Limits`.

    Raises ``UserInputError`` for bad input (scenario, system or FMUs, acceptance rules
    that name no recorded signal or no metric, a run above ``limits``), before anything
    runs; a numerical failure is a result with status ``"failed"``, not an exception.
    """
    own = runner is None
    runner = runner if runner is not None else ScenarioRunner()
    try:
        if isinstance(scenario_or_system, SystemStructure):
            if overrides:
                raise ValueError("overrides are scenario keys; a system takes start_values")
            return _simulate_system(scenario_or_system, start_values, runner, record,
                                    observers, realtime, transient_time, stop_time, step,
                                    start_time, algorithm, name, source or name, limits)
        if any(v is not None for v in (stop_time, step, start_time, algorithm)):
            raise ValueError("a scenario has its own time grid and algorithm: set them "
                             "with overrides")
        scenario = scenario_or_system
        if not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario, overrides, limits=limits)
        elif overrides:
            raise ValueError("overrides apply to a scenario file or dict, not to a loaded "
                             "Scenario")
        else:
            limits.check_steps(scenario.n_steps, scenario.source)
        return _simulate_scenario(scenario, start_values, runner, record, observers,
                                  realtime, transient_time, limits)
    finally:
        if own:
            runner.close()


def _simulate_scenario(scenario: Scenario, start_values: Mapping | None,
                       runner: ScenarioRunner, record: Sequence[str] | None,
                       observers: Sequence[Observer], realtime: float | None,
                       transient_time: float, limits: Limits = DEFAULT_LIMITS) -> RunResult:
    system = build_system(scenario)
    _set_start_values(system, start_values)
    times = time_grid(scenario.n_steps, scenario.step_num, scenario.step_den)
    inputs = scenario_inputs(scenario, times)
    # every check of the FMUs and the rules before any FMU is loaded
    infos = check_system(system, _targets(inputs), scenario.source,
                         grid=(scenario.n_steps, scenario.step), limits=limits)
    record = _acceptance_record(scenario, output_names(system, infos), inputs,
                                scenario.record if record is None else record)
    master = runner.runner_for(system, scenario.source)
    started = time.time()
    sim = master.simulate(system, inputs, times, scenario.step, scenario.algorithm,
                          record, observers, realtime, limits)
    u_max = system.components[CONTROLLER].parameters.get(
        "u_max", _start_value(master, CONTROLLER, "u_max"))
    metrics = compute_metrics(sim.frame, scenario.step, transient_time, u_max)
    acceptance = check_acceptance(sim.frame, metrics, scenario.acceptance)
    metrics["acceptance"] = acceptance
    metrics["acceptance_passed"] = all(r["passed"] for r in acceptance)
    if sim.status == FAILED:
        status = FAILED
    elif not acceptance:
        status = COMPLETED
        metrics["acceptance_note"] = NO_ACCEPTANCE_RULES
    else:
        status = PASSED if metrics["acceptance_passed"] else REJECTED
    metrics["status"] = status
    run_info = {
        "scenario": jsonable(scenario.resolved),
        "scenario_source": scenario.source,
        "controller_algorithm": scenario.controller_algorithm,
        **_provenance(master, sim, scenario.algorithm, scenario.step, scenario.n_steps,
                      started, realtime, status),
    }
    return RunResult(scenario, sim.frame, metrics, status, sim.message, run_info,
                     name=scenario.name, label=scenario.controller_algorithm, simulation=sim)


def _simulate_system(system: SystemStructure, start_values: Mapping | None,
                     runner: ScenarioRunner, record: Sequence[str] | None,
                     observers: Sequence[Observer], realtime: float | None,
                     transient_time: float, stop_time: float | None, step: float | None,
                     start_time: float | None, algorithm: str | None,
                     name: str, source: str, limits: Limits = DEFAULT_LIMITS) -> RunResult:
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
    _set_start_values(system, start_values)
    n_steps, num, den = steps
    limits.check_steps(n_steps, source)
    check_system(system, context=source, grid=(n_steps, step), limits=limits)
    times = time_grid(n_steps, num, den, start)
    master = runner.runner_for(system, source)
    started = time.time()
    sim = master.simulate(system, [], times, step, algorithm, record, observers, realtime,
                          limits)
    metrics = compute_metrics(sim.frame, step, transient_time)
    status = FAILED if sim.status == FAILED else COMPLETED  # a system has no acceptance rules
    metrics["status"] = status
    if status == COMPLETED:
        metrics["acceptance_note"] = NO_ACCEPTANCE_RULES
    run_info = {"system": name, **_provenance(master, sim, algorithm, step, n_steps, started,
                                              realtime, status)}
    return RunResult(None, sim.frame, metrics, status, sim.message, run_info, name=name,
                     label="system", simulation=sim)


def _targets(inputs: Sequence[SampledInputs]) -> dict[str, list[str]]:
    """Component -> the canonical inputs the scenario drives."""
    targets: dict[str, list[str]] = {}
    for sampled in inputs:
        targets.setdefault(sampled.component, []).extend(sampled.variables)
    return targets


def _acceptance_record(scenario: Scenario, outputs: Mapping[str, Sequence[str]],
                       inputs: Sequence[SampledInputs],
                       record: Sequence[str] | None) -> list[str] | None:
    """The variables to record: ``record`` (None: every output) plus the signals the
    acceptance rules judge, so that a rule is never failed for want of a column.

    Raises one ``UserInputError`` naming the rules' keys if a rule names a signal that is
    neither a driven input nor an output (``outputs``: per component, its canonical Real
    outputs) or a metric the run does not compute, before anything runs.
    """
    if not scenario.acceptance:
        return None if record is None else list(record)
    signals = {"time"} | {f"{s.component}.{v}" for s in inputs for v in s.variables}
    every_output = {f"{c}.{v}" for c, names in outputs.items() for v in names}
    signals |= every_output
    judged = [rule["signal"] for rule in scenario.acceptance if "signal" in rule]
    if record is not None:
        record = list(record) + [s for s in judged if s in every_output and s not in record]
        recorded = signals - every_output | set(record) & every_output
    else:
        recorded = signals
    metrics = metric_names(recorded)
    everything = scenario.resolved.get("acceptance", [])
    problems = []
    for n, rule in enumerate(scenario.acceptance):
        i = next((j for j, r in enumerate(everything) if r is rule), n)
        for key, known, what in (("signal", signals, "recorded signal"),
                                 ("metric", metrics, "metric")):
            if key not in rule or rule[key] in known:
                continue
            near = difflib.get_close_matches(str(rule[key]), sorted(known), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            problems.append(f"key 'acceptance[{i}].{key}': no {what} {shown(rule[key])}"
                            f"{hint}")
    if problems:
        raise UserInputError.collected(scenario.source, problems)
    return record


def _set_start_values(system: SystemStructure, start_values: Mapping | None) -> None:
    for comp, values in (start_values or {}).items():
        if comp not in system.components:
            raise UserInputError(f"start_values: no component {comp!r} (expected one of "
                                 f"{', '.join(system.components)})")
        system.components[comp].parameters.update(values)
        for name in values:  # set here, not where the scenario wrote it
            system.components[comp].sources.pop(name, None)


def _provenance(master: Runner, sim: SimulationResult, algorithm: str, step: float,
                n_steps: int, started: float, realtime: float | None,
                status: str) -> dict[str, Any]:
    """What ran, with which FMUs and versions, and how long it took (run.json).

    ``parameters`` holds the values the FMUs hold after initialisation, read back
    (empty for a component whose initialisation failed before the read-back);
    ``parameters_set`` the values the master set.
    """
    system = master.system
    return {
        "parameters": {n: sim.parameters.get(n, {}) for n in system.components},
        "parameters_set": {n: dict(c.parameters) for n, c in system.components.items()},
        "connections": [str(c) for c in system.connections],
        "stepping": {"algorithm": algorithm, "step": step, "n_steps": n_steps,
                     "order": system.stepping_order()},
        "fmus": sim.fmus,
        "versions": package_versions(),
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
        "wall_time_s": sim.wall_time,
        "realtime_factor": sim.realtime_factor,
        "realtime": {"factor": realtime, "overruns": sim.overruns} if realtime else None,
        "status": status,
        "message": sim.message,
        "fmu_log_tail": {n: msgs[-5:] for n, msgs in sim.log.items() if msgs},
    }


def _start_value(runner: Runner, comp: str, name: str) -> float | None:
    info = runner.infos.get(comp)
    if info is None:
        return None
    var = info.variables.get(runner.system.components[comp].fmu_name(name))
    try:
        return float(var.start) if var is not None and var.start is not None else None
    except (TypeError, ValueError):
        return None
