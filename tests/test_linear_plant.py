"""The plant's linearisation: complex-step derivatives of plant_fmu/physics.py against a
high-order finite difference, steady operating points, and the hydraulic natural frequency
and damping against their closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestration.apps.linear.complex_step import Dual, jacobian
from orchestration.apps.linear.operating_point import OperatingPoint, steady_point
from orchestration.apps.linear.plant import linearize_plant
from orchestration.apps.linear.textbook import exact_coefficients, textbook_coefficients
from plant_fmu.parameters import PlantParameters
from plant_fmu.physics import HydraulicPlant

PAPER = PlantParameters()
#: A plant with every term of Eq. (1) on: friction with its Stribeck excess, a spring,
#: viscous damping, a second-order spool.
FULL = PAPER.with_changes(B=200.0, F_c=20.0, F_st=10.0, k_spring=1e4, F_spring0=100.0,
                          omega_v=600.0, zeta_v=0.7, Ce=1e-13)


def points() -> list[tuple[str, PlantParameters, OperatingPoint]]:
    """Points across the stroke: at rest, moving either way, near both end stops, inside
    the laminar region of an orifice (|drop| < dp_lam), with every force term on."""
    out = [("rest", PAPER, steady_point(PAPER, 0.035)),
           ("extending", PAPER, steady_point(PAPER, 0.035, v=0.02)),
           ("retracting", PAPER, steady_point(PAPER, 0.06, v=-0.05)),
           ("near x_min", PAPER, steady_point(PAPER, 0.001, v=0.01)),
           ("near x_max", PAPER, steady_point(PAPER, 0.099, v=-0.01)),
           ("full model", FULL, steady_point(FULL, 0.05, v=0.03)),
           ("spring at rest", FULL, steady_point(FULL, 0.05))]
    # laminar: chamber 1 within dp_lam of the supply on the extending branch
    lam = OperatingPoint(t=0.0, x=0.05, v=0.01, p1=PAPER.ps - 0.3 * PAPER.dp_lam, p2=2.0e6,
                         u=0.02, xv=2e-5)
    out.append(("laminar", PAPER, lam))
    return out


def finite_difference(f, x0: np.ndarray, j: int, h: float) -> np.ndarray:
    """The 8th-order central difference of f along x_j with step h."""
    weights = (4 / 5, -1 / 5, 4 / 105, -1 / 280)
    total = 0.0
    for k, w in enumerate(weights, start=1):
        up, down = x0.copy(), x0.copy()
        up[j] += k * h
        down[j] -= k * h
        total = total + w * (np.asarray(f(up)) - np.asarray(f(down)))
    return total / h


@pytest.mark.parametrize("name, params, point", points(), ids=[p[0] for p in points()])
def test_complex_step_equals_high_order_finite_differences(name, params, point) -> None:
    model = linearize_plant(params, point)
    plant = HydraulicPlant(params)
    static = params.omega_v <= 0.0
    n = len(model.states)
    z0 = np.array([point.x, point.v, point.p1, point.p2]
                  + ([] if static else [point.xv, point.vxv]) + [point.u, point.F_ext])

    def f(z):
        y = list(z[:n]) + ([0.0, 0.0] if static else [])
        return plant.derivatives(point.t, y, z[n], z[n + 1])[:n]

    J = np.hstack([model.A, model.B])
    scales = np.array([1e-3, 1e-2, 1e5, 1e5] + ([] if static else [1e-5, 1e-2]) + [1.0, 10.0])
    for j in range(len(z0)):
        fd = finite_difference(f, z0, j, 1e-4 * scales[j])
        exact = J[:, j]
        tol = 1e-7 * np.maximum(np.abs(exact), np.max(np.abs(J * scales)) / scales[j] * 1e-3)
        assert np.all(np.abs(fd - exact) <= tol), (name, model.states[j] if j < n else j,
                                                    fd, exact)


def test_complex_step_has_no_truncation_error() -> None:
    """Im f(x + ih)/h gives the same digits, to rounding, for any small h: nothing is
    subtracted, and the O(h^2) term lies far below the last bit (why the derivatives are
    exact); a finite difference's error changes with its step."""
    point = steady_point(FULL, 0.05, v=0.03)
    plant = HydraulicPlant(FULL, functions=None)
    from orchestration.apps.linear.complex_step import FUNCTIONS

    dual_plant = HydraulicPlant(FULL, functions=FUNCTIONS)
    y0 = [point.x, point.v, point.p1, point.p2, point.xv, point.vxv, point.u, point.F_ext]

    def f(z):
        return dual_plant.derivatives(point.t, list(z[:6]), z[6], z[7])

    J1 = jacobian(f, y0, h=1e-30)
    J2 = jacobian(f, y0, h=1e-200)
    assert np.allclose(J1, J2, rtol=4e-16, atol=0.0)
    # the real part is the reference's own evaluation (up to the portable tanh/exp)
    real = [complex(getattr(v, "z", v)).real for v in f([Dual(complex(v)) for v in y0])]
    assert np.allclose(real, plant.derivatives(point.t, y0[:6], y0[6], y0[7]),
                       rtol=1e-15, atol=0.0)


