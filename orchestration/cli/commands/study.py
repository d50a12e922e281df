"""``ehss study paper -o DIR``: the paper's ASMC / SMC / PID comparison and its report.

Runs every experiment through the FMUs with the tuned presets, writes metrics files, the
figures and ``DIR/report.md`` (see docs/study.md and :mod:`orchestration.apps.study`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from orchestration.cli.commands.common import add_command, check_h_max
from orchestration.errors import UserInputError
from orchestration.progress import Progress

STUDIES = ("paper",)


#: An option table: (flags, keyword arguments of ``add_argument``) per option.
Options = tuple[tuple[tuple[str, ...], dict[str, Any]], ...]

#: The FMU pairs of ``--fmus`` and what each is.
FMU_PAIRS = {"python": "EhssPlant + EhssController",
             "native-plant": "EhssPlantNative + EhssController",
             "native": "EhssPlantNative + EhssControllerNative"}


def executor_options(fmus: str, workers: int | None) -> Options:
    """Where the runs go: the options of the FMU pair (default ``fmus``) and of the worker
    processes (default ``workers``; None: one per core of this machine)."""
    pairs = ", ".join(f"{name} ({pair}{', default' if name == fmus else ''})"
                      for name, pair in FMU_PAIRS.items())
    many = "one per core of this machine" if workers is None else str(workers)
    return (
        (("--fmu-dir",), {"type": Path, "default": None,
                          "help": "folder of the FMUs (default fmus/)"}),
        (("--fmus",), {"default": fmus, "help": f"FMU pair: {pairs}"}),
        (("--workers",), {"type": int, "default": workers, "metavar": "N",
                          "help": "run batches on the sweep engine's local Dask cluster of N "
                                  f"worker processes (default {many}; 1: in this process)"}),
        (("--h-max",), {"type": float, "default": None,
                        "help": "plant h_max of every run, s (default 1e-4, the study's)"}),
        (("--quiet",), {"action": "store_true", "help": "no progress on stderr"}),
    )


#: Where the runs of ``ehss tune`` go: the pythonfmu pair, in this process.
EXECUTOR_OPTIONS: Options = executor_options(fmus="python", workers=1)
#: Where the runs of ``ehss study`` go (the defaults of ``make paper``): the native pair,
#: on one worker process per core.
STUDY_EXECUTOR_OPTIONS: Options = executor_options(fmus="native", workers=None)

STUDY_OPTIONS: Options = (
    (("-o", "--output"), {"type": Path, "default": Path("out/study"),
                          "help": "output directory (default out/study)"}),
    (("--horizon",), {"type": float, "default": None,
                      "help": "seconds per run (default: the scenarios' stop_time)"}),
    (("--short",), {"action": "store_true",
                    "help": "CI mode: every run 2 s long (the same as --horizon 2)"}),
    (("--param-sets",), {"default": "paper,realistic",
                         "help": "comma-separated plant sets (default paper,realistic)"}),
    (("--main-only",), {"action": "store_true",
                        "help": "only the main and ideal-state runs (no ablations, chain, "
                                "robust set, paper conditions, margins)"}),
    (("--preset-dir",), {"type": Path, "default": None,
                         "help": "folder of the tuned presets (default scenarios/presets)"}),
    (("--no-integration-check",), {"action": "store_true",
                                   "help": "skip repeating the representative main runs at "
                                           "h_max/2"}),
    (("--no-pair-check",), {"action": "store_true",
                            "help": "skip repeating them on the other FMU pairs"}),
    (("--publish",), {"type": Path, "default": None, "metavar": "DOCS",
                      "help": "also write the report as DOCS/study.md (figures and results "
                              "in DOCS/study/)"}),
)


def add_options(p: argparse.ArgumentParser, *tables: Options) -> None:
    """Add every option of ``tables`` to ``p``."""
    for table in tables:
        for flags, kwargs in table:
            p.add_argument(*flags, **kwargs)


class ClusterExecutor:
    """The study's executor on a Dask cluster (the sweep engine's,
    :func:`orchestration.apps.sweep.cluster.open_client`): each item runs on a worker
    process's cached session of the same FMU pair; results come back in order, and
    ``on_done()`` is called as each item finishes (the caller's progress display)."""

    def __init__(self, client: Any, fmu_dir: Path | None, pair: str):
        self.client = client
        self.fmu_dir = str(fmu_dir) if fmu_dir is not None else None
        self.pair = pair

    def map(self, fn: Callable, items: Sequence,
            on_done: Callable[[], None] | None = None) -> list:
        from distributed import as_completed

        from orchestration.apps.study import call_with_worker_session

        n = len(items)
        futures = self.client.map(call_with_worker_session, [fn] * n, [self.fmu_dir] * n,
                                  [self.pair] * n, list(items), pure=False)
        for _ in as_completed(futures):
            if on_done is not None:
                on_done()
        results = self.client.gather(futures)
        for f in futures:
            f.release()
        return results


@contextmanager
def study_executor(args: argparse.Namespace, session: Any) -> Iterator[Any]:
    """``session`` itself (``--workers 1``), or a :class:`ClusterExecutor` on a local
    cluster of ``--workers`` processes (None: one per core)."""
    from orchestration.apps.sweep.cluster import default_worker_count, open_client

    workers = default_worker_count() if args.workers is None else args.workers
    if workers < 1:
        raise UserInputError(f"--workers: expected an integer >= 1, got {workers}")
    if workers == 1:
        yield session
        return
    with open_client(None, workers) as client:
        yield ClusterExecutor(client, args.fmu_dir, args.fmus)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``study`` sub-command."""
    p = add_command(subparsers, "study", "run the paper's comparison and write a report", (
        "ehss study paper                   # the whole study into out/study/",
        "ehss study paper --short --main-only -o out/study_short"))
    p.add_argument("study", help="which study (only 'paper')")
    add_options(p, STUDY_OPTIONS, STUDY_EXECUTOR_OPTIONS)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the study and print the verdict table and where the report went."""
    from orchestration.apps.linear.leakage_check import leakage_margins
    from orchestration.apps.study import (
        PARAM_SETS,
        StudyOptions,
        StudySession,
        run_study,
        verdict_lines,
    )
    from orchestration.files import read_json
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
    options = StudyOptions(horizon=horizon, param_sets=sets, extended=not args.main_only,
                           integration_check=not args.no_integration_check,
                           pair_check=not args.no_pair_check, publish=args.publish,
                           linear_check=leakage_margins, **extra)
    make_output_dir(args.output)
    with StudySession(args.fmu_dir, args.fmus) as session, \
            study_executor(args, session) as executor, \
            Progress(0, "study", "run", enabled=not args.quiet) as progress:
        report = run_study(args.output, options, session=session, executor=executor,
                           log=progress.write, progress=progress)
    for line in verdict_lines(read_json(args.output / "results.json")):
        print(line)
    print(f"wrote {report}")
    return 0
