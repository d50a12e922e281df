"""Validation of one FMU, shaped like fmpy's ``validate_fmu``: a list of problems.

:func:`validate_fmu` checks, in this order, and stops at the first step with problems:

1. the archive, its model description (FMI 1.0, 2.0 or 3.0, Co-Simulation, unique names,
   legal value references) and a shared library for this platform
   (:func:`~orchestration.master.model_description.read_fmu_info`);
2. that it loads and instantiates, in a child process
   (:func:`~orchestration.master.probe.probe_problem`);
3. fmpy's :func:`fmpy.validation.validate_fmu`;
4. the interface contract of its model identifier, if one is given
   (:func:`contract_problems`).

The master knows no model: the contracts come in as data, model identifier ->
{variable name: causality}, as the accept rules reach ``check_system``
(``orchestration.scenario.project_models.project_contracts`` gives the project's).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

#: Model identifier -> {variable name: causality} that an FMU of that identifier must
#: declare, each variable of type Real (an FMI 3.0 FMU's: Float64).
Contracts = Mapping[str, Mapping[str, str]]


def contract_problems(md: Any, contracts: Contracts) -> list[str]:
    """Deviations of the model description ``md`` from the contract of its model
    identifier (empty when ``contracts`` has none for it)."""
    expected = contracts.get(md.coSimulation.modelIdentifier if md.coSimulation else "")
    if not expected:
        return []
    variables = {v.name: v for v in md.modelVariables}
    real = "Float64" if getattr(md, "fmiVersion", "2.0") == "3.0" else "Real"
    problems = []
    for name, causality in expected.items():
        var = variables.get(name)
        if var is None:
            problems.append(f"contract variable {name!r} missing")
        elif var.causality != causality or var.type != real:
            problems.append(f"contract variable {name!r} is {var.type} {var.causality}, "
                            f"expected {real} {causality}")
    return problems


def validate_fmu(path: Path, contracts: Contracts | None = None) -> list[str]:
    """The problems of the FMU file ``path`` (empty: valid), each one line; see the
    module docstring for the checks. Never raises for a broken file: an unreadable
    archive is a problem like any other."""
    from fmpy.validation import validate_fmu as fmpy_validate_fmu

    from orchestration.master.model_description import (
        cached_model_description,
        read_fmu_info,
        sha256_of,
    )
    from orchestration.master.probe import probe_problem

    path = Path(path)
    problems: list[str] = []
    info = read_fmu_info(path, problems, str(path), binaries=True)
    problems = [p.replace(f"{path}: {path} ", "", 1) for p in problems]
    if info is not None:
        loads = probe_problem(path, sha256_of(path))
        problems = [] if loads is None else [f"cannot be loaded here: {loads}"]
    if not problems:
        try:
            problems = list(fmpy_validate_fmu(str(path)))
            if not problems:
                problems = contract_problems(cached_model_description(path), contracts or {})
        except Exception as exc:  # noqa: BLE001 - an unreadable archive is a finding
            problems = [f"not a readable FMU: {exc}"]
    return [" ".join(str(p).split()) for p in problems]
