"""One experiment of a fit: its scenario, its measured data, and the closed-loop re-run.

The re-run is the scenario itself (trajectory, controller and its gains, load, plant
parameter set) through :func:`orchestration.api.simulate`, with the candidate plant
parameters set on top, the plant's sensor noise and quantisation and the controller's D/A
quantisation switched off: the simulated piston position and pressures are the noise-free
prediction of what the rig's sensors measured (docs/fit.md says why). A scenario on the
project's default pythonfmu FMUs runs on their native C twins instead (the same numbers
bit for bit, docs/plant.md), so one run of a 10 s experiment takes milliseconds. When
the data hold ``F_ext``, the measured force drives the plant in place of the scenario's
force profiles.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.api import FAILED, ScenarioRunner, simulate
from orchestration.apps.fit.data import MeasuredData, read_measured
from orchestration.errors import UserInputError
from orchestration.resources import fmu_file
from orchestration.scenario import Scenario, load_scenario

#: The project's FMUs -> their native C twins (bit for bit the same plant and controller).
NATIVE_TWINS = {"EhssPlant.fmu": "EhssPlantNative.fmu",
                "EhssController.fmu": "EhssControllerNative.fmu"}
#: Plant parameters of the sensor model, switched off in the re-run.
SENSOR_OFF = {"x_noise": 0.0, "x_res": 0.0, "p_noise": 0.0, "p_res": 0.0}
#: Controller parameters of the project's controller switched to ideal in the re-run: the
#: D/A converter (a noise-free loop would see its steps as a staircase in the parameters;
#: on the rig the sensor noise dithers it).
CONTROLLER_IDEAL = {"dac_bits": 0}
#: The project's controller FMUs (the ones that have CONTROLLER_IDEAL's parameters).
PROJECT_CONTROLLERS = ("EhssController.fmu", "EhssControllerNative.fmu")
#: Simulated signal of each measured one.
SIMULATED = {"x": "plant.x", "p1": "plant.p1", "p2": "plant.p2", "u": "controller.u"}
#: What the sensors measured, for runs with sensor noise.
MEASURED_BY_SENSORS = {"x": "plant.x_meas", "p1": "plant.p1_meas", "p2": "plant.p2_meas",
                       "u": "controller.u"}


def split_spec(spec: str) -> tuple[Path | None, Path]:
    """``'SCENARIO.toml:DATA.csv'`` -> (scenario, data); ``'DATA.csv'`` -> (None, data)."""
    head, sep, tail = spec.rpartition(":")
    if sep and head.lower().endswith(".toml"):
        return Path(head), Path(tail)
    return None, Path(spec)


@dataclass
class Experiment:
    """A scenario and its measured data, ready to re-run: ``label`` names it in reports."""

    label: str
    scenario: Scenario
    data: MeasuredData

    @property
    def plant_parameters(self) -> dict[str, Any]:
        """The scenario's plant parameters (the plant's defaults for the ones it omits
        are the FMU's start values)."""
        return dict(self.scenario.plant_parameters)


def load_experiment(scenario_path: Path, data_path: Path,
                    overrides: Sequence[str] = ()) -> Experiment:
    """Load the experiment's scenario (with ``--set`` style ``overrides``), check its data
    and point it at the native FMUs and, with a measured ``F_ext``, at the measured
    force."""
    base = load_scenario(scenario_path, list(overrides))
    data = read_measured(data_path, base.step, base.stop_time, str(scenario_path))
    extra: dict[str, Any] = {"acceptance": []}
    fmus = base.resolved.get("fmus", {})
    for key, default in (("plant", "EhssPlant.fmu"), ("controller", "EhssController.fmu")):
        if key not in fmus:
            extra[f"fmus.{key}"] = str(fmu_file(NATIVE_TWINS[default]))
    if "F_ext" in data.signals:
        extra["disturbance.force"] = [{"type": "table", "file": str(Path(data_path).resolve()),
                                       "time_column": "time", "force_column": "F_ext"}]
    scenario = load_scenario(scenario_path, [*overrides, *_as_overrides(extra)])
    label = f"{Path(scenario_path).stem}:{Path(data_path).name}"
    return Experiment(label, scenario, data)


def _as_overrides(values: Mapping[str, Any]) -> list[str]:
    """Dotted keys and values as ``--set`` strings (TOML values)."""
    import json

    out = []
    for key, value in values.items():
        if isinstance(value, list):
            items = ", ".join("{" + ", ".join(f"{k} = {json.dumps(v)}" for k, v in d.items())
                              + "}" for d in value)
            out.append(f"{key}=[{items}]")
        else:
            out.append(f"{key}={json.dumps(value)}")
    return out


class ClosedLoop:
    """Re-runs experiments with candidate plant parameters on one set of FMU instances and
    counts the simulations."""

    def __init__(self) -> None:
        self.runner = ScenarioRunner()
        self.simulations = 0

    def run(self, experiment: Experiment, plant: Mapping[str, float],
            sensors: Mapping[str, float] | None = None) -> dict[str, np.ndarray] | None:
        """The simulated signals (``x``, ``p1``, ``p2``, ``u``) on the data's rows, or None
        if the run failed (an FMU refused the parameters or a state left its range).

        ``sensors`` None: the re-run of the fit (ideal sensors, ideal D/A converter);
        given (plant sensor parameters such as ``x_noise``, ``p_noise``, ``seed``): a run
        with the scenario's controller and those sensors, whose recorded ``x``, ``p1``,
        ``p2`` are then what the sensors measured (:mod:`.solve` draws noise so)."""
        self.simulations += 1
        if sensors is None:
            ideal = CONTROLLER_IDEAL if experiment.scenario.controller_fmu.name in \
                PROJECT_CONTROLLERS else {}
            start = {"plant": {**SENSOR_OFF, **plant}, "controller": dict(ideal)}
            record = SIMULATED
        else:
            start = {"plant": {**SENSOR_OFF, **sensors, **plant}}
            record = MEASURED_BY_SENSORS
        try:
            result = simulate(experiment.scenario, runner=self.runner,
                              record=list(record.values()), start_values=start)
        except UserInputError:  # a candidate the plant's own checks refuse before a run
            return None
        if result.status == FAILED:
            return None
        rows = experiment.data.rows
        return {name: result.frame[col].to_numpy()[rows] for name, col in record.items()
                if col in result.frame}

    def close(self) -> None:
        """Free the FMU instances."""
        self.runner.close()

    def __enter__(self) -> ClosedLoop:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_labels(experiments: Sequence[Experiment]) -> None:
    """Each data file once, and no two of the same name (their plots, named by the file's
    stem, would overwrite each other)."""
    seen: dict[str, Path] = {}
    for exp in experiments:
        stem = exp.data.path.stem
        if stem in seen:
            same = seen[stem].resolve() == exp.data.path.resolve()
            raise UserInputError(f"--data {exp.data.path}: " + (
                "given twice" if same else f"has the name of {seen[stem]} (the plots are "
                f"named by the file: rename one)"))
        seen[stem] = exp.data.path
