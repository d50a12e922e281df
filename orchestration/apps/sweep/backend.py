"""The real sweep backend: each run goes through the one run entry, ``api.prepare``.

:class:`MasterBackend` travels to the workers with every task (it is small: the base
scenario as a dict plus the sweep's fixed overrides). On a worker it opens one
:class:`orchestration.api.ScenarioRunner` per process, whose FMU instances are reused from
run to run through ``fmi2Reset``, and runs each variant as

    simulate(load_scenario(base, {**fixed, "controller.algorithm": controller,
                                  **parameters}), runner=runner)

so a sweep parameter is any scenario key the master's ``--set`` takes
(``plant.parameters.beta_e``, ``controller.asmc.parameters.eta``, ``sensors.seed``,
``stop_time`` ...). :meth:`MasterBackend.for_sweep` validates every run on the client
first, and the FMUs once, so bad input stops the sweep before any worker starts.

Most sweeps vary parameter values only. When every run of a sweep is its controller's
base scenario (the base with the fixed overrides and the controller) with other
parameter values, and nothing else, :meth:`MasterBackend.for_sweep` finds, from the
loader's own record of where each value is written (``Scenario.parameter_sources``), the
component parameter each varied key sets, and checks for every run that setting it gives
exactly that run's system. Then each worker loads, checks and compiles the base once
(:func:`orchestration.api.prepare`) and runs each variant as
``prepared.run({component: {parameter: value}}, checked=True)``: the same values on the
same FMUs, bit for bit, without loading and checking the scenario again per run.

Workers need the same files at the same paths as the client (the FMUs, presets, CSV
tables): true for the local cluster, and for a remote one on a shared file system.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestration.apps.sweep.sampling import RunSpec
from orchestration.apps.sweep.spec import SweepSpec
from orchestration.apps.sweep.worker import BackendResult
from orchestration.errors import UserInputError

#: Scenario key that selects the controller algorithm (asmc, smc, pid).
CONTROLLER_KEY = "controller.algorithm"


def numeric_metrics(metrics: dict[str, Any]) -> dict[str, float]:
    """The scalar numeric metrics of a master result (drops lists, strings, None, bools)."""
    return {k: float(v) for k, v in metrics.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)}


@dataclass
class MasterBackend:
    """Runs sweep variants of one base scenario on the master (see the module docstring).

    Attributes:
        scenario: the base scenario file's TOML content, as a dict.
        scenario_file: its path (for messages and as the folder of relative paths).
        fixed: the sweep's ``[sweep.set]`` overrides, applied to every run.
        key: identifies the runner to reuse: the FMU files' paths and SHA-256 digests.
        transient_time: start of ``max_abs_e_after_transient``'s window, s.
        record: what each run records (None: the scenario's ``[record]``); a sweep that
            stores no series records only the signals of the metrics
            (:data:`~orchestration.results.metrics.METRIC_SIGNALS`, and those the
            acceptance rules judge): the same metrics, fewer values fetched per step.
        parameter_keys: varied scenario key -> (component, parameter) it sets, when every
            run is its controller's base scenario with other parameter values (checked
            run by run on the client); None: each run is loaded as a scenario of its own.
    """

    scenario: dict[str, Any]
    scenario_file: str
    fixed: dict[str, Any]
    key: str
    transient_time: float = 1.0
    record: list[str] | None = None
    parameter_keys: dict[str, tuple[str, str]] | None = None

    @classmethod
    def for_sweep(cls, spec: SweepSpec, runs: list[RunSpec] | None = None) -> MasterBackend:
        """A backend for ``spec``, after checking every run's scenario and the FMUs.

        Raises :class:`UserInputError` naming the sweep file and the offending key.
        """
        from orchestration.apps.sweep.sampling import generate_runs
        from orchestration.master.model_description import (
            check_system,
            output_names,
            sha256_of,
        )
        from orchestration.results.metrics import METRIC_SIGNALS
        from orchestration.scenario import build_system, load_scenario, read_toml
        from orchestration.scenario.project_models import project_rules

        data = read_toml(spec.scenario)
        runs = runs if runs is not None else generate_runs(spec)
        backend = cls(scenario=data, scenario_file=str(spec.scenario), fixed=dict(spec.fixed),
                      key="")
        fmu_paths: dict[str, Path] = {}
        keys: dict[str, tuple[str, str]] | None = {}
        bases: dict[str | None, Any] = {}
        for run in runs:
            overrides = backend.overrides(run.controller, run.parameters)

            def invalid(exc: UserInputError, run: RunSpec = run) -> UserInputError:
                return UserInputError(
                    f"{spec.source}: run {run.run_id} (controller {run.controller}, "
                    f"{_short(run.parameters)}) is not a valid variant of the base "
                    f"scenario: {exc}")

            try:  # the file's content, read once above (as the workers get it)
                scenario = load_scenario(data, overrides, base_dir=spec.scenario.parent,
                                         label=str(spec.scenario))
            except UserInputError as exc:
                raise invalid(exc) from None
            system = build_system(scenario)
            try:  # the model descriptions are read once; the values of every run checked
                infos = check_system(system, context=scenario.source,
                                     grid=(scenario.n_steps, scenario.step),
                                     rules=project_rules())
            except UserInputError as exc:
                raise invalid(exc) from None
            if not spec.output.series and backend.record is None:
                outputs = {f"{c}.{v}" for c, names in output_names(system, infos).items()
                           for v in names}
                backend.record = [s for s in METRIC_SIGNALS if s in outputs]
            fmu_paths.update({n: c.fmu_path for n, c in system.components.items()})
            if keys is not None:
                if run.controller not in bases:
                    bases[run.controller] = _base(backend, data, spec, run.controller)
                keys = _parameter_keys(bases[run.controller], scenario, system,
                                       run.parameters, keys)
        backend.parameter_keys = keys
        digest = hashlib.sha256()
        for name in sorted(fmu_paths):
            path = fmu_paths[name].resolve()
            digest.update(f"{name}={path}:{sha256_of(path)};".encode())
        backend.key = digest.hexdigest()[:16]
        return backend

    def overrides(self, controller: str | None, parameters: dict[str, Any]) -> dict[str, Any]:
        """The dotted-key overrides of one run: fixed ones, controller, varied ones."""
        out = dict(self.fixed)
        if controller is not None:
            out[CONTROLLER_KEY] = controller
        out.update(parameters)
        return out

    # -- the RunBackend protocol -------------------------------------------------------------

    def cache_key(self) -> str:
        return self.key

    def open_runner(self) -> Any:
        return _Session()

    def run(self, runner: Any, controller: str | None,
            overrides: dict[str, Any]) -> BackendResult:
        from orchestration.api import FAILED, simulate
        from orchestration.scenario import load_scenario

        if self.parameter_keys is not None:
            values: dict[str, dict[str, Any]] = {}
            for key, value in overrides.items():
                component, name = self.parameter_keys[key]
                values.setdefault(component, {})[name] = value
            result = runner.prepared(self, controller).run(values, checked=True)
        else:
            scenario = load_scenario(self.scenario, self.overrides(controller, overrides),
                                     base_dir=Path(self.scenario_file).parent)
            result = simulate(scenario, runner=runner.runner,
                              transient_time=self.transient_time, record=self.record)
        rules = result.metrics.get("acceptance") or []
        return BackendResult(
            frame=result.frame,
            metrics=numeric_metrics(result.metrics),
            ok=result.status != FAILED,
            reason=result.message,
            passed=all(r["passed"] for r in rules) if rules else None,
            failed_rules=[str(r["name"]) for r in rules if not r["passed"]],
        )

    def close_runner(self, runner: Any) -> None:
        runner.close()


class _Session:
    """A worker's runner for one backend key: the :class:`~orchestration.api.ScenarioRunner`
    of its FMU files, and the runs prepared on it, one per base scenario and controller."""

    def __init__(self) -> None:
        from orchestration.api import ScenarioRunner

        self.runner = ScenarioRunner()
        self._prepared: dict[tuple[Any, ...], Any] = {}
        #: the backend object of the last call, its controller and its prepared run: the
        #: runs of one task share one backend object, so most calls skip the key
        self._last: tuple[MasterBackend, str | None, Any] | None = None

    def prepared(self, backend: MasterBackend, controller: str | None) -> Any:
        """The base scenario of ``controller`` prepared once (loaded, checked, compiled)."""
        last = self._last
        if last is not None and last[0] is backend and last[1] == controller:
            return last[2]
        key = (repr(backend.scenario), backend.scenario_file, repr(backend.fixed),
               backend.transient_time, None if backend.record is None
               else tuple(backend.record), controller)
        prepared = self._prepared.get(key)
        if prepared is None:
            from orchestration.api import prepare
            from orchestration.scenario import load_scenario

            scenario = load_scenario(backend.scenario, backend.overrides(controller, {}),
                                     base_dir=Path(backend.scenario_file).parent)
            prepared = prepare(scenario, runner=self.runner,
                               transient_time=backend.transient_time, record=backend.record)
            self._prepared[key] = prepared
        self._last = (backend, controller, prepared)
        return prepared

    def close(self) -> None:
        self._last = None
        self._prepared.clear()
        self.runner.close()


def _base(backend: MasterBackend, data: dict[str, Any], spec: SweepSpec,
          controller: str | None) -> Any:
    """(scenario, system) of ``controller``'s base scenario (the fixed overrides and the
    controller, no varied key), or None if it is not a valid scenario of its own."""
    from orchestration.scenario import build_system, load_scenario

    try:
        scenario = load_scenario(data, backend.overrides(controller, {}),
                                 base_dir=spec.scenario.parent, label=str(spec.scenario))
    except UserInputError:
        return None
    return scenario, build_system(scenario)


#: The fields of a :class:`~orchestration.scenario.Scenario` that parameter values alone
#: make differ between two runs of the same system.
_VALUE_FIELDS = {"controller_parameters": {}, "plant_parameters": {},
                 "parameter_sources": {}, "resolved": {}, "warnings": []}


def _parameter_keys(base: Any, scenario: Any, system: Any, parameters: dict[str, Any],
                    keys: dict[str, tuple[str, str]]) -> dict[str, tuple[str, str]] | None:
    """``keys`` (varied key -> (component, parameter)) with those of one run added, if the
    run (``scenario``, ``system``, its varied ``parameters``) is the ``base`` (scenario,
    system) with its varied values set on the parameters they are written at, and
    nothing else: the same values in the same order. None if it is not."""
    import dataclasses

    if base is None:
        return None
    base_scenario, base_system = base
    if (dataclasses.replace(scenario, **_VALUE_FIELDS)
            != dataclasses.replace(base_scenario, **_VALUE_FIELDS)):
        return None
    where = {(file, key): (component, name)
             for component, sources in scenario.parameter_sources.items()
             for name, (file, key) in sources.items()}
    values: dict[str, dict[str, Any]] = {}
    for key, value in parameters.items():
        target = where.get((scenario.source, key))
        if target is None or keys.get(key, target) != target:
            return None
        keys[key] = target
        values.setdefault(target[0], {})[target[1]] = value
    expected = base_system.with_start_values(values)
    same = all(list(expected.components[n].parameters.items())
               == list(system.components[n].parameters.items()) for n in system.components)
    return keys if same else None


def _short(parameters: dict[str, Any]) -> str:
    text = ", ".join(f"{k}={v!r}" for k, v in parameters.items())
    return text if len(text) <= 120 else text[:117] + "..."
