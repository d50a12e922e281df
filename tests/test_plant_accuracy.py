"""Accuracy of the fixed-step RK4 at the default h_max against scipy at rtol 1e-10.

Closed loop with a sampled P controller u = Kp (x_d - x), Kp = 30 V/m, sampled every
1 ms and held (zero-order hold) over the step, exactly as a co-simulation master drives
the FMU. The reference integrates the same right-hand side (``HydraulicPlant.derivatives``)
over each 1 ms hold interval with LSODA (and Radau on a short horizon) at rtol 1e-10.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest
from scipy.integrate import solve_ivp

from plant_fmu.parameters import PlantParameters, parameter_set
from plant_fmu.physics import HydraulicPlant

KP = 30.0  # V/m: at 50 V/m the paper valve already oscillates at turnarounds (docs/plant.md)
DT = 1e-3  # s, controller sample time = communication step
ATOL = [1e-13, 1e-11, 1e-4, 1e-4, 1e-13, 1e-11]  # x, v, p1, p2, xv, vxv


def paper_sinusoid(t: float) -> float:
    """The paper's reference 35 + 25 sin(pi t / 2) mm, in m."""
    return 0.035 + 0.025 * math.sin(math.pi * t / 2.0)


def near_stops_sinusoid(t: float) -> float:
    """50 + 45 sin(pi t / 2) mm: passes within 5 mm of both end stops (0 and 100 mm)."""
    return 0.050 + 0.045 * math.sin(math.pi * t / 2.0)


def rk4_run(params: PlantParameters, x_d: Callable[[float], float], t_end: float,
            kp: float = KP) -> list[float]:
    plant = HydraulicPlant(params)
    xs = []
    for i in range(int(round(t_end / DT))):
        t = i * DT
        plant.advance(t, DT, kp * (x_d(t) - plant.x), 0.0)
        xs.append(plant.x)
    return xs


def reference_run(params: PlantParameters, x_d: Callable[[float], float], t_end: float,
                  method: str, kp: float = KP) -> list[float]:
    plant = HydraulicPlant(params)  # used only for its derivatives()
    y = plant.state
    xs = []
    for i in range(int(round(t_end / DT))):
        t = i * DT
        u = kp * (x_d(t) - y[0])
        sol = solve_ivp(lambda tt, yy, u=u: plant.derivatives(tt, yy, u, 0.0), (t, t + DT), y,
                        method=method, rtol=1e-10, atol=ATOL)
        assert sol.success
        y = [float(c) for c in sol.y[:, -1]]
        xs.append(y[0])
    return xs


def test_default_h_max_within_1um_of_lsoda_over_10s_of_the_paper_sinusoid() -> None:
    params = PlantParameters()
    ref = reference_run(params, paper_sinusoid, 10.0, "LSODA")
    rk4 = rk4_run(params, paper_sinusoid, 10.0)
    err = max(abs(a - b) for a, b in zip(rk4, ref, strict=True))
    assert err < 1e-6
    # it is a real tracking run: the piston swept the 10..60 mm range
    assert min(ref) < 0.012 and max(ref) > 0.058


def test_lsoda_reference_agrees_with_radau() -> None:
    params = PlantParameters()
    lsoda = reference_run(params, paper_sinusoid, 0.1, "LSODA")
    radau = reference_run(params, paper_sinusoid, 0.1, "Radau")
    assert max(abs(a - b) for a, b in zip(lsoda, radau, strict=True)) < 1e-9


@pytest.mark.parametrize("name, kp", [("paper", KP), ("realistic_valve", 1500.0)])
def test_default_h_max_stable_and_accurate_within_5mm_of_the_end_stops(name: str,
                                                                      kp: float) -> None:
    """One period of a sinusoid reaching 5 mm from each stop; the small valve (about 50x
    less flow per volt) gets a 50x larger gain for a similar loop bandwidth. The run starts
    on the reference so that the command never saturates: the spool stroke limit is a
    projection after each substep, which the smooth reference cannot represent."""
    params = parameter_set(name).with_changes(x0=near_stops_sinusoid(0.0))
    ref = reference_run(params, near_stops_sinusoid, 4.0, "LSODA", kp)
    rk4 = rk4_run(params, near_stops_sinusoid, 4.0, kp)
    assert all(math.isfinite(x) for x in rk4)
    assert max(abs(a - b) for a, b in zip(rk4, ref, strict=True)) < 1e-6
    assert min(ref) < params.x_min + 0.0065 and max(ref) > params.x_max - 0.0065
