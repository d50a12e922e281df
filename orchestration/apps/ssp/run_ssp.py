"""``ehss run FILE.ssp``: run an SSP 1.0 package in this project's master.

The package's components, connections and parameter bindings become a
:class:`~orchestration.master.system.SystemStructure` (FMU variable names used as they
are, no name maps), run by :func:`orchestration.api.simulate`; its default experiment and
this project's master annotation (step size, Jacobi or Gauss-Seidel, order) give the time
grid. Packages from other tools that carry
no annotation run with :data:`DEFAULT_STEP` and Gauss-Seidel in document order, unless
``--set step=...`` / ``--set algorithm=...`` say otherwise.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path
from typing import Any

from orchestration.api import RunResult, simulate
from orchestration.apps.ssp.model import ALGORITHMS, SystemDescription
from orchestration.apps.ssp.reader import read_ssp
from orchestration.errors import UserInputError
from orchestration.master.algorithm import exact_steps
from orchestration.master.limits import DEFAULT_LIMITS, Limits
from orchestration.master.system import Component, SystemStructure

DEFAULT_STEP = 1e-3

#: ``--set`` keys of an SSP run besides ``<component>.<parameter>``.
RUN_KEYS = ("stop_time", "step", "algorithm", "start_time")


def system_structure(desc: SystemDescription) -> SystemStructure:
    """The master's system structure of an SSP description (order from the annotation)."""
    system = SystemStructure()
    order = [n for n in desc.order if any(c.name == n for c in desc.components)]
    order += [c.name for c in desc.components if c.name not in order]
    for name in order:
        comp = desc.component(name)
        system.add_component(Component(name, comp.fmu, parameters=dict(comp.parameters)))
    for cn in desc.connections:
        system.connect(cn.start_element, cn.start_connector, cn.end_element, cn.end_connector)
    return system


def apply_overrides(desc: SystemDescription, overrides: dict[str, Any], ssp: Path) -> None:
    """Apply ``--set`` values: run keys, or ``component.parameter`` start values."""
    for key, value in overrides.items():
        if key in ("stop_time", "step", "start_time"):
            if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
                raise UserInputError(f"{ssp}: --set {key}: expected a number >= 0 in s, "
                                     f"got {value!r}")
            setattr(desc, "step_size" if key == "step" else key, float(value))
        elif key == "algorithm":
            if value not in ALGORITHMS:
                raise UserInputError(f"{ssp}: --set algorithm: expected one of "
                                     f"{', '.join(ALGORITHMS)}, got {value!r}")
            desc.algorithm = value
        else:
            comp_name, _, var = key.partition(".")
            names = [c.name for c in desc.components]
            if comp_name not in names or not var:
                raise UserInputError(f"{ssp}: --set {key}: expected one of {', '.join(RUN_KEYS)}"
                                     f" or COMPONENT.PARAMETER with COMPONENT in {names}")
            desc.component(comp_name).parameters[var] = value


def check_grid(desc: SystemDescription, ssp: Path) -> None:
    """The package's step must be > 0 and divide its experiment into whole steps."""
    if not desc.step_size > 0:
        raise UserInputError(f"{ssp}: step: expected a step size > 0 s")
    steps = exact_steps(desc.start_time, desc.stop_time, desc.step_size)
    if steps is None or steps[0] <= 0:
        raise UserInputError(f"{ssp}: DefaultExperiment: step {desc.step_size!r} s does not "
                             f"divide stopTime - startTime = "
                             f"{desc.stop_time - desc.start_time!r} s into a whole number of "
                             f"steps")


def run_package(ssp: Path, overrides: dict[str, Any] | None = None,
                record: list[str] | None = None,
                limits: Limits = DEFAULT_LIMITS) -> RunResult:
    """Read, check and run the package ``ssp`` through :func:`orchestration.api.simulate`
    (within ``limits``); bad input raises ``UserInputError``."""
    ssp = Path(ssp)
    tmp = tempfile.mkdtemp(prefix="ehss-ssp-")
    try:
        desc = read_ssp(ssp, Path(tmp))
        apply_overrides(desc, overrides or {}, ssp)
        check_grid(desc, ssp)
        result = simulate(system_structure(desc), record=record, stop_time=desc.stop_time,
                          step=desc.step_size, start_time=desc.start_time,
                          algorithm=desc.algorithm, name=desc.name, source=str(ssp),
                          limits=limits)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dataclasses.replace(result, label="ssp package",
                               run_info={"ssp": str(ssp), **result.run_info})
