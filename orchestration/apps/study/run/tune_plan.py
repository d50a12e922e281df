"""``ehss tune``'s request, checked before any run, as one job per preset to write.

:func:`plan_tuning` checks the budget (population, or population per coordinate: the
equal budget per dimension; generations, horizon), reads the plant
set a scenario names when none is given (:func:`scenario_plant_set`), and names every
preset the tuning will write: one per law and seed, ``tuned_<set>_<law>_s<seed>``
(``rms_...`` for the second objective;
:func:`~orchestration.apps.study.run.presets.preset_name`) or the one ``name`` given. A
preset that exists is never overwritten unless ``force`` is set, so a shipped or earlier
preset is not replaced by accident. Each problem is a ``UserInputError`` naming the
``ehss tune`` option it comes from, raised before anything runs.
"""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from orchestration.apps.study.define.runs import STUDY_H_MAX
from orchestration.apps.study.define.spaces import population as space_population
from orchestration.apps.study.define.spaces import search_space
from orchestration.apps.study.judge.cost import OBJECTIVES
from orchestration.apps.study.run.presets import TuningOptions, preset_name
from orchestration.errors import UserInputError
from orchestration.scenario import read_toml
from orchestration.scenario.schema import is_file_name

#: The smallest population differential evolution is run with.
MIN_POPULATION = 5


@dataclass(frozen=True)
class TuneJob:
    """One preset to tune: the law, the seed, the preset's ``name``, the search's
    ``options``, the ``command`` line that repeats this one tuning and its number of
    candidates."""

    law: str
    seed: int
    name: str
    options: TuningOptions
    command: str

    @property
    def candidates(self) -> int:
        """population x (generations + 1)."""
        return self.options.population * (self.options.generations + 1)


@dataclass(frozen=True)
class TunePlan:
    """Every job of one ``ehss tune`` call on one plant set: the plant set they tune on,
    the folder the presets go to, the jobs in order (law, then seed) and the candidates
    of all jobs together."""

    param_set: str
    preset_dir: Path
    jobs: tuple[TuneJob, ...]
    candidates: int


def check_budget(population: int, generations: int, horizon: float) -> None:
    """The search's budget: at least :data:`MIN_POPULATION` initial points, no negative
    generation count and a horizon > 0 s (UserInputError naming the option)."""
    if population < MIN_POPULATION:
        raise UserInputError(f"--population: expected at least {MIN_POPULATION}, "
                             f"got {population}")
    if generations < 0:
        raise UserInputError(f"--generations: expected >= 0, got {generations}")
    if horizon <= 0:
        raise UserInputError(f"--horizon: expected > 0 s, got {horizon}")


def scenario_plant_set(scenario: Path, default: str = "paper") -> str:
    """The plant parameter set the scenario file names (``plant.parameter_set``), else
    ``default``. Only this key is read; the run loads and checks the whole file."""
    plant = read_toml(scenario).get("plant", {})
    return plant.get("parameter_set", default) if isinstance(plant, dict) else default


def check_preset_dir(preset_dir: Path) -> None:
    """``preset_dir`` is, or can become, a folder: no file stands at it or above it."""
    blocker = next((p for p in (preset_dir, *preset_dir.parents) if p.exists()), None)
    if blocker is not None and not blocker.is_dir():
        raise UserInputError(f"--preset-dir {preset_dir}: {blocker} exists and is not a "
                             "directory")


def check_preset_names(preset_dir: Path, names: Sequence[str], force: bool) -> None:
    """Each name is a file name and, unless ``force``, no preset of that name exists in
    ``preset_dir``."""
    for name in names:
        if not is_file_name(name):
            raise UserInputError(f"--name {name!r}: expected a preset name usable as a file "
                                 f"name (no / \\ : * ? \" < > |, not . or ..)")
        target = preset_dir / f"{name}.toml"
        if target.exists() and not force:
            raise UserInputError(f"{target}: exists; choose another --name or --preset-dir, "
                                 "or pass --force to overwrite it")


def tune_command(source: str, law: str, param_set: str, seed: int,
                 options: TuningOptions) -> str:
    """The ``ehss tune`` command line that repeats one job (recorded with its preset)."""
    budget = (f"--population-per-coordinate {options.per_coordinate}"
              if options.per_coordinate is not None else f"--population {options.population}")
    return " ".join(["ehss tune", shlex.quote(source), f"--controllers {law}",
                     f"--param-set {param_set}", f"--horizon {options.horizon:g}",
                     budget, f"--generations {options.generations}", f"--seeds {seed}",
                     f"--h-max {options.h_max:g}", f"--chain {options.chain}"]
                    + ([] if options.robust else ["--nominal"])
                    + ([] if options.objective == "robust"
                       else [f"--objective {options.objective}"]))


def plan_tuning(scenario: Path, laws: Sequence[str], seeds: Sequence[int], *,
                preset_dir: Path, source: str | None = None, param_set: str | None = None,
                name: str | None = None, population: int = 10, generations: int = 6,
                horizon: float = 5.0, h_max: float | None = None, chain: str = "default",
                nominal: bool = False, force: bool = False,
                per_coordinate: int | None = None, objective: str = "robust") -> TunePlan:
    """Every preset of tuning ``laws`` with ``seeds`` on the scenario file ``scenario``
    (``source``: how the command line named it, default the path), checked.

    ``param_set`` None: the scenario's (:func:`scenario_plant_set`); ``h_max`` None: the
    study's :data:`~orchestration.apps.study.define.runs.STUDY_H_MAX` [s]; ``horizon``
    [s] per run; ``per_coordinate`` (not None): each law's population is that many per
    searched coordinate (:func:`~orchestration.apps.study.define.spaces.population`),
    in place of ``population``. The other keywords are :class:`TuningOptions`' and
    ``ehss tune``'s.
    """
    if objective not in OBJECTIVES:
        raise UserInputError(f"--objective: expected one of {', '.join(OBJECTIVES)}, "
                             f"got {objective!r}")
    if per_coordinate is not None:
        if per_coordinate < 1:
            raise UserInputError(f"--population-per-coordinate: expected at least 1, got "
                                 f"{per_coordinate}")
        for law in laws:
            search_space(law)
        sizes = {law: max(MIN_POPULATION, space_population(law, per_coordinate))
                 for law in laws}
    else:
        sizes = dict.fromkeys(laws, population)
    for size in set(sizes.values()):
        check_budget(size, generations, horizon)
    if name and len(seeds) * len(laws) > 1:
        raise UserInputError("--name: only with a single law and seed (--controllers LAW "
                             "--seeds N)")
    plant_set = param_set or scenario_plant_set(scenario)
    check_preset_dir(preset_dir)
    jobs = []
    for law in laws:
        for seed in seeds:
            options = TuningOptions(population=sizes[law], generations=generations,
                                    seed=seed, horizon=horizon, h_max=h_max or STUDY_H_MAX,
                                    chain=chain, robust=not nominal, objective=objective,
                                    per_coordinate=per_coordinate)
            jobs.append(TuneJob(law, seed,
                                name or preset_name(plant_set, law, seed, objective),
                                options, tune_command(source or str(scenario), law,
                                                      plant_set, seed, options)))
    check_preset_names(preset_dir, [job.name for job in jobs], force)
    return TunePlan(plant_set, preset_dir, tuple(jobs), sum(j.candidates for j in jobs))