@pytest.mark.parametrize("name, params, point", points()[:7], ids=[p[0] for p in points()[:7]])
def test_steady_points_are_steady(name, params, point) -> None:
    d = HydraulicPlant(params).derivatives(point.t, [point.x, point.v, point.p1, point.p2,
                                                     point.xv, point.vxv], point.u, point.F_ext)
    assert abs(d[1]) < 1e-6  # m/s^2
    assert abs(d[2]) < 1e-3 and abs(d[3]) < 1e-3  # Pa/s
    assert params.p0 < point.p1 < params.ps and params.p0 < point.p2 < params.ps


@pytest.mark.parametrize("x", [0.005, 0.035, 0.095])
def test_natural_frequency_is_the_textbook_formula_where_they_should_agree(x: float) -> None:
    """At rest with no leakage (Kc = Ci = Ce = 0) the exact model's oscillatory pole is
    +/- j omega_h, omega_h = sqrt(beta_e/m (A1^2/V1 + A2^2/V2)): equal to rounding; with
    the paper's cross-port leakage it moves by less than 1e-4."""
    dry = PAPER.with_changes(Ci=0.0)
    model = linearize_plant(dry, steady_point(dry, x))
    ex, tb = exact_coefficients(dry, model), textbook_coefficients(dry, model)
    V1, V2 = dry.V10 + dry.A1 * x, dry.V20 - dry.A2 * x
    closed_form = math.sqrt(dry.beta_e / dry.m * (dry.A1 ** 2 / V1 + dry.A2 ** 2 / V2))
    assert tb["omega_h"] == pytest.approx(closed_form, rel=1e-15)
    assert ex["omega_n"] == pytest.approx(closed_form, rel=1e-12)
    assert ex["zeta"] == pytest.approx(0.0, abs=1e-12)
    wet = linearize_plant(PAPER, steady_point(PAPER, x))
    assert exact_coefficients(PAPER, wet)["omega_n"] == pytest.approx(closed_form, rel=1e-4)


@pytest.mark.parametrize("name, params, point", points()[:5], ids=[p[0] for p in points()[:5]])
def test_damping_is_the_energy_balance_of_the_edges(name, params, point) -> None:
    """The mode's damping equals the energy balance of docs/linear.md from the edges' Kc,
    the leakage and B (a first-order result in the damping: within 3 % at these points,
    zeta < 0.1)."""
    ex = exact_coefficients(params, linearize_plant(params, point))
    assert ex["zeta"] < 0.1
    assert ex["zeta"] == pytest.approx(ex["zeta_edges"], rel=3e-2)


def test_state_space_and_json_carry_the_same_model() -> None:
    model = linearize_plant(FULL, steady_point(FULL, 0.05, v=0.03))
    ss = model.state_space()
    assert np.array_equal(ss.A, model.A) and np.array_equal(ss.D, model.D)
    assert list(ss.input_labels) == list(model.inputs) == ["u", "F_ext"]
    data = model.as_dict()
    assert set(data) >= {"A", "B", "C", "D", "states", "inputs", "outputs", "operating_point",
                         "poles"}
    poles = [complex(re, im) for re, im in data["poles"]]
    assert np.allclose(np.sort_complex(np.array(poles)),
                       np.sort_complex(np.linalg.eigvals(np.array(data["A"]))))
    # a valve-controlled cylinder without a spring: x/u has an integrator
    free = linearize_plant(PAPER, steady_point(PAPER, 0.05, v=0.03))
    assert np.min(np.abs(free.poles)) < 1e-9 < np.min(np.abs(model.poles))
    # dv/dF_ext = -1/m
    assert model.B[model.states.index("v"), 1] == pytest.approx(-1.0 / FULL.m, rel=1e-15)


