"""Helpers shared by the sub-commands: options, loading and running a scenario with them,
summaries."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from orchestration.errors import UserInputError

#: Metrics printed in the one-screen summary, with their display unit and scale.
SUMMARY = (("max_abs_e", "mm", 1e3), ("max_abs_e_after_transient", "mm", 1e3),
           ("mean_abs_e", "mm", 1e3), ("rms_e", "mm", 1e3), ("control_effort", "V2 s", 1.0),
           ("chattering", "V", 1.0), ("time_in_saturation", "s", 1.0))


def add_command(subparsers: argparse._SubParsersAction, name: str, summary: str,
                examples: tuple[str, ...]) -> argparse.ArgumentParser:
    """The parser of sub-command ``name``: ``summary`` (one line) in ``ehss --help`` and
    atop its own ``--help``, ``examples`` (command lines) below its options."""
    lines = "\n".join(f"  {example}" for example in examples)
    return subparsers.add_parser(name, help=summary, description=f"{summary[0].upper()}"
                                 f"{summary[1:]}.", epilog=f"examples:\n{lines}",
                                 formatter_class=argparse.RawDescriptionHelpFormatter)


def add_scenario_argument(p: argparse.ArgumentParser, files: str = ".toml") -> None:
    """The positional ``scenario`` of a command: a file (``files`` says which kinds) or the
    name of a shipped scenario."""
    p.add_argument("scenario", type=Path,
                   help=f"scenario file ({files}), or the name of a shipped scenario "
                        f"(paper_no_load)")


def add_scenario_command(p: argparse.ArgumentParser, files: str, default_output: str,
                         func: Any) -> None:
    """The arguments of ``run`` and ``compare``: the scenario (``files`` says which kinds),
    ``-o`` (default ``default_output``), the run options; ``func`` runs the command."""
    add_scenario_argument(p, files)
    add_output_option(p, default_output)
    add_run_options(p)
    p.set_defaults(func=func)


def add_output_option(p: argparse.ArgumentParser, default_output: str) -> None:
    """``-o/--output DIR``, the output directory of a command on a scenario (None: the
    command's ``default_output``, shown in the help)."""
    p.add_argument("-o", "--output", type=Path, default=None,
                   help=f"output directory (default: {default_output})")


def add_set_option(p: argparse.ArgumentParser, example: str = "") -> None:
    """``--set KEY=VALUE`` (repeatable) into ``args.overrides``: a scenario key overridden;
    ``example`` is shown in the help."""
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a scenario key"
                                             + (f", e.g. --set {example}" if example else ""))


