"""``ehss tune SCENARIO --controller pid|smc|asmc``: tune gains through the FMUs, save a preset.

The search, the cost and the saved files are described in docs/study.md; the work is in
:mod:`orchestration.apps.study.presets` and :mod:`orchestration.apps.study.tuning`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestration.cli.commands.common import check_h_max, scenario_path
from orchestration.errors import UserInputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``tune`` sub-command."""
    p = subparsers.add_parser("tune", help="tune a controller's gains through the FMUs and "
                                           "save them as a named preset")
    p.add_argument("scenario", type=Path,
                   help="scenario file (.toml), or the name of a shipped scenario "
                        "(paper_no_load)")
    p.add_argument("--controller", required=True, choices=("pid", "smc", "asmc"))
    p.add_argument("--param-set", default=None,
                   help="plant parameter set (default: the scenario's)")
    p.add_argument("--name", default=None,
                   help="preset name (default: tuned_<param set>_<controller>)")
    p.add_argument("--horizon", type=float, default=5.0,
                   help="seconds simulated per evaluation (default 5)")
    p.add_argument("--population", type=int, default=10, help="initial points (default 10)")
    p.add_argument("--generations", type=int, default=6,
                   help="differential-evolution generations (default 6)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--preset-dir", type=Path, default=None,
                   help="where to write the preset (default: scenarios/presets in a source "
                        "checkout, ./presets when installed from a wheel)")
    p.add_argument("--force", action="store_true",
                   help="overwrite a preset of the same name (default: refuse, so that a "
                        "shipped or earlier preset is never replaced by accident)")
    p.add_argument("--fmu-dir", type=Path, default=None,
                   help="folder with EhssPlant.fmu and EhssController.fmu (default fmus/)")
    p.add_argument("--h-max", type=float, default=None,
                   help="plant h_max of every run, s (default: the plant's 5e-4; the study "
                        "judges at 1e-4)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Tune, save, print the result."""
    from orchestration.apps.study.presets import tune_to_preset
    from orchestration.apps.study.simulate import StudySession
    from orchestration.resources import default_preset_dir
    from orchestration.scenario import read_toml
    from orchestration.scenario.schema import is_file_name

    if args.population < 5:
        raise UserInputError(f"--population: expected at least 5, got {args.population}")
    if args.generations < 0:
        raise UserInputError(f"--generations: expected >= 0, got {args.generations}")
    if args.horizon <= 0:
        raise UserInputError(f"--horizon: expected > 0 s, got {args.horizon}")
    check_h_max(args.h_max)
    scenario = scenario_path(args.scenario)
    plant = read_toml(scenario).get("plant", {})
    param_set = args.param_set or (plant.get("parameter_set", "paper")
                                   if isinstance(plant, dict) else "paper")
    name = args.name or f"tuned_{param_set}_{args.controller}"
    if not is_file_name(name):
        raise UserInputError(f"--name {name!r}: expected a preset name usable as a file name "
                             f"(no / \\ : * ? \" < > |, not . or ..)")
    preset_dir = args.preset_dir or default_preset_dir()
    target = preset_dir / f"{name}.toml"
    if target.exists() and not args.force:
        raise UserInputError(f"{target}: exists; choose another --name, or pass --force to "
                             f"overwrite it")
    budget = args.population * (args.generations + 1)

    def progress(n: int, cost: float, best: float) -> None:
        if not args.quiet and (n % 10 == 0 or n == budget):
            print(f"  run {n:4d}/{budget}: cost {cost:10.4g}  best {best:.4g}",
                  file=sys.stderr, flush=True)

    with StudySession(args.fmu_dir) as session:
        result, path = tune_to_preset(
            session, scenario, args.controller, name=name, param_set=param_set,
            horizon=args.horizon, seed=args.seed, population=args.population,
            generations=args.generations, preset_dir=preset_dir,
            progress=progress, h_max=args.h_max)
    gains = ", ".join(f"{k}={v:.4g}" for k, v in sorted(result.gains.items()))
    print(f"{args.controller}: cost {result.cost:.4g} after {result.evaluations} runs "
          f"({result.wall_time_s:.0f} s): {gains}")
    print(f"wrote {path}")
    return 0
