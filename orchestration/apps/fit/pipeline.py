"""The whole fit: load the experiments, fit, validate on held-out ones, write the files.

This is what ``ehss fit`` calls (the CLI only parses its arguments); other code may call
:func:`run_fit` the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from orchestration.apps.fit.experiment import (
    ClosedLoop,
    Experiment,
    check_labels,
    load_experiment,
)
from orchestration.apps.fit.parameters import fit_parameters, plant_bounds
from orchestration.apps.fit.report import Validation, summary, write_fit
from orchestration.apps.fit.solve import FitOutcome, fit, noise_level, rms_of
from orchestration.errors import UserInputError
from orchestration.progress import Progress

#: An experiment as the CLI names it: (scenario, data file).
Spec = tuple[Path, Path]


@dataclass
class FitRun:
    """A finished fit: the outcome, the experiments, the validations, the files written
    and the summary text."""

    outcome: FitOutcome
    experiments: list[Experiment]
    validations: list[Validation]
    written: list[Path] = field(default_factory=list)
    text: str = ""


def initial_values(experiment: Experiment, names: Sequence[str]) -> dict[str, float]:
    """The fitted parameters' values in ``experiment`` (its scenario's, else the plant's
    defaults from the variable table)."""
    from orchestration.scenario.project_models import PLANT, variable_table

    starts = {v.name: v.start for v in variable_table(PLANT).model_parameters}
    given = experiment.plant_parameters
    return {name: float(given.get(name, starts.get(name, 0.0))) for name in names
            if name in given or name in starts}


def run_fit(specs: Sequence[Spec], parameters: Sequence[str], out: Path, *,
            overrides: Sequence[str] = (), validate: Sequence[Spec] = (),
            preset_name: str | None = None, plots: bool = True,
            progress: Progress | None = None,
            max_evaluations: int = 200) -> FitRun:
    """Fit ``parameters`` to the experiments ``specs`` (scenario with ``--set``
    ``overrides``, data file), report them on the held-out experiments ``validate``, and
    write fit.json, the preset ``preset_name`` (default ``fitted_<first scenario>``) and
    the plots into ``out``; ``progress`` shows the simulations. Bad input is a
    ``UserInputError`` before anything runs."""
    if not specs:
        raise UserInputError("--data: expected at least one measured CSV file")
    names = list(parameters)
    unknown = [n for n in names if n not in plant_bounds()]
    if unknown:
        raise UserInputError(f"--parameters: {unknown[0]!r} is not a Real plant parameter "
                             f"(known: {', '.join(sorted(plant_bounds()))})")
    experiments = [load_experiment(s, d, overrides) for s, d in specs]
    held_out = [load_experiment(s, d, overrides) for s, d in validate]
    check_labels([*experiments, *held_out])
    first = experiments[0]
    params = fit_parameters(names, initial_values(first, names), first.scenario.source)
    name = preset_name or f"fitted_{first.scenario.name}"
    with ClosedLoop() as loop:
        outcome = fit(experiments, params, loop, progress=progress,
                      max_evaluations=max_evaluations)
        validations = []
        if progress is not None and held_out:
            progress.set_stage("validation")
        initial = {p.name: p.initial for p in params}
        for exp in held_out:
            sigma = {n: noise_level(exp.data.signals[n]) for n in exp.data.fitted}
            before = loop.run(exp, initial)
            after = loop.run(exp, outcome.values)
            validations.append(Validation(exp, rms_of(exp, before), rms_of(exp, after),
                                          sigma, after or {}))
        outcome.simulations = loop.simulations
    written = write_fit(outcome, experiments, validations, out, name, plots)
    run = FitRun(outcome, experiments, validations, written)
    run.text = summary(outcome, experiments, validations, written)
    return run
