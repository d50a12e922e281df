"""``ehss run FILE.ssp``: run an SSP 1.0 package in this project's master.

The package's components, connections and parameter bindings become a
:class:`~orchestration.master.system.SystemStructure` (FMU variable names used as they
are, no name maps), run by :func:`orchestration.api.simulate`; its default experiment and
the masters' annotations (step size; this project's also Jacobi or Gauss-Seidel and the
order) give the time grid (:mod:`.experiment`). A package that declares no step runs
with :data:`~orchestration.apps.ssp.experiment.DEFAULT_STEP`, and one without an
annotation of this project in Gauss-Seidel in document order, unless
``--set step=...`` / ``--set algorithm=...`` say otherwise. Messages about an FMU of the
package name it as ``pkg.ssp!/resources/x.fmu``, never the temporary folder it runs from.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path
from typing import Any

from orchestration.api import RunResult, simulate
from orchestration.apps.ssp.experiment import DEFAULT_STEP
from orchestration.apps.ssp.model import ALGORITHMS, SystemDescription
from orchestration.apps.ssp.reader import read_package
from orchestration.errors import UserInputError
from orchestration.master.algorithm import exact_steps
from orchestration.master.limits import DEFAULT_LIMITS, Limits
from orchestration.master.system import Component, SystemStructure

__all__ = ["DEFAULT_STEP", "RUN_KEYS", "apply_overrides", "check_grid", "run_package",
           "system_structure"]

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
        system.connect(cn.start_element, cn.start_connector, cn.end_element, cn.end_connector,
                       cn.factor, cn.offset)
    return system


def apply_overrides(desc: SystemDescription, overrides: dict[str, Any], ssp: Path) -> None:
    """Apply ``--set`` values: run keys, or ``component.parameter`` start values."""
    for key, value in overrides.items():
        if key in ("stop_time", "step", "start_time"):
            if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
                raise UserInputError(f"{ssp}: --set {key}: expected a number >= 0 in s, "
                                     f"got {value!r}")
            setattr(desc, "step_size" if key == "step" else key, float(value))
            if key == "step":
                desc.step_origin = "--set step"
        elif key == "algorithm":
            if value not in ALGORITHMS:
                raise UserInputError(f"{ssp}: --set algorithm: expected one of "
                                     f"{', '.join(ALGORITHMS)}, got {value!r}")
            desc.algorithm = value
        else:
            names = [c.name for c in desc.components]
            # the longest component name that prefixes the key (nested: "sub.comp")
            comp_name = max((n for n in names if key.startswith(n + ".")), key=len,
                            default=None)
            if comp_name is None or len(key) == len(comp_name) + 1:
                raise UserInputError(f"{ssp}: --set {key}: expected one of {', '.join(RUN_KEYS)}"
                                     f" or COMPONENT.PARAMETER with COMPONENT in {names}")
            desc.component(comp_name).parameters[key[len(comp_name) + 1:]] = value


def _step_text(desc: SystemDescription) -> str:
    if desc.step_origin:
        return f"step {desc.step_size!r} s (from {desc.step_origin})"
    return (f"step {desc.step_size!r} s (the default: the package declares no step; set "
            f"one with --set step=S)")


def check_grid(desc: SystemDescription, ssp: Path) -> None:
    """The package needs a stop time after its start time and a step > 0 that divides
    the experiment into whole steps; a refusal says where the step came from."""
    if desc.stop_time is None:
        raise UserInputError(f"{ssp}: DefaultExperiment: no stopTime (the package declares "
                             f"startTime {desc.start_time!r} s only); set one with --set "
                             "stop_time=T")
    if desc.stop_time <= desc.start_time:
        raise UserInputError(f"{ssp}: DefaultExperiment: expected stopTime > startTime, got "
                             f"startTime {desc.start_time!r} s and stopTime "
                             f"{desc.stop_time!r} s")
    if not desc.step_size > 0:
        raise UserInputError(f"{ssp}: {_step_text(desc)}: expected a step size > 0 s")
    steps = exact_steps(desc.start_time, desc.stop_time, desc.step_size)
    if steps is None or steps[0] <= 0:
        raise UserInputError(f"{ssp}: DefaultExperiment: {_step_text(desc)} does not divide "
                             f"stopTime - startTime = {desc.stop_time - desc.start_time!r} s "
                             f"into a whole number of steps")


def _in_package(text: str, members: dict[Path, str], ssp: Path) -> str:
    """``text`` with each extracted FMU's path replaced by ``ssp!/member``."""
    for path, member in sorted(members.items(), key=lambda m: -len(str(m[0]))):
        text = text.replace(str(path), f"{ssp}!/{member}")
    return text


def _renamed(value: Any, members: dict[Path, str], ssp: Path) -> Any:
    """``value`` (run.json's content) with every string passed through
    :func:`_in_package`."""
    if isinstance(value, str):
        return _in_package(value, members, ssp)
    if isinstance(value, dict):
        return {k: _renamed(v, members, ssp) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(_renamed(v, members, ssp) for v in value)
    return value


def run_package(ssp: Path, overrides: dict[str, Any] | None = None,
                record: list[str] | None = None,
                limits: Limits = DEFAULT_LIMITS) -> RunResult:
    """Read, check and run the package ``ssp`` through :func:`orchestration.api.simulate`
    (within ``limits``); bad input raises ``UserInputError``."""
    ssp = Path(ssp)
    tmp = tempfile.mkdtemp(prefix="ehss-ssp-")
    members: dict[Path, str] = {}
    try:
        desc, members = read_package(ssp, Path(tmp))
        apply_overrides(desc, overrides or {}, ssp)
        check_grid(desc, ssp)
        result = simulate(system_structure(desc), record=record, stop_time=desc.stop_time,
                          step=desc.step_size, start_time=desc.start_time,
                          algorithm=desc.algorithm, name=desc.name, source=str(ssp),
                          limits=limits)
    except UserInputError as exc:
        raise UserInputError(_in_package(str(exc), members, ssp)) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dataclasses.replace(
        result, label="ssp package", message=_in_package(result.message, members, ssp),
        run_info={"ssp": str(ssp), "step_from": desc.step_origin or "the default",
                  **_renamed(result.run_info, members, ssp)})
