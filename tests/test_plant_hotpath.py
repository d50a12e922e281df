"""The plant's Python reference equals a second, plain implementation bit for bit.

``plant_fmu.physics`` is the readable reference of the numerics that the C core transcribes
(docs/plant.md, "Numerics, exactly"). This file keeps a straightforward implementation of
the same equations, written from docs/plant.md with no regard for speed: the right-hand
side of Eqs. (2), (5), (1), a generic RK4 over a state list, the substep rule and the
projections. On many random
parameter sets, states, inputs and step sizes (hypothesis) ``make_rhs`` and
``HydraulicPlant.advance`` must give exactly (``==``) the reference's numbers: the same
floating-point operations in the same order. Through fmpy, the slave's own fmi2GetReal /
fmi2SetReal (which skip pythonfmu's per-value type check) return the physics values.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fmu_common.ehss_math import tanh
from plant_fmu.parameters import PlantParameters, derived_quantities, parameter_set
from plant_fmu.physics import HydraulicPlant, NonFiniteError, StateRangeError, make_rhs
from support.physics_reference import reference_plant

PAPER = PlantParameters()


# -- the reference ---------------------------------------------------------------------------
def signed_root(d: float, p: PlantParameters) -> float:
    """sqrt(d) for d >= dp_lam, -sqrt(-d) for d <= -dp_lam, else the C1 odd cubic (Pa^0.5)."""
    if d >= p.dp_lam:
        return math.sqrt(d)
    if d <= -p.dp_lam:
        return -math.sqrt(-d)
    z = d * (1.0 / p.dp_lam if p.dp_lam > 0.0 else 0.0)
    return math.sqrt(p.dp_lam) * z * (5.0 - z * z) * 0.25


def reference_rhs(p: PlantParameters, t: float, x: float, v: float, p1: float, p2: float,
                  xe: float, F_ext: float) -> tuple[float, float, float, float, float, float]:
    """(a, dp1/dt, dp2/dt, q1, q2, F_spring) of Eqs. (1), (2), (5), docs/plant.md items 1-6."""
    if xe >= 0.0:  # Eq. (2) with the spool sign
        drop1, drop2 = p.ps - p1, p2 - p.p0
    else:
        drop1, drop2 = p1 - p.p0, p.ps - p2
    kq = p.Cd * p.w * math.sqrt(2.0 / p.rho)
    cq = kq * xe
    q1 = cq * signed_root(drop1, p)
    q2 = cq * signed_root(drop2, p)
    leak = p.Ci * (p1 - p2)  # Eq. (5), second line sign-corrected
    g1 = p.beta_e / (p.V10 + p.A1 * x)  # chamber stiffnesses, Pa/m3
    g2 = p.beta_e / (p.V20 - p.A2 * x)
    dp1 = g1 * (q1 - (leak + p.Ce * p1 + p.A1 * v))
    dp2 = g2 * ((leak - p.Ce * p2 + p.A2 * v) - q2)
    if p1 <= p.p0 and dp1 < 0.0:
        dp1 = 0.0
    if p2 <= p.p0 and dp2 < 0.0:
        dp2 = 0.0
    F = p.A1 * p1 - p.A2 * p2 - p.k * x - p.B * v - F_ext  # Eq. (1)
    if p.F_c > 0.0:
        F -= p.F_c * tanh(v * (1.0 / p.v_c))  # the portable tanh (docs/plant.md)
    spring = 0.0
    if p.t_spring_on <= t < p.t_spring_off:
        spring = p.k_spring * (x - p.x_spring0) + p.F_spring0
        if spring > 0.0:  # tension only
            F -= spring
        else:
            spring = 0.0
    if x > p.x_max:
        stop = p.k_stop * (x - p.x_max) + p.c_stop * v
        if stop > 0.0:
            F -= stop
    elif x < p.x_min:
        stop = p.k_stop * (p.x_min - x) - p.c_stop * v
        if stop > 0.0:
            F += stop
    return F * (1.0 / p.m), dp1, dp2, q1, q2, spring


def clip(value: float, lim: float) -> float:
    """``value`` limited to [-lim, lim]."""
    return lim if value > lim else (-lim if value < -lim else value)


def reference_substeps(p: PlantParameters, h: float, x: float, xe_abs: float) -> int:
    """n = max(accuracy rule, stiffness rule), docs/plant.md advance 4."""
    n_h = max(1, math.ceil(h / p.h_max - 1e-9))
    kq_g = (p.Cd * p.w * math.sqrt(2.0 / p.rho) * (1.25 / math.sqrt(p.dp_lam))
            if p.dp_lam > 0.0 else 0.0)
    V = min(p.V10 + p.A1 * x, p.V20 - p.A2 * x)
    lam = p.beta_e * (kq_g * xe_abs + (p.Ci + p.Ce)) / V if V > 0.0 else math.inf
    r = h * lam / 2.0
    n_s = 1 if r <= 1.0 else (10000 if r >= 10000 else math.ceil(r - 1e-9))
    return max(n_h, n_s)


def reference_advance(p: PlantParameters, t: float, h: float, y: list[float], u: float,
                      F_ext: float) -> tuple[list[float], int]:
    """State [x, v, p1, p2, xv, vxv] after one step of h (s) from y, and the substeps."""
    lim = p.spool_limit()
    xc = p.Kv * clip(u, p.u_max)
    static = p.omega_v <= 0.0
    if static:
        xe_abs = abs(clip(xc, lim))
    else:
        xe_abs = min(max(abs(y[4]) + abs(y[5]) * h, abs(xc)), lim)
    n = reference_substeps(p, h, y[0], xe_abs)

    def f(ti: float, s: list[float]) -> list[float]:
        if static:
            a, dp1, dp2 = reference_rhs(p, ti, s[0], s[1], s[2], s[3], clip(xc, lim), F_ext)[:3]
            return [s[1], a, dp1, dp2]
        a, dp1, dp2 = reference_rhs(p, ti, s[0], s[1], s[2], s[3], clip(s[4], lim), F_ext)[:3]
        w = p.omega_v
        return [s[1], a, dp1, dp2, s[5], w * w * (xc - s[4]) - 2.0 * p.zeta_v * w * s[5]]

    s = list(y[:4]) if static else list(y)
    hs = h / n
    hh = 0.5 * hs
    for i in range(n):  # classical RK4, then the projections
        ti = t + i * hs
        k1 = f(ti, s)
        k2 = f(ti + hh, [a + hh * b for a, b in zip(s, k1, strict=True)])
        k3 = f(ti + hh, [a + hh * b for a, b in zip(s, k2, strict=True)])
        k4 = f(ti + hs, [a + hs * b for a, b in zip(s, k3, strict=True)])
        s = [a + hs / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
             for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4, strict=True)]
        s[2], s[3] = max(s[2], p.p0), max(s[3], p.p0)
        if not static:
            if s[4] > lim:
                s[4], s[5] = lim, min(s[5], 0.0)
            elif s[4] < -lim:
                s[4], s[5] = -lim, max(s[5], 0.0)
    if static:
        s += [clip(xc, lim), 0.0]
    return s, n


def reference_out_of_range(p: PlantParameters, y: list[float]) -> bool:
    """docs/plant.md, "Physical ranges": the position beyond an end stop by more than
    x_margin, or a pressure above p_max."""
    limits = derived_quantities(vars(p))
    x, p1, p2 = y[0], y[2], y[3]
    return (x > p.x_max + limits["x_margin"] or x < p.x_min - limits["x_margin"]
            or p1 > limits["p_max"] or p2 > limits["p_max"])


# -- random cases --------------------------------------------------------------------------
def _finite(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


BASES = [PAPER, parameter_set("realistic_valve")]



def _parameter_set(base: PlantParameters, changes: dict) -> PlantParameters:
    """``base`` with ``changes``; ``window`` = (t_spring_on, duration) of the spring, s."""
    if "window" in changes:
        t_on, duration = changes.pop("window")
        changes.update(t_spring_on=t_on, t_spring_off=t_on + duration)
    return base.with_changes(**changes)


parameters = st.builds(
    _parameter_set,
    st.sampled_from(BASES),
    st.fixed_dictionaries({}, optional={
        "F_c": _finite(0.0, 50.0), "v_c": _finite(1e-3, 0.05), "B": _finite(0.0, 500.0),
        "k": _finite(0.0, 1e4), "Ce": _finite(0.0, 1e-12), "Ci": _finite(0.0, 1e-11),
        "dp_lam": st.sampled_from([0.0, 1e3, 1e4, 1e5]),
        "k_spring": st.sampled_from([0.0, 500.0, 2000.0]),
        "F_spring0": _finite(-50.0, 50.0), "x_spring0": _finite(0.0, 0.05),
        "window": st.tuples(_finite(0.0, 0.2), _finite(0.0, 0.3)),
        "omega_v": st.sampled_from([0.0, 300.0, 2 * math.pi * 100]),
        "zeta_v": _finite(0.1, 1.0), "xv_max": st.sampled_from([0.0, 1e-4, 4e-3]),
        "h_max": st.sampled_from([1e-4, 2.5e-4, 5e-4, 9e-4]),
        "p0": st.sampled_from([0.0, 1e5]),
    }))

# positions inside and beyond both end stops (V1, V2 stay > 0), pressures spanning negative
# stage values, zero drop, ps and beyond, spool openings of both signs and beyond the stroke
states = st.tuples(_finite(-0.005, 0.105), _finite(-2.0, 2.0), _finite(-1e5, 9e6),
                   _finite(-1e5, 9e6), _finite(-2e-4, 2e-4), _finite(-5.0, 5.0))


@settings(max_examples=400, deadline=None)
@given(p=parameters, y=states, xe=_finite(-1.2e-2, 1.2e-2), t=_finite(0.0, 0.3),
       F_ext=_finite(-500.0, 500.0))
def test_make_rhs_equals_the_reference(p: PlantParameters, y: tuple, xe: float, t: float,
                                       F_ext: float) -> None:
    rhs = make_rhs(p.validate())
    x, v, p1, p2 = y[:4]
    ref = reference_rhs(p, t, x, v, p1, p2, xe, F_ext)
    assert rhs(t, x, v, p1, p2, xe, F_ext) == ref[:3]
    assert rhs(t, x, v, p1, p2, xe, F_ext, True) == ref


def _check_advance(p: PlantParameters, y: tuple, t: float, h: float, u: float,
                   F_ext: float) -> None:
    plant = HydraulicPlant(p)
    plant.set_state(y, t)
    expected, n = reference_advance(p, t, h, list(y), u, F_ext)
    if not all(math.isfinite(c) for c in expected):
        with pytest.raises(NonFiniteError):
            plant.advance(t, h, u, F_ext)
        assert plant.state == list(y)
        return
    if reference_out_of_range(p, expected):
        with pytest.raises(StateRangeError):
            plant.advance(t, h, u, F_ext)
        assert plant.state == list(y)
        return
    plant.advance(t, h, u, F_ext)
    assert plant.state == expected
    assert plant.last_substeps == n
    assert plant.t == t + h
    lim = p.spool_limit()
    xe = clip(p.Kv * clip(u, p.u_max), lim) if p.omega_v <= 0.0 else clip(expected[4], lim)
    a, _, _, q1, q2, fs = reference_rhs(p, t + h, *expected[:4], xe, F_ext)
    assert (plant.a, plant.q1, plant.q2, plant.F_spring) == (a, q1, q2, fs)
    assert plant.pL == expected[2] - (p.A2 / p.A1) * expected[3]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(p=parameters, y=states, t=_finite(0.0, 0.3),
       h=st.sampled_from([1e-4, 5e-4, 1e-3, 1e-3, 1e-3, 2e-3, 3.7e-4]),
       u=st.one_of(_finite(-0.3, 0.3), _finite(-12.0, 12.0)), F_ext=_finite(-500.0, 500.0))
def test_advance_equals_the_reference(p: PlantParameters, y: tuple, t: float, h: float,
                                      u: float, F_ext: float) -> None:
    _check_advance(p.validate(), y, t, h, u, F_ext)


def _closed_loop(p: PlantParameters, steps: int, kp: float) -> None:
    """Chained steps of a P loop on the paper sinusoid, each step against the reference."""
    plant = HydraulicPlant(p)
    for i in range(steps):
        t = i * 1e-3
        u = kp * (0.035 + 0.025 * math.sin(math.pi * t / 2.0) - plant.x)
        y = plant.state
        expected, n = reference_advance(p, t, 1e-3, y, u, 10.0)
        plant.advance(t, 1e-3, u, 10.0)
        assert (plant.state, plant.last_substeps) == (expected, n)


@pytest.mark.parametrize("name, changes, kp", [
    ("paper", {}, 30.0),
    ("paper", {"k_spring": 2000.0, "x_spring0": 0.02, "t_spring_on": 0.05, "F_c": 20.0,
               "v_c": 0.01, "B": 100.0, "k": 50.0, "Ce": 1e-13}, 30.0),
    ("realistic_valve", {}, 1500.0),
])
def test_closed_loop_trajectory_equals_the_reference(name: str, changes: dict,
                                                     kp: float) -> None:
    _closed_loop(parameter_set(name).with_changes(**changes), 300, kp)


@pytest.mark.parametrize("omega_v", [0.0, 2 * math.pi * 80])
@pytest.mark.parametrize("x0, u", [(0.099, 10.0), (0.099, 1.0), (0.001, -10.0)])
def test_end_stop_contact_equals_the_reference(omega_v: float, x0: float, u: float) -> None:
    """Driven into a stop (cavitation, stiff contacts, hundreds of substeps)."""
    p = PAPER.with_changes(x0=x0, omega_v=omega_v)
    plant = HydraulicPlant(p)
    for i in range(20):
        t = i * 1e-3
        expected, n = reference_advance(p, t, 1e-3, plant.state, u, 0.0)
        plant.advance(t, 1e-3, u, 0.0)
        assert (plant.state, plant.last_substeps) == (expected, n)
    assert plant.last_substeps > 100


# -- the slave's fmi2GetReal / fmi2SetReal ---------------------------------------------------
OUTPUTS = ("x", "v", "a", "p1", "p2", "pL", "q1", "q2", "xv", "F_spring", "x_meas",
           "p1_meas", "p2_meas")


def test_fmu_get_and_set_real_give_the_physics_values(plant_fmu_path: Path,
                                                      tmp_path: Path) -> None:
    """Every output through fmi2GetReal (any order, repeated, mixed with parameters) is the
    physics module's value bit for bit; fmi2SetReal sets inputs and parameters."""
    changes = {"omega_v": 2 * math.pi * 100, "Kv": 1.9e-5, "k_spring": 2000.0,
               "x_spring0": 0.02, "t_spring_on": 0.01, "x_noise": 1e-5, "p_noise": 1e3,
               "p_res": 100.0, "x_res": 1e-6}
    md = read_model_description(str(plant_fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(plant_fmu_path), str(tmp_path)),
                    modelIdentifier="EhssPlant", instanceName="hotpath")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    names = list(changes)
    fmu.setReal([vr[n] for n in names], [changes[n] for n in names])
    fmu.exitInitializationMode()
    plant, sensors = reference_plant(PlantParameters(**changes))
    refs = [vr[n] for n in OUTPUTS]
    for i in range(60):
        t = i * 1e-3
        u, F_ext = 3.0 * math.sin(40.0 * t), 50.0 * i
        fmu.setReal([vr["F_ext"], vr["u"]], [F_ext, u])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=1e-3)
        plant.advance(t, 1e-3, u, F_ext)
        sensors.sample(plant.x, plant.p1, plant.p2)
        expected = [getattr(sensors if n.endswith("_meas") else plant, n) for n in OUTPUTS]
        assert fmu.getReal(refs) == expected
        assert fmu.getReal(refs[::-1]) == expected[::-1]
        assert fmu.getReal([vr["u"], vr["x"], vr["Kv"], vr["F_ext"]]) == [u, plant.x, 1.9e-5,
                                                                          F_ext]
    fmu.terminate()
    fmu.freeInstance()
