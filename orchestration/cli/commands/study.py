"""``ehss study paper -o DIR``: the paper's ASMC / SMC / PID comparison and its report.

Runs every experiment through the FMUs with the tuned presets, writes metrics files, the
figures and ``DIR/report.md`` (see docs/study.md and :mod:`orchestration.apps.study.pipeline`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestration.cli.commands.common import check_h_max
from orchestration.errors import UserInputError

STUDIES = ("paper",)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``study`` sub-command."""
    p = subparsers.add_parser("study", help="run the paper's comparison and write a report")
    p.add_argument("study", help="which study (only 'paper')")
    p.add_argument("-o", "--output", type=Path, default=Path("out/study"),
                   help="output directory (default out/study)")
    p.add_argument("--horizon", type=float, default=None,
                   help="seconds per run (default: the scenarios' stop_time)")
    p.add_argument("--short", action="store_true",
                   help="CI mode: every run 2 s long (the same as --horizon 2)")
    p.add_argument("--param-sets", default="paper,realistic_valve",
                   help="comma-separated parameter sets (default paper,realistic_valve)")
    p.add_argument("--no-robustness", action="store_true",
                   help="skip the robustness and measurement-chain tables")
    p.add_argument("--robustness-sets", default=None,
                   help="parameter sets for those tables (default: all of --param-sets)")
    p.add_argument("--preset-dir", type=Path, default=None,
                   help="folder of the tuned presets (default scenarios/presets)")
    p.add_argument("--fmu-dir", type=Path, default=None,
                   help="folder with EhssPlant.fmu and EhssController.fmu (default fmus/)")
    p.add_argument("--h-max", type=float, default=None,
                   help="plant h_max of every run, s (default 1e-4, see docs/study.md)")
    p.add_argument("--no-integration-check", action="store_true",
                   help="skip repeating the main runs at h_max/2")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the study and print where the report went."""
    from orchestration.apps.study.layout import PARAM_SETS
    from orchestration.apps.study.pipeline import StudyOptions, run_study
    from orchestration.apps.study.simulate import StudySession
    from orchestration.results.writers import make_output_dir

    if args.study not in STUDIES:
        raise UserInputError(f"study {args.study!r}: expected one of {', '.join(STUDIES)}")
    sets = tuple(s.strip() for s in args.param_sets.split(",") if s.strip())
    bad = [s for s in sets if s not in PARAM_SETS]
    if bad or not sets:
        raise UserInputError(f"--param-sets: expected names from {', '.join(PARAM_SETS)}, "
                             f"got {args.param_sets!r}")
    horizon = args.horizon if args.horizon is not None else (2.0 if args.short else None)
    if horizon is not None and horizon <= 1.0:
        raise UserInputError(f"--horizon: expected more than the 1 s transient, got {horizon}")
    extra: dict = {"preset_dir": args.preset_dir} if args.preset_dir else {}
    if check_h_max(args.h_max) is not None:
        extra["h_max"] = args.h_max
    if args.robustness_sets:
        rob = tuple(s.strip() for s in args.robustness_sets.split(",") if s.strip())
        if not rob or any(s not in sets for s in rob):
            raise UserInputError(f"--robustness-sets: expected names from --param-sets "
                                 f"({', '.join(sets)}), got {args.robustness_sets!r}")
        extra["robustness_param_sets"] = rob
    options = StudyOptions(horizon=horizon, param_sets=sets,
                           robustness=not args.no_robustness,
                           integration_check=not args.no_integration_check, **extra)
    make_output_dir(args.output)
    log = (lambda _m: None) if args.quiet else print
    with StudySession(args.fmu_dir) as session:
        report = run_study(args.output, options, session=session, log=log)
    print(f"wrote {report}")
    return 0
