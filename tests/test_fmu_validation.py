"""One validation: every plant FMU accepts and rejects exactly the same parameter values,
with the same message, as the table's rules say (plant_fmu/variables.toml).

The walk covers every parameter of the table: -1, -1e-12, 0, NaN, inf, 1e30, its default,
and each bound of each of its rules (the bound itself and the neighbouring doubles on both
sides; a conditional rule is probed with its condition made true). A bound that is a
derived quantity (the plant's stability limit ``h_stable``, ``v_max``, ``F_max``,
``F_hold``, ``p_max``: parameters.derived_quantities, C twin plant_derived) is probed at
the defaults and with a parameter that moves it (``MOVERS``), so the limit itself is
tested just inside and just outside, in the Python reference and both C paths. Each value
goes through fmpy into the pythonfmu plant (C core, and the physics.py reference with
``rk4_core`` = 1) and the native plant, and through ``PlantParameters.validate``: all four
must agree on accept or reject and on the message.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from orchestration.master.fmi import logging_callbacks, release
from plant_fmu.build import build_native_fmu, table
from plant_fmu.parameters import ParameterError, PlantParameters, derived_quantities

FMI2_ERROR = 3
FIXED_PROBES = (-1.0, -1e-12, 0.0, math.nan, math.inf, 1e30)


#: A value that makes a rule's condition ``NAME OP NUMBER`` true.
_TRUE = {">": 1.0, ">=": 0.0, "==": 0.0, "<=": 0.0, "<": -1.0}
#: A change that moves each derived bound (the stiff oil of the issue for h_stable).
MOVERS = {"h_stable": {"beta_e": 7e10}, "v_max": {"Kv": 2e-3}, "F_max": {"ps": 5e6},
          "F_hold": {"k_stop": 2e7}, "p_max": {"beta_e": 1e9}}


def probes(name: str) -> list[dict[str, float | int]]:
    """The parameter changes tried for parameter ``name``."""
    var = table()[name]
    if var.type == "Integer":
        return [{name: value} for value in (-1, 0, int(var.start), 2**31 - 1)]
    defaults = PlantParameters().as_dict()
    changes: list[dict[str, float | int]] = [{name: value} for value in
                                             (*FIXED_PROBES, float(var.start))]
    for check in var.checks:
        contexts = [{check.when[0]: check.when[2] + _TRUE[check.when[1]]} if check.when
                    else {}]
        derived = table().derived_quantity(check.refs[-1]) if check.refs else None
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
    """One instance of a plant FMU, reset before each probe; messages collected."""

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


@pytest.fixture(scope="module")
def fmus(plant_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Fmu]:
    native = build_native_fmu(tmp_path_factory.mktemp("native"))
    work = tmp_path_factory.mktemp("walk")
    out = {"pythonfmu (C core)": Fmu(plant_fmu_path, work / "c", {"rk4_core": 2}),
           "pythonfmu (physics.py)": Fmu(plant_fmu_path, work / "py", {"rk4_core": 1}),
           "native": Fmu(native, work / "native", {})}
    yield out
    for fmu in out.values():
        fmu.close()


def reference(changes: dict[str, float | int]) -> str | None:
    """What PlantParameters.validate says of the ``changes`` (None: accepted)."""
    try:
        PlantParameters().with_changes(**changes)
    except ParameterError as err:
        return str(err)
    return None


@pytest.mark.parametrize("name", [v.name for v in table().model_parameters])
def test_every_fmu_accepts_and_rejects_as_the_table_says(fmus: dict[str, Fmu],
                                                         name: str) -> None:
    for changes in probes(name):
        expected = reference(changes)
        got = {label: fmu.verdict(changes) for label, fmu in fmus.items()}
        assert all(v == expected for v in got.values()), (changes, expected, got)
    assert reference({name: table()[name].start}) is None  # the default is accepted


def test_the_walk_reaches_both_sides_of_every_rule() -> None:
    """For each rule, some probe is refused by exactly that rule and some probe passes it,
    so the walk above tests rejections as well as acceptances."""
    for var in table().model_parameters:
        for check in var.checks:
            text = f"parameter '{var.name}': must be {check.op} {check.bound_text}"
            verdicts = [reference(changes) for changes in probes(var.name)]
            assert any(v is not None and v.startswith(text) for v in verdicts), text
            assert any(v is None for v in verdicts), text


def test_every_parameter_that_must_not_be_negative_refuses_a_negative() -> None:
    for name in ("B", "k", "F_c", "Ci", "Ce", "dp_lam", "xv_max", "omega_v", "c_stop",
                 "k_spring", "x_res", "x_noise", "p_res", "p_noise"):
        assert reference({name: -1e-12}) == f"parameter '{name}': must be >= 0, got -1e-12"
