"""The accept rules of the project's own FMUs, applied to a run's values before it starts.

The generic checks of :mod:`.model_description` (type, the fmi2Integer range, the declared
min and max) know nothing of a model. The project's FMUs refuse more, at
``fmi2ExitInitializationMode`` or at the first ``fmi2DoStep``: the accept rules of their
variable tables (the ``check`` column, evaluated by ``fmu_common/param_check.py``), the
laws' and estimators' own rules, a communication step that the plant cannot take in at
most ``MAX_SUBSTEPS`` RK4 substeps of ``h_max``, a step that is not a whole multiple of
the controller's ``Ts``. The same code runs here, the FMUs' Python reference (the C twins
are tested to refuse the same values with the same words), on the values the run will
set over the FMUs' defaults, so that such a value is a ``UserInputError`` (exit 2)
before anything runs instead of a failed run.

The FMUs are recognised by model identifier: those of the plant's and the controller's
variable tables and of their variants (native C, vendor names). Values are in canonical
names (a component's name map translates them for the FMU).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from orchestration.errors import shown
from orchestration.master.limits import MAX_SAMPLES_PER_STEP

PLANT_KIND = "plant"
CONTROLLER_KIND = "controller"


@functools.cache
def project_identifiers() -> dict[str, str]:
    """Model identifier -> ``"plant"`` or ``"controller"`` for every FMU the project builds
    (each variable table's FMU and its variants)."""
    import controller_fmu
    import plant_fmu
    from fmu_common.variables import load_table

    out: dict[str, str] = {}
    for kind, package in ((PLANT_KIND, plant_fmu), (CONTROLLER_KIND, controller_fmu)):
        table = load_table(Path(package.__file__).resolve().parent / "variables.toml")
        out[table.model_identifier] = kind
        out.update({variant.model_identifier: kind for variant in table.variants.values()})
    return out


@functools.cache
def parameter_types(kind: str) -> dict[str, str]:
    """Parameter name -> FMI type (``"Real"``, ``"Integer"``, ``"Boolean"``) of the
    project FMU of ``kind`` (``"plant"`` or ``"controller"``), from its variable table."""
    import controller_fmu
    import plant_fmu
    from fmu_common.variables import load_table

    package = plant_fmu if kind == PLANT_KIND else controller_fmu
    table = load_table(Path(package.__file__).resolve().parent / "variables.toml")
    return {v.name: v.type for v in table.of("parameter")}


def model_kind(model_identifier: str) -> str | None:
    """``"plant"``, ``"controller"`` or None (an FMU the project did not build)."""
    return project_identifiers().get(model_identifier)


def _message(exc: Exception) -> tuple[str | None, str]:
    """(parameter name or None, the message after ``parameter 'NAME': ``) of a refusal."""
    name = getattr(exc, "name", None)
    text = str(exc)
    prefix = f"parameter '{name}': "
    return name, text[len(prefix):] if name and text.startswith(prefix) else text


#: What a rule refuses: (the parameter's canonical name, or None when the refusal names
#: none, and the reason, to be read after ``parameter <component>.<name>: ``).
Problem = tuple["str | None", str]


def plant_problems(component: str, given: dict[str, Any]) -> list[Problem]:
    """What the plant refuses among ``given`` (canonical name -> value) over its defaults."""
    from plant_fmu.core import RK4_CORES
    from plant_fmu.parameters import PlantParameters

    problems: list[Problem] = []
    core = given.get("rk4_core")
    if core is not None and core not in set(RK4_CORES.values()):
        problems.append(("rk4_core", f"expected one of "
                         f"{', '.join(f'{v} ({k})' for k, v in RK4_CORES.items())}, got "
                         f"{shown(core)}"))
    fields = PlantParameters.__dataclass_fields__
    try:
        PlantParameters(**{k: v for k, v in given.items() if k in fields}).validate()
    except ValueError as exc:
        problems.append(_message(exc))
    return problems


def controller_problems(component: str, given: dict[str, Any]) -> list[Problem]:
    """What the controller refuses among ``given`` over its defaults: it is built as the
    FMU builds it at ``fmi2ExitInitializationMode`` (table rules, then the law's and the
    estimator's own)."""
    from controller_fmu.config import ControllerConfig
    from controller_fmu.controller import SampledController

    fields = ControllerConfig.__dataclass_fields__
    try:
        SampledController(ControllerConfig(**{k: v for k, v in given.items() if k in fields}))
    except Exception as exc:  # noqa: BLE001 - the FMU refuses whatever its build raises
        return [_message(exc)]
    return []


def value_problems(kind: str, component: str, given: dict[str, Any]) -> list[Problem]:
    """What the project FMU of ``kind`` refuses among the parameter values ``given``."""
    if kind == PLANT_KIND:
        return plant_problems(component, given)
    return controller_problems(component, given)


def inner_steps(kind: str, component: str, given: dict[str, Any], step: float,
                problems: list[Problem]) -> int:
    """RK4 substeps (plant) or samples (controller) of one communication step of ``step``
    s with the values ``given``; a step the FMU would refuse, or one above
    :data:`~orchestration.master.limits.MAX_SAMPLES_PER_STEP` controller samples, appends
    a problem. Call only with values that :func:`value_problems` accepts."""
    if kind == PLANT_KIND:
        from plant_fmu.parameters import PlantParameters
        from plant_fmu.physics import MAX_SUBSTEPS, substeps

        h_max = float(given.get("h_max", PlantParameters.__dataclass_fields__["h_max"].default))
        try:
            n = substeps(step, h_max)
        except OverflowError:  # step / h_max is infinite
            n = MAX_SUBSTEPS + 1
        if n > MAX_SUBSTEPS:
            problems.append(("h_max", f"the step {step!r} s needs {step / h_max:.3g} RK4 "
                             f"substeps of at most h_max = {h_max!r} s, the plant takes at "
                             f"most {MAX_SUBSTEPS} (raise h_max or lower the step)"))
            return MAX_SUBSTEPS
        return n
    from controller_fmu.config import ControllerConfig
    from controller_fmu.sampling import StepSizeError, samples_in_step

    ts = float(given.get("Ts", ControllerConfig.__dataclass_fields__["Ts"].default))
    try:
        n = samples_in_step(step, ts)
    except OverflowError:  # step / Ts is infinite
        n = MAX_SAMPLES_PER_STEP + 1
    except StepSizeError as exc:
        problems.append(("Ts", f"{exc} (the controller refuses such a step)"))
        return 0
    if n > MAX_SAMPLES_PER_STEP:
        problems.append(("Ts", f"{step / ts:.3g} controller samples per step of {step!r} s, "
                             f"more than the limit of {MAX_SAMPLES_PER_STEP} (raise Ts or "
                             f"lower the step)"))
    return n
