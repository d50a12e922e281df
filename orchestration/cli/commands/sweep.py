"""``ehss sweep SWEEP.toml -o DIR [--scheduler tcp://HOST:PORT] [--resume]``.

Runs a Monte Carlo or grid sweep (see ``docs/sweep.md``) on Dask, storing every run as it
completes; ``--resume`` runs only what is missing. Prints the summary tables at the end.
Exit status: 0 when every run succeeded and passed the scenario's acceptance rules, 1 when
some failed (recorded with their reason) or failed a rule (the rules are named on stderr)
or the cluster was lost, 2 for bad input, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestration.cli.commands.common import add_command


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` sub-command."""
    p = add_command(subparsers, "sweep", "run a Monte Carlo / parameter sweep on Dask", (
        "ehss sweep scenarios/sweeps/quick_mc.toml -o out/quick_mc",
        "ehss sweep scenarios/sweeps/paper_mc.toml -o out/paper_mc --workers 2 --resume"))
    p.add_argument("sweep_file", type=Path, metavar="SWEEP.toml", help="the sweep file")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                   help="directory of the sweep's manifest, Parquet results and summary")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on this existing Dask scheduler instead of a local cluster")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local cluster size (default: one worker process per core)")
    p.add_argument("--resume", action="store_true",
                   help="finish an interrupted sweep in DIR: run only the missing runs")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume, also rerun the runs recorded as failed")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load and validate the sweep file, run it, print the summary."""
    from orchestration.apps.sweep.api import run_sweep
    from orchestration.apps.sweep.engine import ClusterLostError
    from orchestration.apps.sweep.spec import load_sweep
    from orchestration.errors import UserInputError, one_line
    from orchestration.results.writers import check_output_dir

    if args.workers is not None and args.workers < 1:
        raise UserInputError(f"--workers: expected an integer >= 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise UserInputError("--workers: only for the local cluster, not with --scheduler")
    if args.retry_failed and not args.resume:
        raise UserInputError("--retry-failed: only together with --resume")
    spec = load_sweep(args.sweep_file)
    check_output_dir(args.output)  # the sweep store creates it once the runs are valid

    def log(msg: str) -> None:
        if not args.quiet:
            print(msg, file=sys.stderr)

    try:
        outcome = run_sweep(spec, args.output, scheduler=args.scheduler,
                            workers=args.workers, resume=args.resume,
                            retry_failed=args.retry_failed, progress=not args.quiet, log=log)
    except ClusterLostError as exc:
        print(f"ehss sweep: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"ehss sweep: interrupted; every finished run is stored in {args.output}; "
              f"finish with: ehss sweep {args.sweep_file} -o {args.output} --resume",
              file=sys.stderr)
        return 130
    report = outcome.report
    if not args.quiet:
        print(outcome.summary.markdown)
    print(f"sweep {spec.name}: {report.ran} runs in {report.wall_time_s:.1f} s, "
          f"{report.failed} failed; {report.already_done} were already recorded; "
          f"results in {args.output}", file=sys.stderr)
    failures = outcome.summary.failures
    any_failed = not failures.empty and int(failures["runs"].sum()) > int(failures["ok"].sum())
    rules = outcome.summary.rule_failures
    if outcome.summary.rejected:
        counts = "; ".join(f"{row.rule} ({row.controller}: {row.runs_failing})"
                           for row in rules.itertuples(index=False))
        print(one_line(f"sweep {spec.name}: {outcome.summary.rejected} successful runs failed "
                       f"acceptance rules: {counts}"), file=sys.stderr)
    return 1 if any_failed or outcome.summary.rejected else 0
