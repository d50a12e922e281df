"""``ehss tune SCENARIO --controllers LAW``: tune a law's gains through the FMUs, save presets.

The search, the robust cost and the saved files are described in the study's report
(docs/study.md); the work is in :mod:`orchestration.apps.study` (its ``run`` stage: the
request checked by ``plan_tuning``, then ``tune_to_preset`` per preset). One preset per law,
plant set and seed; with ``--workers N`` every generation's candidates run on the sweep
engine's Dask cluster. Every search starts from its law's rule-based design on the plant's
linear model (:mod:`orchestration.apps.linear.design`; ``--start defaults``: the
controller FMU's documented defaults). Before the first search the command prints its time
estimate (a batch of one candidate per worker timed on the workers, times the
candidates), and at the end the measured time.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from orchestration.cli.commands.common import (
    add_command,
    add_scenario_argument,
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
    (("--population-per-coordinate",), {
        "type": int, "default": None, "metavar": "N",
        "help": "population = N x the law's searched coordinates, the same budget per "
                "dimension for every law (replaces --population)"}),
    (("--objective",), {"default": "robust", "choices": ("robust", "rms"),
                        "help": "robust: the study's cost (default); rms: the worst RMS "
                                "error alone, unstable candidates disqualified (presets "
                                "named rms_<set>_<law>_s<seed>)"}),
    (("--start",), {"default": "rule", "choices": ("rule", "defaults"),
                    "help": "first point of every search: the law's rule-based design on "
                            "the linear model (default) or the FMU's default gains"}),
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
    add_scenario_argument(p)
    p.add_argument("--controllers", "--controller", dest="controllers", required=True,
                   metavar="LAW[,LAW...]|all",
                   help="the laws to tune, comma-separated, or all: every law of the "
                        f"controller registry ({', '.join(CONTROLLER_ALGORITHMS)}); "
                        f"--controller is the same option")
    p.add_argument("--param-set", default=None,
                   help="plant set: the study's paper or realistic, or a plant parameter "
                        "set of the FMU; comma-separated for several (default: the "
                        "scenario's)")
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


def rule_start(session: Any, scenario: Path, law: str, plant_set: str,
               options: Any) -> dict[str, Any]:
    """The rule-based design ``law``'s search on ``plant_set`` starts from
    (:mod:`orchestration.apps.linear.design`, on the inputs the study's ``start_inputs``
    gives), as ``tune_to_preset``'s ``start``."""
    from orchestration.apps.linear.design import pid_design, sliding_design
    from orchestration.apps.study import start_inputs

    given = start_inputs(session, scenario, law, plant_set, options)
    if law == "pid":
        design = pid_design(given["scenario"], given["vel_per_volt"], x_op=given["x_op"])
    else:
        design = sliding_design(given["scenario"], law, x_op=given["x_op"],
                                peak_speed=given["peak_speed"], spread=given["spread"],
                                x_res=given["x_res"])
    return design.as_dict()


def run(args: argparse.Namespace) -> int:
    """Tune once per law, plant set and seed, save, print the results, the time estimate
    before and the measured time after."""
    from orchestration.apps.study import (
        StudySession,
        plan_tuning,
        time_candidate,
        tune_to_preset,
    )
    from orchestration.apps.sweep.cluster import default_worker_count
    from orchestration.resources import default_preset_dir

    check_h_max(args.h_max)
    scenario = scenario_path(args.scenario)
    sets = [s.strip() for s in (args.param_set or "").split(",") if s.strip()] or [None]
    plans = [plan_tuning(scenario, split_controllers(args.controllers),
                         parse_seeds(args.seeds), preset_dir=args.preset_dir or
                         default_preset_dir(), source=str(args.scenario),
                         param_set=ps, name=args.name, population=args.population,
                         generations=args.generations, horizon=args.horizon,
                         h_max=args.h_max, chain=args.chain, nominal=args.nominal,
                         force=args.force, per_coordinate=args.population_per_coordinate,
                         objective=args.objective)
             for ps in sets]
    if args.name and len(plans) > 1:
        raise UserInputError("--name: only with a single plant set (--param-set SET)")
    workers = default_worker_count() if args.workers is None else args.workers
    t_start = time.perf_counter()
    with StudySession(args.fmu_dir, args.fmus) as session, \
            study_executor(args, session) as executor:
        starts: dict[tuple[str, str], dict[str, Any] | None] = {}
        for plan in plans:
            for job in plan.jobs:
                key = (plan.param_set, job.law)
                if key not in starts:
                    starts[key] = (rule_start(session, scenario, job.law, plan.param_set,
                                              job.options) if args.start == "rule" else None)
        plan0, job0 = plans[0], plans[0].jobs[0]
        start0 = starts[(plan0.param_set, job0.law)]
        per_candidate, runs = time_candidate(session, scenario, job0.law, plan0.param_set,
                                             job0.options,
                                             start0["values"] if start0 else None,
                                             executor=executor, copies=workers)
        total = sum(plan.candidates for plan in plans)
        estimate = per_candidate * total
        print(f"estimate: {total} candidates x {runs} runs of {job0.options.horizon:g} s, "
              f"{per_candidate:.2f} s per candidate on {workers} worker(s) (a batch of "
              f"{workers} timed): about {estimate / 60:.0f} min "
              f"({len([j for p in plans for j in p.jobs])} presets)", flush=True)
        for plan in plans:
            for job in plan.jobs:
                with Progress(job.candidates, f"tune {job.law} on {plan.param_set}, seed "
                              f"{job.seed}", "candidate", enabled=not args.quiet) as bar:

                    def progress(n: int, budget: int, best: float, bar: Progress = bar
                                 ) -> None:
                        bar.set_total(budget)
                        bar.set_postfix(f"best cost {best:.4g}")
                        bar.update(n - bar.n)

                    result, path = tune_to_preset(
                        session, scenario, job.law, name=job.name,
                        param_set=plan.param_set, options=job.options,
                        preset_dir=plan.preset_dir, executor=executor, progress=progress,
                        command=job.command, start=starts[(plan.param_set, job.law)])
                gains = ", ".join(f"{k}={v:.4g}" for k, v in sorted(result.gains.items()))
                verdict = result.convergence()["verdict"]
                print(f"{job.law} on {plan.param_set} seed {job.seed}: cost "
                      f"{result.cost:.4g} after {result.evaluations} candidates "
                      f"({result.wall_time_s:.0f} s, {verdict}): {gains}", flush=True)
                print(f"wrote {path}", flush=True)
    wall = time.perf_counter() - t_start
    print(f"measured: {wall / 60:.1f} min in all (estimate {estimate / 60:.0f} min)")
    return 0
