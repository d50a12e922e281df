"""``ehss fit`` recovers known plant parameter changes from rig-like data the project makes
(the closed loop on a changed plant, through noisy and quantised sensors), the fitted
model predicts a held-out experiment to the noise level, and the standard errors it
reports agree with the scatter of the estimates over repeated noise seeds.

Short experiments on the native pair (the first 4 s of the shipped example's
experiments) keep the runtime modest.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.fit import run_fit
from orchestration.apps.fit.synthetic import measured_frame, write_csv
from orchestration.resources import fmu_file

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "fit_example"
FIT, HELD_OUT = EXAMPLE / "multisine.toml", EXAMPLE / "validate.toml"
SHORT = ["stop_time=4.0"]
NATIVE = [f"fmus.plant={str(fmu_file('EhssPlantNative.fmu'))!r}",
          f"fmus.controller={str(fmu_file('EhssControllerNative.fmu'))!r}"]
#: The "rig": the realistic_valve cylinder with other beta_e, Kv, F_c and B (initial
#: values of the fit: 8e8 Pa, 1.913e-5 m/V, 0 N, 0 N s/m).
TRUTH = {"beta_e": 6.0e8, "Kv": 1.6e-5, "F_c": 40.0, "B": 800.0}
#: Its sensors: white noise and quantisation on position and pressures.
SENSORS = {"x_noise": 2e-6, "x_res": 1e-6, "p_noise": 2e4, "p_res": 1e3}


def rig_data(scenario: Path, path: Path, seed: int, pressures: bool = True) -> Path:
    """What the rig measures in ``scenario`` (its first 4 s), sampled at 500 Hz."""
    truth = [f"plant.parameters.{k}={v!r}" for k, v in TRUTH.items()]
    frame = measured_frame(scenario, [*truth, *SHORT, *NATIVE], {**SENSORS, "seed": seed},
                           pressures=pressures, every=2)
    return write_csv(frame, path)


def test_recovers_known_changes_and_predicts_a_held_out_experiment(tmp_path: Path) -> None:
    data = rig_data(FIT, tmp_path / "fit.csv", seed=21)
    held = rig_data(HELD_OUT, tmp_path / "held.csv", seed=22)
    run = run_fit([(FIT, data)], list(TRUTH), tmp_path / "out", overrides=SHORT,
                  validate=[(HELD_OUT, held)], plots=False)
    out = run.outcome
    for name, true in TRUTH.items():
        initial = next(p.initial for p in out.parameters if p.name == name)
        assert out.determined[name]
        assert abs(out.values[name] - true) <= 4 * out.std[name], (name, out.values[name])
        assert out.std[name] < 0.1 * abs(true - initial)  # a real change, well resolved
    # at the fitted values, simulated minus measured is the sensor noise, no more
    for rms, sigma in ((out.rms[0], out.sigma[0]), (run.validations[0].rms,
                                                     run.validations[0].sigma)):
        for name in ("x", "p1", "p2"):
            assert rms[name] < 1.3 * sigma[name], (name, rms[name], sigma[name])
    before, after = run.validations[0].rms_initial["x"], run.validations[0].rms["x"]
    assert after < before / 5


def test_standard_errors_agree_with_the_scatter_over_noise_seeds(tmp_path: Path) -> None:
    seeds = range(31, 37)
    estimates, stds = [], []
    for seed in seeds:
        data = rig_data(FIT, tmp_path / f"fit_{seed}.csv", seed=seed)
        out = run_fit([(FIT, data)], list(TRUTH), tmp_path / f"out_{seed}",
                      overrides=SHORT, plots=False).outcome
        estimates.append([out.values[n] for n in TRUTH])
        stds.append([out.std[n] for n in TRUTH])
    scatter = np.std(estimates, axis=0, ddof=1)
    reported = np.sqrt(np.mean(np.square(stds), axis=0))
    # six seeds estimate a standard deviation to about +-30 %; the reported errors must
    # neither claim a precision the data do not have nor drown it
    for name, s, r in zip(TRUTH, scatter, reported, strict=True):
        assert 0.5 < r / s < 3.0, (name, r, s)
    bias = np.mean(estimates, axis=0) - np.array(list(TRUTH.values()))
    assert np.all(np.abs(bias) < 3 * reported / math.sqrt(len(seeds)) + 1.5 * scatter)


def test_a_parameter_without_effect_and_a_product_are_reported_not_determined(
        tmp_path: Path) -> None:
    # Cd and Kv enter the valve flow only as their product (Eq. 2: q = Cd w Kv u ...), and
    # the end stops' stiffness does nothing while the piston stays clear of the stops
    data = rig_data(FIT, tmp_path / "fit.csv", seed=41)
    out = run_fit([(FIT, data)], ["Kv", "Cd", "k_stop"], tmp_path / "out",
                  overrides=SHORT, plots=False).outcome
    assert not out.determined["k_stop"]
    assert not math.isfinite(out.std["k_stop"])
    assert not out.determined["Kv"] and not out.determined["Cd"]
    c = out.correlation["Kv"]["Cd"]
    assert not math.isfinite(c) or abs(c) > 0.95
