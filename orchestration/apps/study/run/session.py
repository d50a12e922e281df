"""The study's closed-loop runs through the FMUs, on the one run entry
(:func:`orchestration.api.simulate`).

One :class:`StudySession` holds one :class:`orchestration.api.ScenarioRunner`: the plant
and controller FMUs of one *FMU pair* (:data:`FMU_PAIRS`: the pythonfmu pair, or the native
C plant with either controller) are extracted and instantiated once and every run of a
tuning or of the whole study reuses them (``fmi2Reset`` between runs, inside the runner).
A run is named by (experiment scenario, plant set, controller, gains, plant overrides,
horizon).

The controller's estimates are initialised and bounded from the *nominal* plant of the
plant set (:func:`orchestration.apps.study.define.plants.nominal_estimates`).

Work that many runs share (a tuning's population, the study's run list) goes through an
*executor*: ``executor.map(fn, items)`` calls ``fn(session, item)`` for every item and
returns the results in order. :meth:`StudySession.map` runs them here, on one session;
the command line's executor (``ehss tune``/``ehss study --workers N``) sends them to the
sweep engine's Dask cluster, where :func:`call_with_worker_session` gives each worker
process its own cached session. Each run resets the FMUs, so both give the same numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np

from orchestration.api import FAILED, ScenarioRunner, simulate
from orchestration.apps.study.define.experiments import EXPERIMENT_SCENARIOS, scenario_path
from orchestration.apps.study.define.plants import PLANT_SETS, nominal_estimates
from orchestration.closing import Closing
from orchestration.errors import UserInputError
from orchestration.resources import FMUS_DIR
from orchestration.scenario import CONTROLLER_ALGORITHMS, Scenario, load_scenario, read_toml

#: The FMU pairs a study can run on: name -> (plant FMU, controller FMU) file names. The
#: native plant is bit for bit the pythonfmu plant (tests/test_native_plant.py); a study
#: or a tuning on another pair checks its main runs against the pythonfmu pair.
FMU_PAIRS: dict[str, tuple[str, str]] = {
    "python": ("EhssPlant.fmu", "EhssController.fmu"),
    "native-plant": ("EhssPlantNative.fmu", "EhssController.fmu"),
    "native": ("EhssPlantNative.fmu", "EhssControllerNative.fmu"),
}
DEFAULT_PAIR = "python"

RECORD = ["plant.x", "plant.x_meas", "controller.u", "controller.phi1_hat", "controller.phi2_hat",
          "controller.phi3_hat", "controller.phi4_hat"]

Series = dict[str, np.ndarray]


@dataclass
class RunOutcome:
    """A run's series (None when it failed) and the failure message."""

    series: Series | None
    message: str
    wall_time: float


def pair_files(fmu_dir: Path | None, pair: str) -> tuple[Path, Path]:
    """The (plant, controller) FMU files of ``pair`` in ``fmu_dir`` (default ``fmus/``);
    UserInputError for an unknown pair or a missing file."""
    if pair not in FMU_PAIRS:
        raise UserInputError(f"--fmus: expected one of {', '.join(FMU_PAIRS)}, got {pair!r}")
    folder = Path(fmu_dir) if fmu_dir is not None else FMUS_DIR
    files = tuple(folder / name for name in FMU_PAIRS[pair])
    for f in files:
        if not f.is_file():
            raise UserInputError(f"{f}: not found (FMU pair {pair!r}: "
                                 f"{' + '.join(FMU_PAIRS[pair])}; 'ehss build' writes them)")
    return files  # type: ignore[return-value]


