"""The exported package in the ecos engine (ecospy): in process and through the ``ecos`` CLI.

ecos steps Jacobi, like this project's master with ``algorithm = "jacobi"``: the position
trace must agree within 1e-9 m (it agrees bit for bit). The CLI writes six decimals, so
its CSV must equal the in-process trace rounded to six decimals. Against Gauss-Seidel the
difference is the one-step delay of u (docs/interop.md), large and asserted as such.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.ssp import third_party as tp
from orchestration.apps.ssp.run_ssp import run_package
from support.reference_case import PACKAGE_STEP, PACKAGE_STEPS, PACKAGE_STOP
from support.tools import require_library

pytestmark = pytest.mark.integration
STOP, STEP, N = PACKAGE_STOP, PACKAGE_STEP, PACKAGE_STEPS

@pytest.fixture(scope="module")
def own_jacobi(interop_package: Path) -> np.ndarray:
    result = run_package(interop_package)
    assert result.status == "completed"
    return result.frame["plant.x"].to_numpy()


@pytest.fixture(scope="module")
def ecos_trace(interop_package: Path) -> np.ndarray:
    return tp.run_ecos_inprocess(interop_package, STEP, N, ["plant::x", "controller::u"])


def test_ecos_in_process_agrees_with_own_jacobi(ecos_trace, own_jacobi):
    assert ecos_trace.shape == (N + 1, 2)
    assert np.max(np.abs(ecos_trace[:, 0] - own_jacobi)) <= 1e-9
    np.testing.assert_array_equal(ecos_trace[:, 0], own_jacobi)  # in fact bit for bit
    assert np.ptp(own_jacobi) > 1e-3  # the loop moved (not a trivially flat trace)


def test_ecos_cli_matches_in_process_run(interop_package, ecos_trace, own_jacobi, tmp_path):
    """The C++ CLI runs the pythonfmu FMUs without LD_PRELOAD (run_ecos_cli removes it):
    their binary loads libpython itself."""
    require_library("libtbb.so.12")  # the ecos CLI links it
    cols = tp.run_ecos_cli(interop_package, STEP, STOP, tmp_path)
    x_cli = cols["plant::x"]
    assert len(x_cli) == N + 1
    np.testing.assert_allclose(cols["time"][-1], STOP, rtol=0, atol=1e-12)
    # std::to_string prints %f: the CLI's trace is the in-process trace to six decimals
    assert [f"{v:.6f}" for v in x_cli] == [f"{v:.6f}" for v in ecos_trace[:, 0]]
    assert np.max(np.abs(x_cli - own_jacobi)) <= 5e-7 + 1e-9
    # the plant's C RK4 core loaded inside the C++ host too (rk4_core 0 = auto -> 2)
    assert cols["plant::rk4_core"][-1] == 0 and cols["plant::rk4_core_active"][-1] == 2


def test_gauss_seidel_differs_from_jacobi_by_the_delay(interop_package, own_jacobi):
    gs = run_package(interop_package, {"algorithm": "gauss-seidel"}).frame["plant.x"].to_numpy()
    diff = np.max(np.abs(gs - own_jacobi))
    # a real, bounded difference: one sample of delay in u (0.47 mm over this
    # transient with the paper's ASMC preset when measured, see docs/interop.md)
    assert 1e-5 < diff < 2e-2
