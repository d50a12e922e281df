"""One validation: every plant and controller FMU accepts and rejects exactly the same
parameter values, with the same message, as its table's rules say (plant_fmu/variables.toml,
controller_fmu/variables.toml).

The walk covers every parameter of the table: -1, -1e-12, 0, NaN, inf, 1e30, its default,
and each bound of each of its rules (the bound itself and the neighbouring doubles on both
sides; a conditional rule is probed with its condition made true). A bound that is a
derived quantity (the plant's stability limit ``h_stable``, ``v_max``, ``F_max``,
``F_hold``, ``p_max``: parameters.derived_quantities, C twin plant_derived) is probed at
the defaults and with a parameter that moves it (``MOVERS``), so the limit itself is
tested just inside and just outside, in the Python reference and both C paths. Each value
goes through fmpy into the pythonfmu plant (C core, and the physics.py reference with
``rk4_core`` = 1) and the native plant, and through ``PlantParameters.validate``: all four
must agree on accept or reject and on the message. The controller's walk is the same over
its table: the pythonfmu controller (C core, and the plain Python reference with
``controller_core`` = 1) and the native controller against ``SampledController``, which
applies the table's rules and then the laws' and estimators' own.

Every physically signed parameter of both tables declares its sign in a rule (the list of
the contract is checked below), so a negative gain, time constant, adaptation gain,
spectral density or nominal value is refused by every path.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from controller_fmu import build as controller_build
from controller_fmu.config import ConfigError, ControllerConfig
from controller_fmu.controller import SampledController
from fmu_common.variables import Table
from orchestration.master.fmi import logging_callbacks, release
from plant_fmu.build import build_native_fmu, table
from plant_fmu.parameters import ParameterError, PlantParameters, derived_quantities

FMI2_ERROR = 3
FIXED_PROBES = (-1.0, -1e-12, 0.0, math.nan, math.inf, 1e30)


#: A value that makes a rule's condition ``NAME OP NUMBER`` true.
_TRUE = {">": 1.0, ">=": 0.0, "==": 0.0, "<=": 0.0, "<": -1.0}
def condition_value(t: Table, when: tuple[str, str, float]) -> float | int:
    """A value of ``when[0]`` that makes the condition ``NAME OP NUMBER`` true (an int
    for an Integer parameter)."""
    value = when[2] + _TRUE[when[1]]
    return int(value) if t[when[0]].type == "Integer" else value


#: A change that moves each derived bound (the stiff oil of the issue for h_stable).
MOVERS = {"h_stable": {"beta_e": 7e10}, "v_max": {"Kv": 2e-3}, "F_max": {"ps": 5e6},
          "F_hold": {"k_stop": 2e7}, "p_max": {"beta_e": 1e9}}


def plant_reference(changes: Mapping[str, float | int]) -> str | None:
    """What PlantParameters.validate says of the ``changes`` (None: accepted)."""
    try:
        PlantParameters().with_changes(**changes)
    except ParameterError as err:
        return str(err)
    return None


def controller_reference(changes: Mapping[str, float | int]) -> str | None:
    """What the Python reference controller says of the ``changes`` (None: accepted): the
    table's rules (ControllerConfig.validate), then the law's and the estimator's."""
    try:
        SampledController(replace(ControllerConfig(), **changes))
    except ConfigError as err:
        return str(err)
    return None


@dataclass(frozen=True)
class Model:
    """One FMU half of the walk: its table, defaults and reference check."""

    table: Table
    defaults: Mapping[str, Any]
    reference: Callable[[Mapping[str, float | int]], str | None]


MODELS = {
    "plant": Model(table(), PlantParameters().as_dict(), plant_reference),
    "controller": Model(controller_build.table(), vars(ControllerConfig()),
                        controller_reference),
}
#: (model, parameter) of every model parameter of both tables.
PARAMETERS = [(kind, v.name) for kind, m in MODELS.items() for v in m.table.model_parameters]


def reference(changes: Mapping[str, float | int], kind: str = "plant") -> str | None:
    """What the Python reference of ``kind`` says of the ``changes`` (None: accepted)."""
    return MODELS[kind].reference(changes)


def probes(name: str, kind: str = "plant") -> list[dict[str, float | int]]:
    """The parameter changes tried for parameter ``name`` of ``kind``."""
    model = MODELS[kind]
    var = model.table[name]
    if var.type == "Integer":
        return [{name: value} for value in (-1, 0, int(var.start), 2**31 - 1)]
    defaults = model.defaults
    changes: list[dict[str, float | int]] = [{name: value} for value in
                                             (*FIXED_PROBES, float(var.start))]
    for check in var.checks:
        contexts = [{check.when[0]: condition_value(model.table, check.when)}
                    if check.when else {}]
        derived = model.table.derived_quantity(check.refs[-1]) if check.refs else None
        if derived is not None:  # a derived bound, also moved by another parameter
            contexts.append(MOVERS[derived.name])
        elif check.refs:  # also with the bound moved (a bound of 0 may hide behind "> 0")
            contexts.append({check.refs[-1]: defaults[check.refs[-1]] - 0.01})
        for context in contexts:
            values = {**defaults, **context}
            if derived is not None:
                values.update(derived_quantities(values))
            bound = (check.sign * math.prod(values[r] for r in check.refs) if check.refs
                     else check.number)
            changes += [{**context, name: value} for value in
                        (bound, math.nextafter(bound, -math.inf),
                         math.nextafter(bound, math.inf))]
    return changes


