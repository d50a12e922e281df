"""This project's FMUs as the master sees them: their wiring, driven inputs and rules.

The master (``orchestration/master``) knows no model; what it needs to know of the
project's plant and controller lives here, above it, and reaches it as data:

- the closed loop (:func:`default_system`: the component names :data:`CONTROLLER` and
  :data:`PLANT`, wired by :data:`DEFAULT_CONNECTIONS` as docs/interfaces.md says), and the
  controller inputs a trajectory drives (:data:`REFERENCE_INPUTS`);
- the accept rules of the FMUs (:func:`project_rules`: model identifier ->
  :class:`~orchestration.master.rules.ModelRules`), which
  :func:`~orchestration.master.model_description.check_system` applies before a run. The
  FMUs refuse more than their model descriptions say, at ``fmi2ExitInitializationMode``
  or at the first ``fmi2DoStep``: the accept rules of their variable tables (the
  ``check`` column, evaluated by ``fmu_common/param_check.py``), the laws' and
  estimators' own rules, a communication step that the plant cannot take in at most
  ``MAX_SUBSTEPS`` RK4 substeps of ``h_max``, a step that is not a whole multiple of the
  controller's ``Ts``. The same code runs here, the FMUs' Python reference (the C twins
  are tested to refuse the same values with the same words), on the values the run will
  set over the FMUs' defaults, so that such a value is a ``UserInputError`` (exit 2)
  before anything runs instead of a failed run;
- the controller's command limit ``u_max`` [V] (:data:`COMMAND_LIMIT`), which the
  saturation metrics need;
- the interface contract of each FMU (:func:`project_contracts`), which ``ehss validate``
  checks.

The FMUs are recognised by model identifier: those of the plant's and the controller's
variable tables and of their variants (native C, vendor names). Values are in canonical
names (a component's name map translates them for the FMU).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from orchestration.errors import shown
from orchestration.master.limits import MAX_SAMPLES_PER_STEP
from orchestration.master.rules import ModelRules, Problem
from orchestration.master.system import Component, SystemStructure

if TYPE_CHECKING:
    from fmu_common.variables import Table

#: Component names of the project's closed loop.
CONTROLLER = "controller"
PLANT = "plant"

#: The wiring of the two project FMUs (docs/interfaces.md): (source, output, target, input).
DEFAULT_CONNECTIONS: tuple[tuple[str, str, str, str], ...] = (
    (PLANT, "x_meas", CONTROLLER, "x_meas"),
    (PLANT, "v", CONTROLLER, "v_meas"),
    (PLANT, "a", CONTROLLER, "a_meas"),
    (PLANT, "p1_meas", CONTROLLER, "p1_meas"),
    (PLANT, "p2_meas", CONTROLLER, "p2_meas"),
    (CONTROLLER, "u", PLANT, "u"),
)

#: The controller inputs a trajectory drives: x_d [m] and its first three derivatives.
REFERENCE_INPUTS = ("x_ref", "dx_ref", "ddx_ref", "dddx_ref")

#: (component, parameter) of the controller's command limit ``u_max`` [V], which the
#: saturation metrics of a run need (its value set, else its FMU's declared start).
COMMAND_LIMIT = (CONTROLLER, "u_max")


def default_system(plant_fmu: Path, controller_fmu: Path,
                   plant_name_map: dict[str, str] | None = None,
                   controller_name_map: dict[str, str] | None = None) -> SystemStructure:
    """The project's closed loop: controller then plant, wired as docs/interfaces.md says.

    The controller steps first, so the plant integrates over [t, t + h] with the ``u``
    computed from the measurements at t (docs/interfaces.md, Timing). ``v_meas`` and
    ``a_meas`` come from the plant's true ``v`` and ``a`` (the controller reads them only
    with ``estimator`` = 0).
    """
    system = SystemStructure()
    system.add_component(Component(CONTROLLER, Path(controller_fmu),
                                   name_map=dict(controller_name_map or {})))
    system.add_component(Component(PLANT, Path(plant_fmu),
                                   name_map=dict(plant_name_map or {})))
    for connection in DEFAULT_CONNECTIONS:
        system.connect(*connection)
    return system


def _message(exc: Exception) -> Problem:
    """(parameter name or None, the message after ``parameter 'NAME': ``) of a refusal."""
    name = getattr(exc, "name", None)
    text = str(exc)
    prefix = f"parameter '{name}': "
    return name, text[len(prefix):] if name and text.startswith(prefix) else text


class PlantRules:
    """What the plant FMUs refuse (:class:`~orchestration.master.rules.ModelRules`)."""

    def value_problems(self, component: str, given: dict[str, Any]) -> list[Problem]:
        """What the plant refuses among ``given`` (canonical name -> value) over its
        defaults: the RK4 core choice and the parameter check (Eqs. (1), (2), (5))."""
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

    def inner_steps(self, component: str, given: dict[str, Any], step: float,
                    problems: list[Problem]) -> int:
        """RK4 substeps of one communication step of ``step`` [s] with ``h_max`` of
        ``given``; more than the plant's ``MAX_SUBSTEPS`` appends a problem."""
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


