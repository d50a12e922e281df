"""The exported package in fmpy's SSP runner (``fmpy.ssp.simulation.simulate_ssp``).

fmpy's runner is Jacobi but starts every connector at 0.0 instead of the outputs after
initialisation, so its first step sees x_ref = x_meas = 0 (docs/interop.md). The test
proves that this is the only difference: ecos with the connected inputs zeroed before the
first step gives fmpy's trace within 1e-9 m, while against this project's Jacobi run the
difference is real and bounded. fmpy also labels row k with the step's start time. It
ignores the package's parameter bindings, which does not matter: the packed FMUs start at
the package's values, so a plain call runs the same system.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.ssp import third_party as tp
from orchestration.apps.ssp.reader import read_ssp
from orchestration.apps.ssp.run_ssp import run_package

pytestmark = pytest.mark.integration

STOP = 0.3  # s: the stop time of the shared package (tests/conftest.py)
STEP = 1e-3
N = 300


@pytest.fixture(scope="module")
def package(interop_package: Path) -> Path:
    """The shared 0.3 s reference package (tests/conftest.py)."""
    return interop_package


@pytest.fixture(scope="module")
def fmpy_result(package: Path) -> np.ndarray:
    return tp.run_fmpy_ssp(package, STEP, STOP)


def test_fmpy_runner_applies_the_package_parameters(package, fmpy_result):
    pset = tp.fmpy_parameter_set(package)
    names = {p.name for p in pset.parameters}
    assert {"plant.k_spring", "controller.algorithm", "plant.seed"} <= names
    # the spring (a plant parameter from plant.ssv) acted in fmpy's run too
    assert np.max(fmpy_result["plant.F_spring"]) > 1.0


def test_fmpy_time_labels_are_step_starts(fmpy_result):
    t = fmpy_result["time"]
    assert len(t) == N
    assert t[0] == 0.0 and abs(t[-1] - (STOP - STEP)) < 1e-12


def test_fmpy_equals_ecos_started_from_zero_inputs(package, fmpy_result, tmp_path):
    desc = read_ssp(package, tmp_path / "x")
    zeroed = [f"{c.end_element}::{c.end_connector}" for c in desc.connections]
    ecos = tp.run_ecos_inprocess(package, STEP, N, ["plant::x"], zero_inputs=zeroed)
    x_fmpy = fmpy_result["plant.x"]          # row k: after step k + 1
    assert np.max(np.abs(x_fmpy - ecos[1:, 0])) <= 1e-9
    np.testing.assert_array_equal(x_fmpy, ecos[1:, 0])


def test_fmpy_differs_from_own_jacobi_only_by_its_zero_start(package, fmpy_result):
    own = run_package(package).frame["plant.x"].to_numpy()
    diff = np.abs(fmpy_result["plant.x"] - own[1:])
    assert diff[0] == 0.0     # the plant's first step has u = 0 in both
    assert 1e-6 < diff.max() < 1e-3  # then the controller's zero-input first sample shows


def test_fmpy_called_plainly_runs_the_same_system(package, fmpy_result):
    """A new user's call, with no parameter set: the package's FMUs start at its values
    (export-ssp packs copies exported with them), so fmpy runs the same system, bit for
    bit, with the spring acting."""
    plain = tp.run_fmpy_ssp(package, STEP, STOP, parameters=False)
    for name in ("plant.x", "plant.F_spring", "controller.u"):
        np.testing.assert_array_equal(plain[name], fmpy_result[name])
    assert np.max(plain["plant.F_spring"]) > 1.0
