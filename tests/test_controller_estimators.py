"""Estimators: accuracy on the paper's sinusoid with the sensor's resolution; the Kalman
gain against scipy's Riccati solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from controller_fmu.estimators import (
    FullStateEstimator,
    KalmanDifferentiator,
    PressureEstimator,
    measurement_variance,
    steady_state_kalman_gain,
)

TS = 1e-3
AMP, W = 0.025, math.pi / 2          # x_d = 35 mm + 25 mm sin(pi t / 2), Section 4.2
M, A1, A2 = 4.0, 4.9e-4, 2.9e-4


def trajectory(t: float) -> tuple[float, float, float]:
    return (0.035 + AMP * math.sin(W * t), AMP * W * math.cos(W * t),
            -AMP * W * W * math.sin(W * t))


def quantise(y: float, res: float) -> float:
    return res * math.floor(y / res + 0.5)


@pytest.mark.parametrize("psd", [1e-3, 1e2])
def test_kalman_gain_matches_scipy_riccati(psd: float) -> None:
    r = measurement_variance(1e-5, 0.0)
    T = TS
    F = np.array([[1, T, T * T / 2], [0, 1, T], [0, 0, 1]])
    Q = psd * np.array([[T ** 5 / 20, T ** 4 / 8, T ** 3 / 6],
                        [T ** 4 / 8, T ** 3 / 3, T ** 2 / 2],
                        [T ** 3 / 6, T ** 2 / 2, T]])
    H = np.array([[1.0, 0.0, 0.0]])
    P = scipy.linalg.solve_discrete_are(F.T, H.T, Q, np.array([[r]]))  # a-priori covariance
    K_ref = (P @ H.T / (H @ P @ H.T + r)).ravel()
    K = steady_state_kalman_gain(T, psd, r)
    assert K == pytest.approx(K_ref, rel=1e-6)


def test_kalman_differentiator_on_quantised_sinusoid() -> None:
    res = 1e-5                        # 10 um sensor resolution
    kf = KalmanDifferentiator(TS, jerk_psd=1e-3, x_res=res)
    ex = ev = ea = 0.0
    for k in range(4000):
        t = k * TS
        x, v, a = trajectory(t)
        kf.update(quantise(x, res))
        if t >= 1.0:                  # after the start-up transient (started at v = 0)
            ex = max(ex, abs(kf.x1 - x))
            ev = max(ev, abs(kf.x2 - v))
            ea = max(ea, abs(kf.x3 - a))
    assert ex < res                   # position within one resolution step
    assert ev < 0.02 * AMP * W        # velocity within 2 % of its amplitude
    assert ea < 0.25 * AMP * W * W    # acceleration within 25 % of its amplitude


def test_pressure_estimator_acceleration_is_within_the_pressure_resolution() -> None:
    p_res = 100.0
    est = PressureEstimator(KalmanDifferentiator(TS, 1e-3, 1e-5), m=M, A1=A1, A2=A2)
    # the bound of a = (A1 p1 - A2 p2) / m when each pressure is off by <= p_res / 2
    bound = (A1 + A2) * p_res / 2 / M
    worst = 0.0
    for k in range(2000):
        x, v, a = trajectory(k * TS)
        p2 = 1.0e6 + 2e5 * math.sin(3.0 * k * TS)
        p1 = (M * a + A2 * p2) / A1          # Eq. (1) with B = k = F_L = 0
        est.update(quantise(x, 1e-5), 0.0, 0.0, quantise(p1, p_res), quantise(p2, p_res))
        worst = max(worst, abs(est.x3 - a))
    assert 0.0 < worst <= bound * (1 + 1e-9)
    assert est.x2 == est.differentiator.x2


def test_full_state_estimator_passes_the_inputs() -> None:
    est = FullStateEstimator()
    est.update(0.01, 0.02, 0.03, 1.0, 2.0)
    assert (est.x1, est.x2, est.x3) == (0.01, 0.02, 0.03)


def test_kalman_state_round_trip_is_exact() -> None:
    a = KalmanDifferentiator(TS, 1e2, 1e-5)
    for k in range(50):
        a.update(quantise(trajectory(k * TS)[0], 1e-5))
    b = KalmanDifferentiator(TS, 1e2, 1e-5)
    b.set_state(a.get_state())
    for k in range(50, 80):
        z = quantise(trajectory(k * TS)[0], 1e-5)
        a.update(z)
        b.update(z)
    assert (a.x1, a.x2, a.x3) == (b.x1, b.x2, b.x3)


def test_kalman_needs_positive_measurement_variance() -> None:
    with pytest.raises(ValueError):
        KalmanDifferentiator(TS, 1e2, 0.0, 0.0)