def add_run_options(p: argparse.ArgumentParser) -> None:
    """Options common to ``run`` and ``compare``."""
    add_set_option(p, "plant.parameters.ps=5e6")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    p.add_argument("--json", action="store_true",
                   help="print the metrics as JSON on stdout (machine-readable)")
    p.add_argument("--realtime", nargs="?", const=1.0, type=positive_float, default=None,
                   metavar="FACTOR",
                   help="pace the run to the wall clock (FACTOR times real time, default 1)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    add_limit_options(p)


def add_limit_options(p: argparse.ArgumentParser) -> None:
    """``--max-steps``, ``--max-memory``, ``--max-inner-steps``: raise the work limits
    (docs/reliability.md)."""
    from orchestration.master.limits import DEFAULT_LIMITS as LIMITS

    p.add_argument("--max-steps", type=positive_int, default=LIMITS.max_steps, metavar="N",
                   help=f"refuse a run of more communication steps (default "
                        f"{LIMITS.max_steps:.0e})")
    p.add_argument("--max-memory", type=positive_float, default=LIMITS.max_record_mib,
                   metavar="MiB", help=f"refuse a run whose record needs more memory "
                                       f"(default {LIMITS.max_record_mib:g} MiB)")
    p.add_argument("--max-inner-steps", type=positive_int, default=LIMITS.max_inner_steps,
                   metavar="N", help=f"refuse a run of more plant RK4 substeps plus "
                                     f"controller samples (default "
                                     f"{LIMITS.max_inner_steps:.0e})")


def limits(args: argparse.Namespace):
    """The :class:`~orchestration.master.limits.Limits` of the command-line options."""
    from orchestration.master.limits import Limits

    return Limits(max_steps=args.max_steps, max_record_mib=args.max_memory,
                  max_inner_steps=args.max_inner_steps)


def load_scenario_args(path: Path, args: argparse.Namespace, *overrides: str):
    """The scenario at ``path`` with the command's ``--set`` values, then ``overrides``,
    checked against the command's work limits (orchestration.scenario.load_scenario)."""
    from orchestration.scenario import load_scenario

    return load_scenario(path, [*args.overrides, *overrides], limits=limits(args))


def simulate_args(scenario: Any, args: argparse.Namespace, runner: Any = None):
    """Run ``scenario`` with the command's pacing (``--realtime``), progress display and
    work limits (orchestration.api.simulate; ``runner``: its reuse keyword)."""
    from orchestration.api import simulate

    return simulate(scenario, runner=runner, realtime=args.realtime,
                    observers=progress(args, scenario.name), limits=limits(args))


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (``1e6`` is accepted)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if not (value >= 1 and value < 2 ** 63 and value == int(value)):
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return int(value)


def scenario_path(argument: str | Path) -> Path:
    """The scenario file that a command-line argument names.

    An existing path, or any argument with a folder part, is taken as it is. A bare name
    (``paper_no_load`` or ``paper_no_load.toml``) that is not a file in the current folder
    is the shipped scenario of that name (:mod:`orchestration.resources`). A bare name
    without a suffix that is neither is a ``UserInputError`` listing the shipped names;
    anything else is returned unchanged, for the reader to report.
    """
    from orchestration.resources import scenario_file, shipped_scenarios

    path = Path(argument)
    if path.exists() or path.parent != Path(".") or path.suffix not in ("", ".toml"):
        return path
    shipped = scenario_file(f"{path.stem}.toml")
    if shipped.is_file():
        return shipped
    if not path.suffix:
        raise UserInputError(f"{argument}: no such file, and no shipped scenario of that "
                             f"name (shipped: {', '.join(shipped_scenarios())})")
    return path


def positive_float(text: str) -> float:
    """argparse type: a number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def default_output(name: str, suffix: str = "", source: str | Path = "") -> Path:
    """``out/<name><suffix>``, the default ``-o`` of a run named ``name`` (a
    ``UserInputError`` naming the file ``source`` if the name cannot be one folder name
    below ``out``)."""
    from orchestration.errors import shown
    from orchestration.scenario.schema import is_file_name

    if not is_file_name(f"{name}{suffix}"):
        raise UserInputError(f"{source or '-'}: name {shown(name)} cannot be a folder name "
                             f"below out/: give the output folder with -o DIR")
    return Path("out") / f"{name}{suffix}"


def check_h_max(value: float | None) -> float | None:
    """The ``--h-max`` option: None, or a plant RK4 substep bound in (0, 1e-3] s."""
    if value is not None and not 0.0 < value <= 1e-3:
        raise UserInputError(f"--h-max: expected a step in (0, 1e-3] s, got {value}")
    return value


def format_value(value: Any, scale: float) -> str:
    if value is None:
        return "-"
    return f"{value * scale:.4g}"


def print_json(data: Any) -> None:
    """``data`` as JSON on stdout (as the JSON files are written)."""
    from orchestration.files import json_text

    sys.stdout.write(json_text(data))


def print_warnings(command: str, scenario: Any) -> None:
    """The scenario's warnings (:attr:`~orchestration.scenario.Scenario.warnings`), one
    line each on stderr: ``ehss COMMAND: warning: FILE: key 'KEY': ...``."""
    for line in scenario.warnings:
        print(f"ehss {command}: warning: {line}", file=sys.stderr)


def progress(args: argparse.Namespace, label: str) -> list:
    """The observers of a run from the command line: a progress bar unless ``--quiet`` or
    ``--json``."""
    from orchestration.master.observers import ProgressBar

    return [] if args.quiet or args.json else [ProgressBar(label)]


def split_controllers(text: str, option: str = "--controllers") -> list[str]:
    """``'asmc,smc,pid'`` -> list of distinct laws of the controller registry, ``'all'``
    -> every law of the registry (its order); unknown or repeated names, or none, are a
    UserInputError naming ``option``."""
    from orchestration.scenario import CONTROLLER_ALGORITHMS

    if text.strip().lower() == "all":
        return list(CONTROLLER_ALGORITHMS)
    names = [n.strip().lower() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in CONTROLLER_ALGORITHMS]
    if bad or not names or len(set(names)) != len(names):
        raise UserInputError(f"{option} {text!r}: expected distinct laws from "
                             f"{', '.join(CONTROLLER_ALGORITHMS)} (comma-separated) or all")
    return names