class ControllerRules:
    """What the controller FMUs refuse (:class:`~orchestration.master.rules.ModelRules`)."""

    def value_problems(self, component: str, given: dict[str, Any]) -> list[Problem]:
        """What the controller refuses among ``given`` over its defaults: it is built as
        the FMU builds it at ``fmi2ExitInitializationMode`` (table rules, then the law's
        and the estimator's own)."""
        from controller_fmu.config import ControllerConfig
        from controller_fmu.controller import SampledController

        fields = ControllerConfig.__dataclass_fields__
        try:
            SampledController(ControllerConfig(**{k: v for k, v in given.items()
                                                  if k in fields}))
        except Exception as exc:  # noqa: BLE001 - the FMU refuses whatever its build raises
            return [_message(exc)]
        return []

    def inner_steps(self, component: str, given: dict[str, Any], step: float,
                    problems: list[Problem]) -> int:
        """Controller samples in one communication step of ``step`` [s] with the sample
        time ``Ts`` of ``given``: a step that is not a whole multiple of ``Ts``, or one
        of more than :data:`~orchestration.master.limits.MAX_SAMPLES_PER_STEP` samples,
        appends a problem."""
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
            problems.append(("Ts", f"{step / ts:.3g} controller samples per step of "
                                 f"{step!r} s, more than the limit of "
                                 f"{MAX_SAMPLES_PER_STEP} (raise Ts or lower the step)"))
        return n


@functools.cache
def variable_table(component: str) -> Table:
    """The variable table of the project FMU of ``component`` (:data:`PLANT` or
    :data:`CONTROLLER`): names, units, types, starts and accept rules of its variables
    (``variables.toml`` of its package)."""
    import controller_fmu
    import plant_fmu
    from fmu_common.variables import load_table

    package = plant_fmu if component == PLANT else controller_fmu
    return load_table(Path(package.__file__).resolve().parent / "variables.toml")


@functools.cache
def parameter_types(component: str) -> dict[str, str]:
    """Parameter name -> FMI type (``"Real"``, ``"Integer"``, ``"Boolean"``) of the
    project FMU of ``component`` (:data:`PLANT` or :data:`CONTROLLER`), from its variable
    table."""
    return {v.name: v.type for v in variable_table(component).of("parameter")}


@functools.cache
def project_rules() -> Mapping[str, ModelRules]:
    """Model identifier -> rules for every FMU the project builds: each variable table's
    FMU and its variants (native C, vendor names) and the native variant's FMI 3.0 twin, the
    plant's and the controller's."""
    from fmu_common.variables import fmi3_identifier

    out: dict[str, ModelRules] = {}
    for component, rules in ((PLANT, PlantRules()), (CONTROLLER, ControllerRules())):
        table = variable_table(component)
        out[table.model_identifier] = rules
        out.update({variant.model_identifier: rules for variant in table.variants.values()})
        # the FMI 3.0 twins of the native variants (fmu_common/fmi3.py)
        out.update({fmi3_identifier(variant.model_identifier): rules
                    for key, variant in table.variants.items() if key == "native"})
    return MappingProxyType(out)


def project_contracts() -> dict[str, dict[str, str]]:
    """Model identifier -> {variable: causality} of the interface contract
    (docs/interfaces.md) that ``ehss validate`` checks
    (:func:`orchestration.master.validation.validate_fmu`): every input and output of the
    plant's and the controller's variable tables, for each FMU and variant they build and
    the native variant's FMI 3.0 twin."""
    from fmu_common.variables import fmi3_identifier

    out = {**variable_table(PLANT).contracts(), **variable_table(CONTROLLER).contracts()}
    for component in (PLANT, CONTROLLER):
        table = variable_table(component)
        out[fmi3_identifier(table.variants["native"].model_identifier)] = \
            table.contract("native")
    return out