class Fmu:
    """One instance of a plant or controller FMU, reset before each probe; messages
    collected."""

    def __init__(self, path: Path, work: Path, settings: dict[str, int]) -> None:
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.identifier = md.coSimulation.modelIdentifier
        self.settings = settings
        self.messages: list[tuple[int, str]] = []
        self.callbacks, self._key = logging_callbacks(
            lambda status, text: self.messages.append((status, text)))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(work)),
                             modelIdentifier=self.identifier, instanceName="walk")
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.fresh = True

    def verdict(self, changes: dict[str, float | int]) -> str | None:
        """None if the FMU accepts the parameter ``changes``, else its message (prefix
        removed)."""
        if not self.fresh:
            self.fmu.reset()
        self.fresh = False
        self.messages.clear()
        for setting, number in self.settings.items():
            self.fmu.setInteger([self.vr[setting]], [number])
        for name, value in changes.items():
            if isinstance(value, int):
                self.fmu.setInteger([self.vr[name]], [value])
            else:
                self.fmu.setReal([self.vr[name]], [value])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        try:
            self.fmu.exitInitializationMode()
        except FMICallException as exc:
            assert exc.status == FMI2_ERROR
            errors = [text for status, text in self.messages if status == FMI2_ERROR]
            assert errors, self.messages
            prefix = f"{self.identifier}: "
            assert errors[-1].startswith(prefix), errors[-1]
            return errors[-1][len(prefix):]
        return None

    def close(self) -> None:
        self.fmu.freeInstance()
        release(self._key)


def _three_ways(pythonfmu: Path, native: Path, work: Path, core: str,
                python_label: str) -> Iterator[dict[str, Fmu]]:
    """The pythonfmu FMU on its C core and on its Python reference (integer ``core`` = 2,
    1) and its native twin, each unzipped under ``work``; closed after the module."""
    out = {"pythonfmu (C core)": Fmu(pythonfmu, work / "c", {core: 2}),
           f"pythonfmu ({python_label})": Fmu(pythonfmu, work / "py", {core: 1}),
           "native": Fmu(native, work / "native", {})}
    yield out
    for fmu in out.values():
        fmu.close()


@pytest.fixture(scope="module")
def fmus(plant_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Fmu]:
    native = build_native_fmu(tmp_path_factory.mktemp("native"))
    yield from _three_ways(plant_fmu_path, native, tmp_path_factory.mktemp("walk"),
                           "rk4_core", "physics.py")


@pytest.fixture(scope="module")
def controller_fmus(controller_fmu_path: Path, native_controller_fmu_path: Path,
                    tmp_path_factory: pytest.TempPathFactory) -> dict[str, Fmu]:
    yield from _three_ways(controller_fmu_path, native_controller_fmu_path,
                           tmp_path_factory.mktemp("controller_walk"), "controller_core",
                           "Python")


def walk(fmus: Mapping[str, Fmu], name: str, kind: str) -> None:
    """Every probe of ``name``: each FMU says what the reference says."""
    for changes in probes(name, kind):
        expected = reference(changes, kind)
        got = {label: fmu.verdict(changes) for label, fmu in fmus.items()}
        assert all(v == expected for v in got.values()), (changes, expected, got)
    # the default is accepted
    assert reference({name: MODELS[kind].table[name].start}, kind) is None


@pytest.mark.parametrize("name", [v.name for v in table().model_parameters])
def test_every_fmu_accepts_and_rejects_as_the_table_says(fmus: dict[str, Fmu],
                                                         name: str) -> None:
    walk(fmus, name, "plant")


@pytest.mark.parametrize("name", [v.name for v in controller_build.table().model_parameters])
def test_every_controller_fmu_accepts_and_rejects_as_the_table_says(
        controller_fmus: dict[str, Fmu], name: str) -> None:
    walk(controller_fmus, name, "controller")


@pytest.mark.parametrize("kind", list(MODELS))
def test_the_walk_reaches_both_sides_of_every_rule(kind: str) -> None:
    """For each rule, some probe is refused by exactly that rule and some probe passes it,
    so the walk above tests rejections as well as acceptances."""
    for var in MODELS[kind].table.model_parameters:
        for check in var.checks:
            text = f"parameter '{var.name}': must be {check.op} {check.bound_text}"
            verdicts = [reference(changes, kind) for changes in probes(var.name, kind)]
            assert any(v is not None and v.startswith(text) for v in verdicts), text
            assert any(v is None for v in verdicts), text


