"""Exact directional derivatives of the native plant (fmi2GetDirectionalDerivative, forward
mode through the C core's right-hand side: plant_directional in plant_fmu/c/plant_core.c)
against an eighth-order central finite difference of the Python reference
(``HydraulicPlant.derivatives`` and ``make_rhs`` of plant_fmu/physics.py), at operating points
across the stroke, near and in both end stops, on both sides of the laminar transition, with
the metering edges of either spool sign, with friction, and with a spool that has dynamics.

Agreement is to 1e-8 relative: per unknown, |J - J_fd| s_j <= 1e-8 max_k |J_fd,k| s_k, with
s the natural scale of each known (the Jacobian scaled to the variables' ranges, so that an
entry that is tiny against its row is not asked for more digits than the row has). Where
the reference does not depend on a known, its difference is exactly 0, and so must the
FMU's derivative be. Both interfaces give the same numbers (Co-Simulation at the state after
a step).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from orchestration.master.fmi import logging_callbacks, release
from plant_fmu.parameters import PlantParameters, parameter_set
from plant_fmu.physics import HydraulicPlant
from support.me_plant import MePlant

#: The knowns (states, inputs), their finite-difference steps and natural scales.
STEP = {"x": 1e-7, "v": 1e-7, "p1": 1.0, "p2": 1.0, "spool_x": 1e-9, "spool_v": 1e-7,
        "u": 1e-6, "F_ext": 1e-2}
SCALE = {"x": 0.1, "v": 0.1, "p1": 1e6, "p2": 1e6, "spool_x": 1e-3, "spool_v": 1.0,
         "u": 1.0, "F_ext": 1e3}
#: Central difference of order 8: f'(0) ~ sum c_k (f(k h) - f(-k h)) / h.
FD8 = ((1, 4.0 / 5.0), (2, -1.0 / 5.0), (3, 4.0 / 105.0), (4, -1.0 / 280.0))
UNKNOWNS = ("v", "a", "dp1", "dp2", "spool_v", "spool_a", "x", "p1", "p2", "pL", "q1", "q2",
            "xv", "F_spring")


def reference(plant: HydraulicPlant, t: float, point: Mapping[str, float]) -> dict[str, float]:
    """Every unknown at ``point`` by the Python reference. The ME state derivatives are
    HydraulicPlant.derivatives, with der(spool_x) = spool_v also for the static valve
    (inert spool states there: plant_core.h)."""
    y = [point[n] for n in ("x", "v", "p1", "p2", "spool_x", "spool_v")]
    u, F = point["u"], point["F_ext"]
    dy = plant.derivatives(t, y, u, F)
    static = plant.params.omega_v <= 0.0
    xe = plant.static_spool(u) if static else plant._clip_spool(y[4])
    a, _, _, q1, q2, fs = plant._rhs(t, y[0], y[1], y[2], y[3], xe, F, True)
    return {"v": dy[0], "a": a, "dp1": dy[2], "dp2": dy[3], "spool_v": y[5],
            "spool_a": dy[5], "x": y[0], "p1": y[2], "p2": y[3],
            "pL": y[2] - plant.params.A2 / plant.params.A1 * y[3], "q1": q1, "q2": q2,
            "xv": xe if static else y[4], "F_spring": fs}


def finite_difference(plant: HydraulicPlant, t: float, point: Mapping[str, float],
                      known: str) -> dict[str, float]:
    h = STEP[known]
    out = dict.fromkeys(UNKNOWNS, 0.0)
    for k, c in FD8:
        up = reference(plant, t, {**point, known: point[known] + k * h})
        down = reference(plant, t, {**point, known: point[known] - k * h})
        for name in UNKNOWNS:
            out[name] += c * (up[name] - down[name])
    return {name: value / h for name, value in out.items()}


PAPER = parameter_set("paper")
REALISTIC = parameter_set("realistic_valve")  # a small servo valve with spool dynamics
FRICTION = replace(PAPER, F_c=40.0, F_st=20.0, B=200.0, k=1000.0)
DYNAMIC = replace(PAPER, omega_v=600.0, zeta_v=0.7)
LEAKY = replace(PAPER, C_vl=3e-12)  # a valve with laminar leakage at its edges
LAM = PAPER.dp_lam
BASE = {"x": 0.05, "v": 0.02, "p1": 2.0e6, "p2": 1.5e6, "spool_x": 0.0, "spool_v": 0.0,
        "u": 2.0, "F_ext": 150.0}
#: (name, parameters, point): each a different branch of the right-hand side.
POINTS = [
    ("mid_stroke_extending", PAPER, BASE),
    ("retracting_other_edges", PAPER, {**BASE, "x": 0.02, "v": -0.03, "u": -3.0}),
    ("across_the_stroke_near_x_min", PAPER, {**BASE, "x": 0.004, "u": 0.7}),
    ("near_the_extended_stop", PAPER, {**BASE, "x": PAPER.x_max - 2e-6}),
    ("in_the_extended_stop", PAPER, {**BASE, "x": PAPER.x_max + 5e-5, "v": 0.01}),
    ("in_the_retracted_stop", PAPER, {**BASE, "x": PAPER.x_min - 5e-5, "v": -0.01,
                                      "u": -1.0}),
    ("laminar_just_outside", PAPER, {**BASE, "p1": PAPER.ps - 1.001 * LAM}),
    ("laminar_just_inside", PAPER, {**BASE, "p1": PAPER.ps - 0.999 * LAM,
                                    "p2": PAPER.p0 + 0.5 * LAM}),
    ("laminar_deep_inside_retracting", PAPER, {**BASE, "p1": PAPER.p0 + 0.2 * LAM,
                                               "u": -0.5}),
    ("command_saturated", PAPER, {**BASE, "u": 12.0}),
    ("friction_near_rest", FRICTION, {**BASE, "v": 2e-4, "u": 0.3}),
    ("friction_sliding", FRICTION, {**BASE, "v": -0.01, "u": -1.0}),
    ("small_servo_valve", REALISTIC, {**BASE, "spool_x": 1e-5, "spool_v": 1e-3, "u": 2.0}),
    ("spool_dynamics", DYNAMIC, {**BASE, "spool_x": 3e-4, "spool_v": 0.05, "u": 1.5}),
    ("valve_leakage_near_null", LEAKY, {**BASE, "v": 1e-4, "u": 0.02}),
    ("valve_leakage_retracting", LEAKY, {**BASE, "v": -0.01, "u": -0.8}),
    ("spool_dynamics_negative", DYNAMIC, {**BASE, "spool_x": -2e-4, "spool_v": -0.02,
                                          "u": -4.0}),
]


def _changed(params: PlantParameters) -> dict[str, float]:
    default = vars(PlantParameters())
    return {k: float(v) for k, v in vars(params).items() if default[k] != v}


@pytest.mark.parametrize(("name", "params", "point"), POINTS, ids=[p[0] for p in POINTS])
def test_directional_derivatives_equal_high_order_differences(
        name: str, params: PlantParameters, point: dict[str, float],
        native_plant_fmu_path: Path, tmp_path: Path) -> None:
    plant = HydraulicPlant(params)
    me = MePlant(native_plant_fmu_path, tmp_path / "u", _changed(params))
    t = 0.5
    me.set(t, [point[n] for n in me.states], point["u"], point["F_ext"])
    exact = {known: dict(zip(UNKNOWNS, me.directional(UNKNOWNS, known), strict=True))
             for known in STEP}
    assert me.derivatives_now() == pytest.approx(
        [reference(plant, t, point)[n] for n in me.derivatives], rel=1e-12, abs=1e-12)
    me.close()
    for unknown in UNKNOWNS:
        fd = {known: finite_difference(plant, t, point, known)[unknown] for known in STEP}
        row = max(abs(fd[k]) * SCALE[k] for k in STEP)
        for known in STEP:
            got, want = exact[known][unknown], fd[known]
            if want == 0.0:
                assert got == 0.0, (name, unknown, known, got)
            else:
                assert abs(got - want) * SCALE[known] <= 1e-8 * row, (
                    name, unknown, known, got, want, row)
    # the point is what its name says: a real test of that branch
    assert any(exact[k]["a"] != 0.0 for k in STEP)


def test_co_simulation_gives_the_same_partials(native_plant_fmu_path: Path,
                                               tmp_path: Path) -> None:
    """After a Co-Simulation step the partials are those of the model at the step's end
    state (and the inputs set now): the ME instance set to that state gives the same."""
    md = read_model_description(str(native_plant_fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    callbacks, key = logging_callbacks(lambda _s, _t: None)
    cs = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(native_plant_fmu_path),
                                                        str(tmp_path / "cs")),
                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cs")
    cs.instantiate(callbacks=callbacks)
    cs.setupExperiment(startTime=0.0)
    cs.enterInitializationMode()
    cs.exitInitializationMode()
    for k in range(20):
        cs.setReal([vr["u"]], [2.0])
        cs.doStep(k * 1e-3, 1e-3)
    state = cs.getReal([vr[n] for n in ("x", "v", "p1", "p2")])
    unknowns = [vr[n] for n in UNKNOWNS]
    by_cs = {k: cs.getDirectionalDerivative(unknowns, [vr[k]], [1.0]) for k in STEP}
    cs.terminate()
    cs.freeInstance()
    release(key)
    me = MePlant(native_plant_fmu_path, tmp_path / "me")
    me.set(0.02, [*state, 0.0, 0.0], 2.0, 0.0)
    by_me = {k: me.directional(UNKNOWNS, k) for k in STEP}
    me.close()
    assert by_cs == by_me
    assert all(math.isfinite(d) for row in by_cs.values() for d in row)


def test_a_value_reference_that_is_no_known_is_refused(native_plant_fmu_path: Path,
                                                       tmp_path: Path) -> None:
    me = MePlant(native_plant_fmu_path, tmp_path / "u", name="refuse")
    with pytest.raises(Exception, match="fmi2GetDirectionalDerivative"):
        me.fmu.getDirectionalDerivative([me.vr["a"]], [me.vr["m"]], [1.0])
    assert any("value reference" in m and "is not a continuous state or an input" in m
               for m in me.messages), me.messages
    me.fmu.freeInstance()
