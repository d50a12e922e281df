"""The generated RK4 steppers: specialisation to the parameter set and the compile cache.

That they compute the plain reference bit for bit, for random parameter sets with and
without each dropped term, is tests/test_plant_hotpath.py's job; this file checks what
the specialisation leaves out and that equal parameter sets share one compiled stepper.
"""

from __future__ import annotations

from plant_fmu import rk4_steppers
from plant_fmu.parameters import PlantParameters
from plant_fmu.physics import HydraulicPlant


def test_zero_terms_and_inactive_branches_are_left_out() -> None:
    plain = rk4_steppers.stepper_source(PlantParameters())
    assert "tanh" not in plain  # F_c = 0: no friction block
    assert "t_on" not in plain and "ti = t + i * hs" not in plain  # no spring, no times
    assert "Ce" not in plain and " - k * " not in plain and " - B * " not in plain
    full = rk4_steppers.stepper_source(PlantParameters(
        F_c=20.0, v_c=0.01, k_spring=2000.0, Ce=1e-13, B=100.0, k=50.0))
    assert full.count("tanh(") == 2 * 5  # 4 stages + outputs, in both steppers
    assert "ti = t + i * hs" in full and " - 1e-13 * p1" in full
    assert " - 100.0 * v" in full and " - 50.0 * x" in full


def test_constants_are_exact_literals() -> None:
    p = PlantParameters(beta_e=8.123456789012345e8, x_min=-0.001)
    source = rk4_steppers.stepper_source(p)
    assert repr(p.beta_e) in source and "(-0.001)" in source
    assert "beta" not in source.replace("beta_e", "")


def test_equal_parameter_sets_share_the_compiled_steppers() -> None:
    a = HydraulicPlant(PlantParameters(Ci=7e-13))
    b = HydraulicPlant(PlantParameters(Ci=7e-13))
    c = HydraulicPlant(PlantParameters(Ci=8e-13))
    assert a._static_step is b._static_step
    assert a._static_step is not c._static_step
    for _ in range(rk4_steppers.CACHE_SIZE + 1):  # the cache stays bounded
        rk4_steppers.make_steppers(PlantParameters(Ci=1e-13 * (_ + 1)))
    assert len(rk4_steppers._cache) <= rk4_steppers.CACHE_SIZE