@pytest.mark.parametrize("omega_v", [600.0, 8000.0])
def test_hydraulic_mode_is_found_beside_a_spool_mode(omega_v: float) -> None:
    """With a second-order spool faster or slower than the hydraulic mode, the mode read
    off the poles is the hydraulic one, not the spool's."""
    params = PAPER.with_changes(omega_v=omega_v, zeta_v=0.3, h_max=1e-5)
    model = linearize_plant(params, steady_point(params, 0.05, v=0.01))
    assert any(abs(abs(p) - omega_v) < 1e-6 * omega_v for p in model.poles)
    ex, tb = exact_coefficients(params, model), textbook_coefficients(params, model)
    assert ex["omega_n"] == pytest.approx(tb["omega_h"], rel=1e-3)


def test_linear_model_predicts_the_nonlinear_plant_to_second_order() -> None:
    """A small step du of u from rest (an equilibrium: spring, viscous friction, leakage,
    a second-order spool): the nonlinear reference integrated by scipy Radau (rtol
    1e-10), less its run without the step, against the linear model's exact solution
    (the matrix exponential) over 10 ms: they differ by a second-order term, so halving
    du halves the relative difference. (Coulomb friction is left out: at rest its
    linear range is |v| << v_c.)"""
    from scipy.integrate import solve_ivp
    from scipy.linalg import expm

    params = FULL.with_changes(F_c=0.0, F_st=0.0)
    point = steady_point(params, 0.05)
    model = linearize_plant(params, point)
    plant = HydraulicPlant(params)
    y0 = np.array([point.x, point.v, point.p1, point.p2, point.xv, point.vxv])
    T = 0.01
    n = len(y0)

    def run(du: float) -> np.ndarray:
        sol = solve_ivp(lambda t, y: plant.derivatives(point.t, y, point.u + du, 0.0),
                        (0.0, T), y0, method="Radau", rtol=1e-10,
                        atol=1e-13 * np.abs(y0) + 1e-16)
        return sol.y[:, -1]

    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n:] = model.A * T, model.B * T
    base = run(0.0)
    errors = []
    for du in (1e-4, 5e-5):
        moved = run(du) - base
        linear = (expm(M) @ np.concatenate([np.zeros(n), [du, 0.0]]))[:n]
        errors.append(abs(moved[0] - linear[0]) / abs(linear[0]))
    assert errors[0] < 1e-3
    assert errors[1] / errors[0] == pytest.approx(0.5, rel=0.05)


#: A valve with the laminar leakage of a real servo valve's lapped edges (C_vl = Q_l / ps
#: for a null leakage Q_l of about 0.6 L/min at the paper's supply).
LEAKY = PAPER.with_changes(C_vl=2.5e-12)


@pytest.mark.parametrize("v", [None, 0.02, -0.03])
def test_valve_leakage_is_the_flow_pressure_coefficient_at_null(v) -> None:
    """With the valve's leakage the steady point is steady, the edges' flow-pressure
    coefficient gains 2 C_vl each (textbook Kc: C_vl for the load flow, about a quarter of
    the edges' sum), and the mode's damping is still the energy balance of the edges."""
    point = steady_point(LEAKY, 0.035, v=v)
    d = HydraulicPlant(LEAKY).derivatives(point.t, [point.x, point.v, point.p1, point.p2,
                                                    point.xv, point.vxv], point.u, point.F_ext)
    assert abs(d[1]) < 1e-6 and abs(d[2]) < 1e-3 and abs(d[3]) < 1e-3
    model = linearize_plant(LEAKY, point)
    ex, tb = exact_coefficients(LEAKY, model), textbook_coefficients(LEAKY, model)
    dry = exact_coefficients(PAPER, linearize_plant(PAPER, steady_point(PAPER, 0.035, v=v)))
    if v is None:  # at rest the pressures do not move, so the edges differ by 2 C_vl only
        assert ex["Kc1"] - dry["Kc1"] == pytest.approx(2 * LEAKY.C_vl, rel=1e-6)
        assert ex["Kc2"] - dry["Kc2"] == pytest.approx(2 * LEAKY.C_vl, rel=1e-6)
    assert tb["Kc"] == pytest.approx((ex["Kc1"] + ex["Kc2"]) / 4.0, rel=0.05)
    assert ex["zeta"] > 1.5 * dry["zeta"]  # the leakage damps the hydraulic mode
    assert ex["zeta"] == pytest.approx(ex["zeta_edges"], rel=3e-2)
