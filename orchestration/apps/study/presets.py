"""Tune a controller through the FMUs and save it as a named preset (``ehss tune``).

A preset is the master's format (:mod:`orchestration.scenario.presets`, docs/master.md):
``scenarios/presets/<name>.toml`` with ``algorithm``, ``description`` and ``[parameters]``.
A tuned preset also carries the nominal estimates of its parameter set (``phi*_0``,
``phi*_min``, ``phi*_max``, Eq. 12 / Eq. 27) so that it runs correctly on its own, and a
``<name>.tuning.json`` beside it records the cost, the search and the tuned parameter
names.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from orchestration.apps.study.report import valve_figures
from orchestration.apps.study.run_metrics import DEFAULT_T_TRANSIENT
from orchestration.apps.study.simulate import (
    StudySession,
    controller_u_max,
    nominal_estimates,
    tuning_record_path,
)
from orchestration.apps.study.tuning import (
    COST_DESCRIPTION,
    Scales,
    TuningResult,
    default_start,
    tune,
)
from orchestration.errors import UserInputError
from orchestration.resources import PRESETS_DIR
from orchestration.scenario import Scenario
from orchestration.scenario.presets import write_preset


def scales_for(scenario: Scenario) -> Scales:
    """Search scales of a resolved scenario: its valve's speed per volt and the nominal
    Eq. (12) coefficients of its plant."""
    p = scenario.plant_parameters
    vf = valve_figures({**p, "u_max": controller_u_max(scenario)})
    est = nominal_estimates(p)
    return Scales(vel_per_volt=vf["vel_per_volt"],
                  nominal=tuple(est[f"phi{i}_0"] for i in range(1, 5)))


def tune_to_preset(
    session: StudySession,
    source: str | Path,
    controller: str,
    *,
    name: str,
    param_set: str | None = None,
    horizon: float | None = 5.0,
    seed: int = 1,
    population: int = 10,
    generations: int = 6,
    preset_dir: Path = PRESETS_DIR,
    progress: Callable[[int, float, float], None] | None = None,
    h_max: float | None = None,
) -> tuple[TuningResult, Path]:
    """Tune ``controller`` on scenario ``source`` through the FMUs, save preset ``name``.

    Every evaluation is one closed-loop run of ``horizon`` s (None: the scenario's
    ``stop_time``) through ``session`` (the same FMU instances throughout), with the
    plant's RK4 substeps bounded by ``h_max`` s (None: the scenario's or the plant's
    default; the study judges presets at ``pipeline.STUDY_H_MAX``).
    """
    if controller not in ("pid", "smc", "asmc"):
        raise UserInputError(f"--controller: expected pid, smc or asmc, got {controller!r}")
    sc = session.scenario(source, param_set, controller, horizon)
    if sc.stop_time <= DEFAULT_T_TRANSIENT:
        raise UserInputError(f"--horizon: expected more than the {DEFAULT_T_TRANSIENT:g} s "
                             f"transient, got {sc.stop_time:g} s")
    u_max = controller_u_max(sc)
    scales = scales_for(sc)

    plant = {"h_max": h_max} if h_max is not None else None

    def evaluate(gains: Mapping[str, float]):
        return session.run(sc, gains, plant).series

    result = tune(controller, evaluate, scales, u_max=u_max, t_transient=DEFAULT_T_TRANSIENT,
                  seed=seed, population=population, generations=generations,
                  start=default_start(controller), progress=progress)
    set_name = param_set or sc.resolved.get("plant", {}).get("parameter_set", "scenario")
    params: dict[str, Any] = dict(result.gains)
    if controller != "pid":
        params.update(nominal_estimates(sc.plant_parameters))
    desc = (f"{controller.upper()} tuned by ehss tune on {Path(str(source)).name} "
            f"(parameter set {set_name}, {sc.stop_time:g} s): cost {result.cost:.4g} "
            f"after {result.evaluations} runs, seed {seed}")
    header = ["Written by `ehss tune`.", COST_DESCRIPTION[:200] + " ...",
              f"Record: {name}.tuning.json"]
    path = write_preset(name, controller, desc, params, header, preset_dir)
    record = {**result.as_dict(), "scenario": Path(str(source)).name, "param_set": set_name,
              "horizon_s": sc.stop_time, "population": population, "generations": generations,
              "tuned_parameters": sorted(result.gains), "gains": result.gains,
              "plant_h_max_s": (h_max if h_max is not None
                                else sc.plant_parameters.get("h_max", "plant default")),
              "history": [round(h, 6) for h in result.history]}
    tuning_record_path(name, preset_dir).write_text(json.dumps(record, indent=2) + "\n")
    return result, path
