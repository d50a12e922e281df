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

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from orchestration.files import jsonable
from orchestration.master.execution import CompiledRun, ScenarioRunner, SimulationResult
from orchestration.master.limits import DEFAULT_LIMITS, Limits
from orchestration.master.model_description import output_names
from orchestration.master.observers import Observer
from orchestration.master.system import SystemStructure
from orchestration.results.acceptance import (
    COMPLETED,
    FAILED,
    NO_ACCEPTANCE_RULES,
    PASSED,
    REJECTED,
    acceptance_record,
    judge,
)
from orchestration.results.provenance import provenance
from orchestration.scenario import Scenario
from orchestration.scenario.plan import RunPlan, checked_values, plan_run

__all__ = ["COMPLETED", "FAILED", "NO_ACCEPTANCE_RULES", "PASSED", "REJECTED", "PreparedRun",
           "RunResult", "ScenarioRunner", "prepare", "simulate"]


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
    The run is :func:`prepare` d, then its :meth:`PreparedRun.run` executes it once.
    """
    own = runner is None
    runner = runner if runner is not None else ScenarioRunner()
    try:
        prepared = prepare(scenario_or_system, overrides=overrides,
                           start_values=start_values, runner=runner, record=record,
                           transient_time=transient_time, stop_time=stop_time, step=step,
                           start_time=start_time, algorithm=algorithm, name=name,
                           source=source, limits=limits)
        return prepared.run(observers=observers, realtime=realtime)
    finally:
        if own:
            runner.close()


def prepare(scenario_or_system: str | Path | Mapping[str, Any] | Scenario | SystemStructure,
            *, runner: ScenarioRunner,
            overrides: Mapping[str, Any] | Sequence[str] | None = None,
            start_values: Mapping[str, Mapping[str, float | int | bool]] | None = None,
            record: Sequence[str] | None = None, transient_time: float = 1.0,
            stop_time: float | None = None, step: float | None = None,
            start_time: float | None = None, algorithm: str | None = None,
            name: str = "system", source: str | None = None,
            limits: Limits = DEFAULT_LIMITS) -> PreparedRun:
    """A run prepared once on ``runner``'s FMU instances, to execute any number of times
    with :meth:`PreparedRun.run` (the keywords as :func:`simulate` takes them).

    The scenario is loaded, its system built and its driven inputs sampled, everything is
    checked against the FMUs once (:func:`~orchestration.scenario.plan.plan_run`), the
    record the acceptance rules need and the command limit are settled, and the master
    compiles the run (:meth:`~orchestration.master.execution.Runner.compile`). Raises
    ``UserInputError`` for bad input, before anything runs.
    """
    plan = plan_run(scenario_or_system, overrides=overrides, start_values=start_values,
                    record=record, stop_time=stop_time, step=step, start_time=start_time,
                    algorithm=algorithm, name=name, source=source, limits=limits)
    scenario = plan.scenario
    if scenario is not None:
        plan.record = acceptance_record(
            scenario.acceptance, scenario.resolved.get("acceptance", []), plan.context,
            output_names(plan.system, plan.infos),
            [f"{s.component}.{v}" for s in plan.inputs for v in s.variables], plan.record)
    # a scenario's plan is never changed (runs with other values run a copy), so the
    # runner may give the compiled run of a plan kept for reuse again
    compiled = runner.compiled(plan.system, plan.inputs, plan.times, plan.step,
                               plan.algorithm, plan.record, plan.limits, plan.context,
                               plan.infos, fixed=scenario is not None)
    return PreparedRun(plan, compiled, transient_time)


@dataclass
class PreparedRun:
    """A checked, compiled run (made by :func:`prepare`): :meth:`run` executes it.

    Attributes:
        plan: the scenario layer's checked :class:`~orchestration.scenario.plan.RunPlan`
            (system, driven inputs, grid, record, command limit).
        compiled: the master's :class:`~orchestration.master.execution.CompiledRun`.
        transient_time: start of the window of ``max_abs_e_after_transient``, s.
    """

    plan: RunPlan
    compiled: CompiledRun
    transient_time: float = 1.0

    def run(self, start_values: Mapping[str, Mapping[str, float | int | bool]] | None = None,
            *, observers: Sequence[Observer] = (), realtime: float | None = None,
            checked: bool = False) -> RunResult:
        """Execute the run once and judge it.

        ``start_values``: per component, parameter values on top of the prepared ones
        (as :func:`simulate` takes them), checked against the FMUs and their rules first
        (a ``UserInputError`` before anything runs) unless ``checked`` says the caller
        checked this very system already (a sweep checks every run on its client). The
        result's ``scenario`` is the prepared one; the values a run set are in its
        ``run_info["parameters_set"]``, those the FMUs held in ``run_info["parameters"]``.
        """
        plan = self.plan
        system, u_max = plan.system, plan.u_max
        if start_values:
            system = system.with_start_values(start_values)
            u_max = checked_values(plan, system, checked)
        started = time.time()
        sim = self.compiled.run(system, observers, realtime)
        scenario = plan.scenario
        metrics, status = judge(sim.frame, plan.step, self.transient_time, u_max,
                                None if scenario is None else scenario.acceptance,
                                sim.status == FAILED)
        run_info = provenance(system, sim, plan.algorithm, plan.step, plan.n_steps,
                              started, realtime, status)
        if scenario is None:
            run_info = {"system": plan.name, **run_info}
        else:
            run_info = {"scenario": jsonable(scenario.resolved),
                        "scenario_source": scenario.source,
                        "controller_algorithm": scenario.controller_algorithm, **run_info}
        return RunResult(scenario, sim.frame, metrics, status, sim.message, run_info,
                         name=plan.name, label=plan.label, simulation=sim)
