"""``ehss validate [FMU ...]``: fmpy's validation, loadability and the interface contract.

Without arguments it validates every ``fmus/*.fmu``. Each FMU must be a sane archive with
a shared library for this platform that loads and instantiates in a child process
(:mod:`orchestration.master.probe`), and pass fmpy's ``validate_fmu``. For the project's
model identifiers (``EhssPlant``, ``EhssController``, their native variants and
``EhssSourceNative``) it also checks the variables of the contract (docs/interfaces.md),
the inputs and outputs of the variable tables (name, causality, Real type). Exit 0 if
every FMU is valid, 1 if any has problems, 2 if a file is missing.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestration.cli.commands.common import add_command
from orchestration.errors import UserInputError


def contracts() -> dict[str, dict[str, str]]:
    """Model identifier -> {variable: causality} of the interface contract: every input and
    output of the FMU halves' variable tables, for each FMU and variant they build (the
    native variants' FMI 3.0 twins too, where the type is Float64)."""
    from controller_fmu.build import table as controller_table
    from fmu_common.fmi3 import fmi3_identifier
    from orchestration.apps.ssp.source_fmu.native import table as source_table
    from plant_fmu.build import table as plant_table

    source = source_table().variants["native"]  # the pythonfmu source has no fixed table
    out = {**plant_table().contracts(), **controller_table().contracts(),
           source.model_identifier: source_table().contract("native")}
    for table in (plant_table(), controller_table(), source_table()):
        out[fmi3_identifier(table.variants["native"].model_identifier)] = \
            table.contract("native")
    return out


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``validate`` sub-command."""
    p = add_command(subparsers, "validate", "validate FMUs (fmpy + interface contract)", (
        "ehss validate                      # every FMU in fmus/",
        "ehss validate fmus/EhssPlantNative.fmu vendor/MyPlant.fmu"))
    p.add_argument("fmus", type=Path, nargs="*", help="FMU files (default: fmus/*.fmu)")
    p.set_defaults(func=run)


def contract_problems(md: object) -> list[str]:
    """Deviations of a project FMU from the interface contract (empty for other FMUs)."""
    expected = contracts().get(md.coSimulation.modelIdentifier if md.coSimulation else "")
    if not expected:
        return []
    variables = {v.name: v for v in md.modelVariables}
    real = "Float64" if md.fmiVersion == "3.0" else "Real"
    problems = []
    for name, causality in expected.items():
        var = variables.get(name)
        if var is None:
            problems.append(f"contract variable {name!r} missing")
        elif var.causality != causality or var.type != real:
            problems.append(f"contract variable {name!r} is {var.type} {var.causality}, "
                            f"expected {real} {causality}")
    return problems


def run(args: argparse.Namespace) -> int:
    """Validate each FMU and print OK or its problems."""
    from fmpy.validation import validate_fmu

    from orchestration.master.model_description import (
        cached_model_description,
        read_fmu_info,
        sha256_of,
    )
    from orchestration.master.probe import probe_problem
    from orchestration.resources import FMUS_DIR as DEFAULT_FMU_DIR

    paths = list(args.fmus) or sorted(DEFAULT_FMU_DIR.glob("*.fmu"))
    if not paths:
        raise UserInputError(f"{DEFAULT_FMU_DIR}: no FMUs found (run `ehss build`)")
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise UserInputError(f"{', '.join(missing)}: FMU file not found")
    bad = 0
    for path in paths:
        problems = []
        info = read_fmu_info(path, problems, str(path), binaries=True)
        problems = [p.replace(f"{path}: {path} ", "", 1) for p in problems]
        if info is not None:
            loads = probe_problem(path, sha256_of(path))
            problems = [] if loads is None else [f"cannot be loaded here: {loads}"]
        if not problems:
            try:
                problems = list(validate_fmu(str(path)))
                if not problems:
                    problems = contract_problems(cached_model_description(path))
            except Exception as exc:  # noqa: BLE001 - an unreadable archive is a finding
                problems = [f"not a readable FMU: {exc}"]
        if problems:
            bad += 1
            print(f"{path}: {len(problems)} problem(s)")
            for problem in problems:
                print(f"  - {' '.join(str(problem).split())}")
        else:
            print(f"{path}: OK")
    return 1 if bad else 0