#: The physically signed parameters of the contract (docs/interfaces.md): gains, time
#: constants, adaptation gains, spectral densities, nominal plant values, the plant's spool
#: damping and bandwidth and every other parameter that is >= 0 by its physics. Each must
#: have an unconditional lower bound >= 0 in its table.
SIGNED = {
    "controller": ("Ts", "u_max", "c1", "c2", "k_s", "eta", "sigma", "gamma1", "gamma2",
                   "gamma3", "gamma4", "Kp", "Ki", "Kd", "Tf", "est_jerk_psd", "est_x_res",
                   "est_x_noise", "m_nom", "A1_nom", "A2_nom", "B_nom", "dac_bits"),
    "plant": ("m", "A1", "A2", "B", "k", "F_c", "v_c", "ps", "beta_e", "rho", "Ci", "Ce",
              "V10", "V20", "dp_lam", "Cd", "w", "Kv", "u_max", "xv_max", "omega_v",
              "zeta_v", "k_stop", "c_stop", "k_spring", "x_res", "x_noise", "p_res",
              "p_noise", "h_max", "F_st", "v_st", "C_vl"),
}
#: Parameters whose sign is free; their description says "any sign" (a bound that is
#: another parameter, as x0 within [x_min, x_max], is not a sign).
FREE = {
    "controller": ("phi1_0", "phi2_0", "phi3_0", "phi4_0", "phi1_min", "phi2_min",
                   "phi3_min", "phi4_min", "phi1_max", "phi2_max", "phi3_max", "phi4_max",
                   "Kff"),
    "plant": ("p0", "x_min", "x_max", "x_spring0", "F_spring0", "t_spring_on", "seed"),
}


@pytest.mark.parametrize("kind", list(MODELS))
def test_every_parameter_has_a_sign_or_says_it_is_free(kind: str) -> None:
    """Each Real and Integer parameter is in SIGNED (a lower bound >= 0), FREE (its
    description says "any sign"), an enumeration, or bounded by other parameters."""
    t = MODELS[kind].table
    for name in SIGNED[kind]:
        lo = t[name].numeric_bounds()[0]
        assert lo is not None and lo >= 0.0, name
    for name in FREE[kind]:
        assert "any sign" in t[name].description, name
        assert t[name].numeric_bounds() == (None, None), name
    for var in t.model_parameters:
        if var.name in SIGNED[kind] or var.name in FREE[kind] or var.enumeration:
            continue
        assert var.checks and all(c.refs for c in var.checks if c.when is None), var.name


@pytest.mark.parametrize(("kind", "name"), PARAMETERS)
def test_every_parameter_with_a_lower_bound_refuses_a_value_below_it(kind: str,
                                                                     name: str) -> None:
    """Table-driven: any unconditional lower bound refuses the next double below it (and
    a negative value), naming the parameter; the FMUs follow the reference (the walk)."""
    var = MODELS[kind].table[name]
    lo = var.numeric_bounds()[0]
    if lo is None:
        assert name not in SIGNED[kind]
        return
    below = math.nextafter(lo, -math.inf)
    for value in {below, min(-1e-12, below)}:
        value = math.floor(value) if var.type == "Integer" else value
        verdict = reference({name: value}, kind)
        assert verdict is not None and verdict.startswith(f"parameter '{name}': must be"), (
            value, verdict)


def test_every_parameter_that_must_not_be_negative_refuses_a_negative() -> None:
    for name in ("B", "k", "F_c", "Ci", "Ce", "dp_lam", "xv_max", "omega_v", "zeta_v",
                 "c_stop", "k_spring", "x_res", "x_noise", "p_res", "p_noise"):
        assert reference({name: -1e-12}) == f"parameter '{name}': must be >= 0, got -1e-12"
    # the controller's gains, time constants, adaptation gains, spectral density and
    # nominal values, whatever the law and the estimator
    for name in ("Kp", "Ki", "Kd", "Tf", "k_s", "eta", "gamma1", "gamma2", "gamma3",
                 "gamma4", "est_jerk_psd", "B_nom"):
        for algorithm in (1, 2, 3):
            for estimator in (0, 1, 2):
                assert reference({"algorithm": algorithm, "estimator": estimator,
                                  name: -1e-12}, "controller") == (
                    f"parameter '{name}': must be >= 0, got -1e-12"), name
    for name, bound in (("m_nom", "1e-6"), ("A1_nom", "1e-9"), ("A2_nom", "1e-9")):
        for estimator in (0, 1, 2):
            assert reference({"estimator": estimator, name: -1e-12}, "controller") == (
                f"parameter '{name}': must be >= {bound}, got -1e-12"), name
