"""Design check of the default gains: the sampled closed loop on the linearised plant of
Eq. (11), discretised exactly (zero-order hold, Ts = 1 ms), has all eigenvalues inside the
unit circle over the plant's spread and the estimates' projection box.

The sliding-mode feedback is probed from the law's own code (inside the boundary layer it
is linear in the state), so the check follows the implementation, not a re-derivation.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from controller_fmu.actuation import Actuator
from controller_fmu.controller import ControllerConfig
from controller_fmu.estimators import measurement_variance, steady_state_kalman_gain
from controller_fmu.nominal import (
    PAPER_HYDRAULICS,
    EstimateSettings,
    ModelParameters,
    nominal_model_parameters,
)
from controller_fmu.sliding_mode import SlidingModeController, SlidingModeGains

CFG = ControllerConfig()
TS = CFG.Ts


def plant_variants(u_ops: tuple[float, ...]) -> list[ModelParameters]:
    """Direction-dependent flow gain, bulk modulus +/- 30 %, spool at rest or open."""
    out = []
    for mode, be, u_op in itertools.product(("extend", "retract"), (0.7, 1.0, 1.3), u_ops):
        p = replace(PAPER_HYDRAULICS, beta_e=be * PAPER_HYDRAULICS.beta_e)
        out.append(nominal_model_parameters(p, mode=mode, u_op=u_op))
    return out


def zoh(mp: ModelParameters) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of Eq. (11) (phi1 = 0, d = 0), state (x, v, a), input u."""
    A = np.array([[0, 1, 0], [0, 0, 1], [-mp.phi1 / mp.beta, -mp.phi2 / mp.beta,
                                          -mp.phi3 / mp.beta]])
    B = np.array([[0.0], [0.0], [1.0 / mp.beta]])
    M = np.zeros((4, 4))
    M[:3, :3] = A * TS
    M[:3, 3:] = B * TS
    E = scipy.linalg.expm(M)
    return E[:3, :3], E[:3, 3:]


_SPREAD: list[tuple[np.ndarray, np.ndarray]] = []


def spread() -> list[tuple[np.ndarray, np.ndarray]]:
    """Discretised plant variants for u_op = 0 and 0.05 V (computed once)."""
    if not _SPREAD:
        _SPREAD.extend(zoh(mp) for mp in plant_variants((0.0, 0.05)))
    return _SPREAD


def sliding_mode_feedback(phi_hat: tuple[float, float, float, float]) -> np.ndarray:
    """K with u = K @ (x, v, a) for a zero reference, probed from SlidingModeController."""
    est = EstimateSettings(phi_hat, phi_hat, phi_hat)
    law = SlidingModeController(SlidingModeGains(CFG.c1, CFG.c2, CFG.k_s, CFG.eta, CFG.sigma),
                                est, (0.0,) * 4, Actuator(1e9), TS, adaptive=False)
    eps = 1e-9                         # |s| << sigma: the linear boundary-layer branch
    K = []
    for i in range(3):
        z = [0.0, 0.0, 0.0]
        z[i] = eps
        K.append(law.step(*z, 0.0, 0.0, 0.0, 0.0) / eps)
    return np.array(K)


def spectral_radius(F: np.ndarray, G: np.ndarray, K: np.ndarray) -> float:
    return float(max(abs(np.linalg.eigvals(F + G @ K[None, :]))))


def test_default_gains_make_a_linear_boundary_layer() -> None:
    assert CFG.eta == pytest.approx(CFG.k_s * CFG.sigma)   # same slope inside and outside


def test_sliding_mode_defaults_are_stable_over_the_plant_spread() -> None:
    K = sliding_mode_feedback((CFG.phi1_0, CFG.phi2_0, CFG.phi3_0, CFG.phi4_0))
    assert max(spectral_radius(F, G, K) for F, G in spread()) < 0.9


