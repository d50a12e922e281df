"""The shipped paper presets pin exactly the controller's verified defaults.

``scenarios/presets/paper_{asmc,smc,pid}.toml`` copy the gains so that a change of the
controller's defaults does not silently change the shipped scenarios; this test makes
such a change loud instead (the presets once kept the first, unstable defaults).
"""

from __future__ import annotations

import tomllib
from dataclasses import asdict
from pathlib import Path

import pytest

from controller_fmu.controller import SMC, ControllerConfig, SampledController
from controller_fmu.laws import LAWS
from controller_fmu.nominal import (
    PAPER_HYDRAULICS,
    default_estimate_settings,
    nominal_model_parameters,
)

PRESETS = Path(__file__).resolve().parents[1] / "scenarios" / "presets"
#: The keys each preset must pin (every gain its law reads).
SLIDING = ("c1", "c2", "k_s", "eta", "sigma", "phi1_0", "phi2_0", "phi3_0", "phi4_0")
EXPECTED_KEYS = {
    "asmc": {*SLIDING, "gamma1", "gamma2", "gamma3", "gamma4",
             "phi1_min", "phi2_min", "phi3_min", "phi4_min",
             "phi1_max", "phi2_max", "phi3_max", "phi4_max"},
    "smc": set(SLIDING),
    "pid": {"Kp", "Ki", "Kd", "Tf", "Kff"},
}


def load(law: str) -> dict:
    """The parsed ``paper_<law>.toml``."""
    return tomllib.loads((PRESETS / f"paper_{law}.toml").read_text())


@pytest.mark.parametrize("law", sorted(EXPECTED_KEYS))
def test_paper_preset_equals_the_controller_defaults(law: str) -> None:
    preset = load(law)
    assert preset["algorithm"] == law
    params = preset["parameters"]
    assert set(params) == EXPECTED_KEYS[law]
    defaults = asdict(ControllerConfig())
    for name, value in params.items():
        assert value == defaults[name], name          # exact: written with repr()


def test_preset_estimates_are_the_nominal_settings() -> None:
    est = default_estimate_settings(nominal_model_parameters(PAPER_HYDRAULICS))
    asmc = load("asmc")["parameters"]
    assert tuple(asmc[f"phi{i}_0"] for i in range(1, 5)) == est.initial
    assert tuple(asmc[f"phi{i}_min"] for i in range(1, 5)) == est.minimum
    assert tuple(asmc[f"phi{i}_max"] for i in range(1, 5)) == est.maximum
    # the documented box: phi2 0.5-1.1 x, phi3 0-10 x, beta 0.8-1.2 x nominal
    _, phi2, phi3, beta = est.initial
    assert asmc["phi2_min"] == pytest.approx(0.5 * phi2)
    assert asmc["phi2_max"] == pytest.approx(1.1 * phi2)
    assert (asmc["phi3_min"], asmc["phi3_max"]) == (0.0, pytest.approx(10 * phi3))
    assert asmc["phi4_min"] == pytest.approx(0.8 * beta)
    assert asmc["phi4_max"] == pytest.approx(1.2 * beta)


@pytest.mark.parametrize("law", sorted(EXPECTED_KEYS))
def test_paper_preset_builds_a_controller(law: str) -> None:
    """The preset builds its own law, and one sample 1 mm below the reference at rest
    commands the valve forward within the rails, with e = x - x_d."""
    algorithm = {"asmc": 1, "smc": SMC, "pid": 3}[law]
    cfg = ControllerConfig(algorithm=algorithm, **load(law)["parameters"])
    controller = SampledController(cfg)
    assert type(controller.law).__module__ == f"controller_fmu.{LAWS[algorithm].module}"
    assert LAWS[algorithm].name == law
    x_d, x = 0.036, 0.035  # m
    u, e = controller.exchange(cfg.Ts, (x_d, 0.0, 0.0, 0.0, x, 0.0, 0.0, 1e6, 1e6))[:2]
    assert 0.0 < u <= cfg.u_max
    assert e == pytest.approx(x - x_d, rel=1e-12)