class StudySession(Closing):
    """A runner over one FMU pair that every run of the study or a tuning reuses.

    ``fmu_dir``: where the FMUs are (default ``fmus/``); ``pair``: which of
    :data:`FMU_PAIRS`.
    """

    def __init__(self, fmu_dir: Path | None = None, pair: str = DEFAULT_PAIR):
        self.fmu_dir = Path(fmu_dir) if fmu_dir is not None else None
        self.pair = pair
        self.plant_fmu, self.controller_fmu = pair_files(self.fmu_dir, pair)
        self._runner: ScenarioRunner | None = None
        self._fmus: dict[str, dict[str, str]] = {}
        self._scenarios: dict[tuple, Scenario] = {}

    # -- scenario resolution ------------------------------------------------------------
    def scenario(self, source: str | Path, param_set: str | None, controller: str,
                 horizon: float | None = None, step: float | None = None) -> Scenario:
        """A scenario file (or an experiment name, see :data:`EXPERIMENT_SCENARIOS`) with
        this plant set (a study set of :data:`~orchestration.apps.study.define.plants.PLANT_SETS`,
        else a plant parameter set of the FMU; None: the file's own), controller and
        horizon (s; None: the file's ``stop_time``) and communication step (s; None: the
        file's ``step``), on this session's FMU pair. The file's presets and gains are
        dropped: the study sets every gain itself."""
        path = scenario_path(source) if source in EXPERIMENT_SCENARIOS else Path(source)
        key = (str(path), param_set, controller, horizon, step)
        if key not in self._scenarios:
            # the study judges its own claims (judge/claims.py), not the file's acceptance rules
            overrides: dict[str, Any] = {"controller.algorithm": controller,
                                         "acceptance": []}
            if param_set in PLANT_SETS:
                overrides["plant.parameter_set"] = PLANT_SETS[param_set].base
                overrides.update({f"plant.parameters.{k}": v
                                  for k, v in PLANT_SETS[param_set].overrides.items()})
            elif param_set is not None:
                overrides["plant.parameter_set"] = param_set
            raw = read_toml(path)
            for algo in CONTROLLER_ALGORITHMS:
                raw.get("controller", {}).pop(algo, None)
            if horizon is not None:
                overrides["stop_time"] = float(horizon)
            if step is not None:
                overrides["step"] = float(step)
            overrides["fmus.plant"] = str(self.plant_fmu.resolve())
            overrides["fmus.controller"] = str(self.controller_fmu.resolve())
            raw.setdefault("name", path.stem)
            sc = load_scenario(raw, overrides, base_dir=path.resolve().parent)
            sc.source = str(path)
            self._scenarios[key] = sc
        return self._scenarios[key]

    def run(self, scenario: Scenario, controller_parameters: Mapping[str, Any],
            plant_overrides: Mapping[str, float] | None = None) -> RunOutcome:
        """One closed-loop run; the controller gets the nominal estimates of the scenario's
        (un-overridden) plant, then ``controller_parameters``; the plant gets
        ``plant_overrides`` on top of the scenario's parameters."""
        ctrl = {**nominal_estimates(scenario.plant_parameters),
                **scenario.controller_parameters, **controller_parameters}
        if self._runner is None:
            self._runner = ScenarioRunner()
        result = simulate(scenario, runner=self._runner, record=RECORD,
                          start_values={"controller": ctrl, "plant": dict(plant_overrides or {})})
        self._fmus = result.run_info["fmus"]
        wall_time = result.simulation.wall_time
        if result.status == FAILED:
            return RunOutcome(None, result.message, wall_time)
        f = result.frame
        series: Series = {"t": f["time"].to_numpy(), "x": f["plant.x"].to_numpy(),
                          "x_meas": f["plant.x_meas"].to_numpy(),
                          "x_ref": f["controller.x_ref"].to_numpy(),
                          "u": f["controller.u"].to_numpy()}
        if ctrl.get("algorithm") == 1:  # ASMC: the estimates move
            for i in range(1, 5):
                series[f"phi{i}_hat"] = f[f"controller.phi{i}_hat"].to_numpy()
        return RunOutcome(series, "", wall_time)

    def map(self, fn: Callable[[StudySession, Any], Any], items: Sequence[Any],
            on_done: Callable[[], None] | None = None) -> list:
        """``[fn(self, item) for item in items]``: this session as a serial executor;
        ``on_done()`` after each item."""
        out = []
        for item in items:
            out.append(fn(self, item))
            if on_done is not None:
                on_done()
        return out

    def provenance(self) -> dict[str, dict[str, str]]:
        """Per component: FMU path, GUID, SHA-256 (empty before the first run)."""
        return self._fmus

    def close(self) -> None:
        """Free the FMU instances."""
        if self._runner is not None:
            self._runner.close()
            self._runner = None


T = TypeVar("T")
R = TypeVar("R")


class Executor(Protocol):
    """Runs ``fn(session, item)`` for every item, results in the items' order; calls
    ``on_done()`` as each item finishes (in any order), for a progress display."""

    def map(self, fn: Callable[[StudySession, T], R], items: Sequence[T],
            on_done: Callable[[], None] | None = None) -> list[R]:
        ...


#: This process's sessions, one per (FMU folder, pair): what a sweep worker reuses.
_WORKER_SESSIONS: dict[tuple[str, str], StudySession] = {}


def worker_session(fmu_dir: str | None, pair: str) -> StudySession:
    """This process's cached session for ``fmu_dir`` and ``pair`` (opened on first use)."""
    key = (str(fmu_dir), pair)
    if key not in _WORKER_SESSIONS:
        _WORKER_SESSIONS[key] = StudySession(Path(fmu_dir) if fmu_dir else None, pair)
    return _WORKER_SESSIONS[key]


def call_with_worker_session(fn: Callable[[StudySession, T], R], fmu_dir: str | None,
                             pair: str, item: T) -> R:
    """``fn(session, item)`` on this process's cached session (the function a Dask
    worker runs for each item of an executor's map)."""
    return fn(worker_session(fmu_dir, pair), item)
