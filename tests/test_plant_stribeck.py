"""The Stribeck term of the plant's friction: its law, its default (off, the paper set
unchanged bit for bit), its validation, and the plant FMU's parameters (no FMU run; the C
core is held to this reference by tests/test_plant_core.py's ``stribeck`` case)."""

from __future__ import annotations

import math

import pytest

from plant_fmu.parameters import PARAMETER_INFO, ParameterError, PlantParameters
from plant_fmu.physics import HydraulicPlant, make_rhs

#: A state with the spool closed (no flow) and equal forces from both chambers.
P1, P2 = 1.0e6, 1.0e6 * 4.9e-4 / 2.9e-4


def _friction(p: PlantParameters, v: float) -> float:
    """The friction force (N) the right-hand side applies at speed v (spool closed,
    chamber forces balanced, no load): -m a."""
    a, _dp1, _dp2 = make_rhs(p)(0.0, 0.035, v, P1, P2, 0.0, 0.0)
    return -p.m * a


def test_the_stribeck_law() -> None:
    """F_f = (F_c + F_st exp(-(v/v_st)^2)) tanh(v/v_c) + B v: the breakaway force
    F_c + F_st near rest, F_c well above v_st, odd in v."""
    p = PlantParameters(F_c=25.0, F_st=15.0, v_st=5e-3, v_c=1e-4, B=300.0)
    for v in (1e-3, 5e-3, 2e-2, 4e-2):
        expected = ((25.0 + 15.0 * math.exp(-(v / 5e-3) ** 2)) * math.tanh(v / 1e-4)
                    + 300.0 * v)
        assert _friction(p, v) == pytest.approx(expected, rel=1e-12)
        assert _friction(p, -v) == pytest.approx(-expected, rel=1e-12)
    near_rest = _friction(p, 1e-3) - 300.0 * 1e-3
    assert near_rest == pytest.approx(25.0 + 15.0 * math.exp(-0.04), rel=1e-7)  # tanh(10)
    fast = _friction(p, 4e-2) - 300.0 * 4e-2
    assert fast == pytest.approx(25.0, rel=1e-9)


def test_the_term_is_off_by_default_and_leaves_the_paper_set_unchanged() -> None:
    assert PlantParameters().F_st == 0.0 and PlantParameters().v_st == 0.005
    coulomb = PlantParameters(F_c=25.0)
    for v in (-0.03, -1e-3, 0.0, 2e-4, 0.02):
        assert _friction(coulomb, v) == 25.0 * math.tanh(v / coulomb.v_c)
    a, b = HydraulicPlant(PlantParameters()), HydraulicPlant(PlantParameters(v_st=0.2))
    for k in range(200):
        u = 0.02 * math.sin(0.01 * k)
        assert a.advance(k * 1e-3, 1e-3, u, 0.0) == b.advance(k * 1e-3, 1e-3, u, 0.0)


def test_the_parameters_are_checked_and_described() -> None:
    with pytest.raises(ParameterError, match="'F_st': must be >= 0, got -1.0"):
        PlantParameters(F_st=-1.0).validate()
    with pytest.raises(ParameterError, match="'v_st': must be >= 1e-9, got 0.0"):
        PlantParameters(v_st=0.0).validate()
    assert PARAMETER_INFO["F_st"][0] == "N" and PARAMETER_INFO["v_st"][0] == "m/s"
