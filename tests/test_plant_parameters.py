"""Plant parameter sets: the contract's defaults, the realistic valve, validation messages."""

from __future__ import annotations

import math
from dataclasses import fields

import pytest

from plant_fmu.parameters import (
    PARAMETER_INFO,
    PARAMETER_SETS,
    ParameterError,
    PlantParameters,
    kv_for_rated_flow,
    parameter_set,
)
from plant_fmu.physics import HydraulicPlant

CONTRACT_DEFAULTS = {"m": 4.0, "A1": 4.9e-4, "A2": 2.9e-4, "ps": 4e6, "p0": 0.0,
                     "beta_e": 8e8, "Cd": 0.8, "w": 0.012, "Kv": 1e-3, "Ci": 5e-13, "Ce": 0.0,
                     "V10": 4.5e-5, "V20": 4.5e-5, "B": 0.0, "k": 0.0, "rho": 850.0}


def test_paper_set_is_the_printed_values_and_the_default() -> None:
    paper = parameter_set("paper")
    assert paper == PlantParameters()
    for name, value in CONTRACT_DEFAULTS.items():
        assert getattr(paper, name) == value, name
    paper.validate()


def test_every_parameter_has_unit_and_description() -> None:
    assert [f.name for f in fields(PlantParameters)] == list(PARAMETER_INFO)
    assert all(unit and text for unit, text in PARAMETER_INFO.values())


def _rated_flow_l_per_min(params: PlantParameters, u: float, dp_valve: float) -> float:
    """Flow (L/min) of Eq. (2) at command u with dp_valve split over the two edges."""
    xv = params.Kv * u
    return params.Cd * params.w * xv * math.sqrt(2.0 * (dp_valve / 2.0) / params.rho) * 60000


def test_realistic_valve_is_10_l_per_min_at_10_v() -> None:
    real = parameter_set("realistic_valve")
    real.validate()
    assert _rated_flow_l_per_min(real, 10.0, 7e6) == pytest.approx(10.0, rel=1e-12)
    assert real.Kv == pytest.approx(1.913e-5, rel=1e-3)
    assert real.omega_v > 0.0
    assert kv_for_rated_flow(10 / 60000, 10.0, 7e6, 0.8, 0.012, 850.0) == real.Kv


def test_printed_kv_is_about_40_l_per_min_per_volt() -> None:
    """The paper's Kv: ~40 L/min per volt at 2 MPa per edge, ~1.3 m/s per volt."""
    paper = parameter_set("paper")
    q = _rated_flow_l_per_min(paper, 1.0, 4e6)
    assert 38.0 < q < 41.0
    assert 1.3 < q / 60000 / paper.A1 < 1.4


@pytest.mark.parametrize("changes, name", [
    ({"m": 0.0}, "m"), ({"A1": -1e-4}, "A1"), ({"A2": 0.0}, "A2"), ({"V10": 0.0}, "V10"),
    ({"beta_e": 0.0}, "beta_e"), ({"x0": 0.2}, "x0"), ({"x0": -0.01}, "x0"),
    ({"V20": 2.0e-5}, "V20"), ({"rho": math.nan}, "rho"), ({"ps": math.inf}, "ps"),
    ({"h_max": 0.0}, "h_max"), ({"Ci": -1e-13}, "Ci"), ({"x_max": -0.1}, "x_max"),
    ({"omega_v": 10.0, "zeta_v": 0.0}, "zeta_v"), ({"p1_0": -1.0}, "p1_0"),
    ({"seed": 1.5}, "seed"), ({"t_spring_off": -1.0}, "t_spring_off"),
])
def test_validation_names_the_bad_parameter(changes: dict, name: str) -> None:
    with pytest.raises(ParameterError) as err:
        PlantParameters().with_changes(**changes)
    assert err.value.name == name
    assert f"parameter '{name}'" in str(err.value)
    with pytest.raises(ParameterError):
        HydraulicPlant(PlantParameters(**{**PlantParameters().as_dict(), **changes}))


def test_unknown_names_are_rejected() -> None:
    with pytest.raises(ParameterError, match="'mass'"):
        PlantParameters().with_changes(mass=3.0)
    with pytest.raises(ParameterError, match="parameter_set"):
        parameter_set("huge_valve")
    assert set(PARAMETER_SETS) == {"paper", "realistic_valve"}
