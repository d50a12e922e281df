"""The ``ehss`` command line: a thin dispatcher over :mod:`orchestration.cli.commands`.

Each sub-command lives in its own module under ``orchestration/cli/commands`` and is
listed in ``COMMAND_MODULES``; ``UserInputError`` becomes a one-line message and exit
status 2.
"""

from __future__ import annotations

import argparse
import importlib
import platform
import sys
from collections.abc import Sequence

from orchestration.errors import UserInputError

#: Sub-command modules, in the order ``ehss --help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "orchestration.cli.commands.build",
    "orchestration.cli.commands.run",
    "orchestration.cli.commands.compare",
    "orchestration.cli.commands.validate",
    "orchestration.cli.commands.info",
    "orchestration.cli.commands.sweep",
    "orchestration.cli.commands.export_ssp",
    "orchestration.cli.commands.linearize",
    "orchestration.cli.commands.freqresp",
    "orchestration.cli.commands.export_fmu",
    "orchestration.cli.commands.tune",
    "orchestration.cli.commands.study",
    "orchestration.cli.commands.fit",
)


def version_text() -> str:
    """What ``ehss --version`` prints: the distribution's version and the Python."""
    from orchestration.resources import DISTRIBUTION, package_version

    return f"{DISTRIBUTION} {package_version()} (Python {platform.python_version()})"


def make_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every registered sub-command."""
    parser = argparse.ArgumentParser(
        prog="ehss",
        description="Electro-hydraulic servo co-simulation: build FMUs, run scenarios.",
    )
    parser.add_argument("--version", action="version", version=version_text())
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ehss`` console script; returns the process exit status."""
    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UserInputError as exc:
        print(f"ehss {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ehss {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `ehss info X.fmu | head`: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:  # a full disk, a file that vanished: one line, not a traceback
        from orchestration.errors import one_line

        print(one_line(f"ehss {args.command}: error: {exc}"), file=sys.stderr)
        return 1