def test_sliding_mode_defaults_are_stable_over_the_projection_box() -> None:
    corners = itertools.product((CFG.phi2_min, CFG.phi2_max), (CFG.phi3_min, CFG.phi3_max),
                                (CFG.phi4_min, CFG.phi4_max))
    worst = 0.0
    for phi2, phi3, beta in corners:
        K = sliding_mode_feedback((0.0, phi2, phi3, beta))
        worst = max(worst, max(spectral_radius(F, G, K) for F, G in spread()))
    assert worst < 0.95


def test_bounds_wider_than_the_defaults_are_not_safe() -> None:
    """The upper beta bound matters: twice the nominal beta_hat destabilises the loop."""
    K = sliding_mode_feedback((0.0, CFG.phi2_0, CFG.phi3_0, 2.0 * CFG.phi4_0))
    assert max(spectral_radius(F, G, K) for F, G in spread()) > 1.0


def kalman_in_the_loop(psd: float, x_res: float) -> float:
    """Largest eigenvalue modulus of plant + Kalman differentiator (estimator 1) + the
    default sliding-mode feedback, over the plant spread. State (x_k, xhat_{k-1}):
    xhat_k = Af xhat_{k-1} + K H x_k, u_k = L xhat_k, Af = (I - K H) F."""
    T = TS
    F = np.array([[1, T, T * T / 2], [0, 1, T], [0, 0, 1]])
    H = np.array([[1.0, 0.0, 0.0]])
    K = np.array(steady_state_kalman_gain(T, psd, measurement_variance(x_res, 0.0)))[:, None]
    Af = (np.eye(3) - K @ H) @ F
    L = sliding_mode_feedback((CFG.phi1_0, CFG.phi2_0, CFG.phi3_0, CFG.phi4_0))[None, :]
    worst = 0.0
    for Phi, G in spread():
        M = np.block([[Phi + G @ L @ K @ H, G @ L @ Af], [K @ H, Af]])
        worst = max(worst, float(max(abs(np.linalg.eigvals(M)))))
    return worst


def test_default_kalman_differentiator_keeps_the_loop_stable() -> None:
    assert kalman_in_the_loop(CFG.est_jerk_psd, CFG.est_x_res) < 1.0
    assert kalman_in_the_loop(CFG.est_jerk_psd, 3e-5) < 1.0     # a coarser sensor too


def test_a_fast_kalman_differentiator_would_not() -> None:
    """Why the filter is slow: a bandwidth of a few hundred rad/s destabilises the loop."""
    assert kalman_in_the_loop(1e2, CFG.est_x_res) > 1.0


def pid_closed_loop(mp: ModelParameters, cfg: ControllerConfig = CFG) -> np.ndarray:
    """State (x, v, a, I, D, e_prev) of the PID difference equations (pid.py), x_ref = 0."""
    F, G = zoh(mp)
    a = cfg.Tf / (cfg.Tf + TS)
    b = cfg.Kd / (cfg.Tf + TS)
    ku = np.array([-(cfg.Kp + b), 0, 0, 1.0, a, -b])     # u = Kp e + I + D_new, e = -x
    A = np.zeros((6, 6))
    A[:3, :3] = F
    A[:3, :] += G @ ku[None, :]
    A[3, :] = [-cfg.Ki * TS, 0, 0, 1, 0, 0]
    A[4, :] = [-b, 0, 0, 0, a, -b]
    A[5, :] = [-1, 0, 0, 0, 0, 0]
    return A


def test_pid_defaults_are_stable_on_the_paper_plant_at_every_operating_point() -> None:
    for u_op in (0.0, 0.005, 0.03):
        for mode in ("extend", "retract"):
            A = pid_closed_loop(nominal_model_parameters(mode=mode, u_op=u_op))
            assert max(abs(np.linalg.eigvals(A))) < 1.0


def test_pid_with_the_former_gains_would_oscillate_at_the_null() -> None:
    """Why Kd = 0 and Kp = 10: at u = 0 only leakage damps the hydraulic mode."""
    A = pid_closed_loop(nominal_model_parameters(mode="extend", u_op=0.0),
                        replace(CFG, Kp=20.0, Kd=0.1))
    assert max(abs(np.linalg.eigvals(A))) > 1.0
