"""``ehss validate [FMU ...]``: fmpy's validation, loadability and the interface contract.

Without arguments it validates every ``fmus/*.fmu``. Each FMU must be a sane archive with
a shared library for this platform that loads and instantiates in a child process, and
pass fmpy's ``validate_fmu``; for the project's model identifiers (``EhssPlant``,
``EhssController``, their native variants and ``EhssSourceNative``) it also checks the
variables of the contract (docs/interfaces.md), the inputs and outputs of the variable
tables (name, causality, Real type). The checks are
:func:`orchestration.master.validation.validate_fmu`. Exit 0 if every FMU is valid, 1 if
any has problems, 2 if a file is missing.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestration.cli.commands.common import add_command
from orchestration.errors import UserInputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``validate`` sub-command."""
    p = add_command(subparsers, "validate", "validate FMUs (fmpy + interface contract)", (
        "ehss validate                      # every FMU in fmus/",
        "ehss validate fmus/EhssPlantNative.fmu vendor/MyPlant.fmu"))
    p.add_argument("fmus", type=Path, nargs="*", help="FMU files (default: fmus/*.fmu)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate each FMU and print OK or its problems."""
    from orchestration.apps.ssp.source_fmu.native import contracts as source_contracts
    from orchestration.master.validation import validate_fmu
    from orchestration.resources import FMUS_DIR
    from orchestration.scenario.project_models import project_contracts

    paths = list(args.fmus) or sorted(FMUS_DIR.glob("*.fmu"))
    if not paths:
        raise UserInputError(f"{FMUS_DIR}: no FMUs found (run `ehss build`)")
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise UserInputError(f"{', '.join(missing)}: FMU file not found")
    contracts = {**project_contracts(), **source_contracts()}
    bad = 0
    for path in paths:
        problems = validate_fmu(path, contracts)
        if problems:
            bad += 1
            print(f"{path}: {len(problems)} problem(s)")
            for problem in problems:
                print(f"  - {problem}")
        else:
            print(f"{path}: OK")
    return 1 if bad else 0
