"""``ehss tune SCENARIO --controllers LAW``: tune a law's gains through the FMUs, save presets.

The search, the robust cost and the saved files are described in the study's report
(docs/study.md); the work is in :mod:`orchestration.apps.study` (its ``run`` stage: the
request checked by ``plan_tuning``, then ``tune_to_preset`` per preset). One preset per law
and seed; with ``--workers N`` every generation's candidates run on the sweep engine's Dask
cluster.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestration.cli.commands.common import (
    add_command,
    check_h_max,
    scenario_path,
    split_controllers,
)
from orchestration.cli.commands.study import (
    EXECUTOR_OPTIONS,
    Options,
    add_options,
    study_executor,
)
from orchestration.errors import UserInputError
from orchestration.progress import Progress
from orchestration.scenario import CONTROLLER_ALGORITHMS

TUNE_OPTIONS: Options = (
    (("--name",), {"default": None,
                   "help": "preset name (default: tuned_<param set>_<controller>_s<seed>)"}),
    (("--horizon",), {"type": float, "default": 5.0,
                      "help": "seconds simulated per run (default 5)"}),
    (("--population",), {"type": int, "default": 10, "help": "initial points (default 10)"}),
    (("--generations",), {"type": int, "default": 6,
                          "help": "differential-evolution generations (default 6)"}),
    (("--seeds",), {"default": "1",
                    "help": "comma-separated search seeds, one preset each (default 1)"}),
    (("--nominal",), {"action": "store_true",
                      "help": "tune on the nominal plant alone (default: the robust cost)"}),
    (("--chain",), {"default": "default",
                    "help": "measurement chain (default: the study's default chain)"}),
    (("--preset-dir",), {"type": Path, "default": None,
                         "help": "where to write the presets (default: scenarios/presets in "
                                 "a source checkout, ./presets when installed from a wheel)"}),
    (("--force",), {"action": "store_true",
                    "help": "overwrite a preset of the same name (default: refuse, so that a "
                            "shipped or earlier preset is never replaced by accident)"}),
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``tune`` sub-command."""
    p = add_command(subparsers, "tune", "tune a controller's gains through the FMUs and save "
                    "them as named presets (one per seed)", (
                        "ehss tune paper_no_load --controllers pid --seeds 1 --preset-dir "
                        "out/presets",
                        "ehss tune paper_no_load --controllers all --seeds 1,2,3 --workers 2 "
                        "--preset-dir out/presets"))
    p.add_argument("scenario", type=Path,
                   help="scenario file (.toml), or the name of a shipped scenario "
                        "(paper_no_load)")
    p.add_argument("--controllers", "--controller", dest="controllers", required=True,
                   metavar="LAW[,LAW...]|all",
                   help="the laws to tune, comma-separated, or all: every law of the "
                        f"controller registry ({', '.join(CONTROLLER_ALGORITHMS)}); "
                        f"--controller is the same option")
    p.add_argument("--param-set", default=None,
                   help="plant set: the study's paper or realistic, or a plant parameter "
                        "set of the FMU (default: the scenario's)")
    add_options(p, TUNE_OPTIONS, EXECUTOR_OPTIONS)
    p.set_defaults(func=run)


def parse_seeds(text: str) -> list[int]:
    """``--seeds``: comma-separated integers, at least one, no repeats."""
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise UserInputError(f"--seeds: expected comma-separated integers, got {text!r}") \
            from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise UserInputError(f"--seeds: expected distinct integers, got {text!r}")
    return seeds


def run(args: argparse.Namespace) -> int:
    """Tune once per law and seed, save, print the results."""
    from orchestration.apps.study import StudySession, plan_tuning, tune_to_preset
    from orchestration.resources import default_preset_dir

    check_h_max(args.h_max)
    scenario = scenario_path(args.scenario)
    plan = plan_tuning(scenario, split_controllers(args.controllers),
                       parse_seeds(args.seeds), preset_dir=args.preset_dir or
                       default_preset_dir(), source=str(args.scenario),
                       param_set=args.param_set, name=args.name, population=args.population,
                       generations=args.generations, horizon=args.horizon, h_max=args.h_max,
                       chain=args.chain, nominal=args.nominal, force=args.force)
    with StudySession(args.fmu_dir, args.fmus) as session, \
            study_executor(args, session) as executor:
        for job in plan.jobs:
            with Progress(plan.candidates, f"tune {job.law} on {plan.param_set}, seed "
                          f"{job.seed}", "candidate", enabled=not args.quiet) as bar:

                def progress(n: int, budget: int, best: float, bar: Progress = bar) -> None:
                    bar.set_total(budget)
                    bar.set_postfix(f"best cost {best:.4g}")
                    bar.update(n - bar.n)

                result, path = tune_to_preset(
                    session, scenario, job.law, name=job.name,
                    param_set=plan.param_set, options=job.options,
                    preset_dir=plan.preset_dir, executor=executor, progress=progress,
                    command=job.command)
            gains = ", ".join(f"{k}={v:.4g}" for k, v in sorted(result.gains.items()))
            print(f"{job.law} seed {job.seed}: cost {result.cost:.4g} after "
                  f"{result.evaluations} candidates ({result.wall_time_s:.0f} s): {gains}")
            print(f"wrote {path}")
    return 0
