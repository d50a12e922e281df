"""The rule-based start designs (orchestration.apps.linear.design): the PID's crossover is
the largest of its grid that meets the margins (the next grid point does not), and the
sliding laws' design follows its stated pole and bandwidth rule."""

from __future__ import annotations

import math

import pytest

from orchestration.apps.linear import design
from orchestration.apps.linear.laws import linear_law
from orchestration.apps.linear.loop import close_loop
from orchestration.apps.study.define.experiments import scenario_path
from orchestration.apps.study.run.presets import scales_for
from orchestration.scenario import load_scenario


def _scenario(law: str, plant_set: str = "paper"):
    return load_scenario(scenario_path("no_load"), [f'plant.parameter_set="{plant_set}"',
                                                    f'controller.algorithm="{law}"'])


def test_the_pid_crossover_is_the_largest_that_meets_the_margins() -> None:
    from dataclasses import replace

    from controller_fmu.controller import ControllerConfig

    sc = _scenario("pid")
    kx = scales_for(sc).vel_per_volt
    d = design.pid_design(sc, kx, x_op=0.035)
    wc = d.values["omega_c"]
    assert d.values["omega_i"] == pytest.approx(wc / design.PID_CORNER_RATIO)
    assert d.values["kappa_ff"] == 1.0 and d.values["tau_d"] == 0.0
    assert d.values["tau_f"] == pytest.approx(design.PID_FILTER_SAMPLES * 1e-3)
    assert d.figures["gain_margin_db"] >= design.PID_GAIN_MARGIN_DB
    assert d.figures["phase_margin_deg"] >= design.PID_PHASE_MARGIN_DEG
    # one grid step further up breaks the rule
    _params, model = design._model(sc, 0.035)
    base = ControllerConfig(**dict(sc.controller_parameters)).validate()
    up = wc * 10 ** (1 / design.GRID_PER_DECADE)
    kp = up / kx
    cfg = replace(base, Kp=kp, Ki=kp * up / design.PID_CORNER_RATIO, Kd=0.0,
                  Tf=d.values["tau_f"], Kff=1.0 / kx)
    gm, pm, stable = design._margins(close_loop(model, linear_law(cfg), sc.step))
    assert not (stable and gm >= design.PID_GAIN_MARGIN_DB
                and pm >= design.PID_PHASE_MARGIN_DEG)


@pytest.mark.parametrize("plant_set", ["paper", "realistic_valve"])
@pytest.mark.parametrize("law", ["smc", "asmc"])
def test_the_sliding_design_follows_its_pole_and_bandwidth_rule(law: str,
                                                                plant_set: str) -> None:
    sc = _scenario(law, plant_set)
    d = design.sliding_design(sc, law, x_op=0.035, peak_speed=0.04, spread=0.2,
                              x_res=7e-5)
    limits = [v for k, v in d.figures.items() if k.endswith("_rad_s")]
    lam = min(limits) / design.SLIDING_BANDWIDTH_RATIO
    assert d.values["lambda"] == pytest.approx(lam) and d.values["zeta"] == 1.0
    assert d.values["r"] == pytest.approx(lam)
    assert d.values["eta_v"] == pytest.approx(0.2 * 0.04)
    assert d.values["sigma"] == pytest.approx(lam * lam * 7e-5)
    assert ("g" in d.values) == (law == "asmc")
    p = sc.plant_parameters
    if p["omega_v"] > 0:  # the realistic valve's spool limits the sliding surface
        assert d.figures["omega_v_rad_s"] == p["omega_v"]
    assert math.pi / 1e-3 == pytest.approx(d.figures["nyquist_rad_s"])
