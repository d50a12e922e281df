"""State estimators giving the laws x1, x2, x3 = position, velocity, acceleration.

Estimator 0 (:class:`FullStateEstimator`): the inputs ``x_meas``, ``v_meas``, ``a_meas``.

Estimator 1 (:class:`KalmanDifferentiator`): a steady-state Kalman filter on a triple
integrator (state x, v, a; white jerk of spectral density ``jerk_psd`` [m^2/s^5]) fed by
the quantised position. Chosen over Levant's robust exact differentiator because, at
1 kHz with a quantised sensor, measurement error rather than model error dominates: the
Kalman filter is the minimum-variance linear estimator for exactly that case (uniform
quantisation noise of variance res^2/12 plus white noise), it has one tuning knob with a
clear meaning (its bandwidth ~ (jerk_psd / R)^(1/6)), it is linear and continuous so it
injects no chattering into u (a discrete Levant differentiator's sign terms chatter at
the quantisation level, with an amplitude set by the Lipschitz bound L that the
closed loop's hydraulic resonance forces to be large), and its steady-state form costs
nine multiply-adds per sample with no matrix work on the hot path. The gain is solved once,
at construction, by iterating the discrete Riccati equation.

Estimator 2 (:class:`PressureEstimator`): velocity from the same Kalman filter,
acceleration from the measured pressures through Eq. (1) with nominal m, A1, A2, B
(and k): a = (A1 p1 - A2 p2 - k x - B v) / m. The unknown load F_L is taken as zero, so an
external force biases the acceleration estimate by -F_L / m.

Registered as the estimators ``measured``, ``kalman`` and ``pressures`` (:func:`build_measured`,
:func:`build_kalman`, :func:`build_pressures`; controller_fmu/laws.py). Each keeps its state
between samples as the flat list of floats its ``STATE_NAMES`` name.
"""

from __future__ import annotations

import functools
from typing import Any

from .config import ConfigError

Matrix = list[list[float]]


class FullStateEstimator:
    """Estimator 0: position, velocity and acceleration straight from the inputs."""

    STATE_NAMES = ("x1", "x2", "x3")

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Estimates to zero."""
        self.x1 = 0.0
        self.x2 = 0.0
        self.x3 = 0.0

    def update(self, x_meas: float, v_meas: float, a_meas: float, p1_meas: float,
               p2_meas: float) -> None:
        """Take x [m], v [m/s], a [m/s^2] as given; pressures are ignored."""
        self.x1 = x_meas
        self.x2 = v_meas
        self.x3 = a_meas

    def get_state(self) -> list[float]:
        """The state, :data:`STATE_NAMES` order."""
        return [self.x1, self.x2, self.x3]

    def set_state(self, state: list[float]) -> None:
        """Restore :meth:`get_state` exactly."""
        self.x1, self.x2, self.x3 = (float(v) for v in state)


def _matmul(a: Matrix, b: Matrix) -> Matrix:
    """a b of two 3 x 3 matrices, each element summed left to right (as the C core)."""
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)]
            for i in range(3)]


def _transpose(a: Matrix) -> Matrix:
    return [[a[j][i] for j in range(3)] for i in range(3)]


def measurement_variance(x_res: float, x_noise: float) -> float:
    """R [m^2]: uniform quantisation (res^2 / 12) plus white noise (x_noise^2)."""
    return x_res * x_res / 12.0 + x_noise * x_noise


@functools.lru_cache(maxsize=256)
def steady_state_kalman_gain(Ts: float, jerk_psd: float, r: float,
                             max_iter: int = 200000, rtol: float = 1e-13
                             ) -> tuple[float, float, float]:
    """Steady-state Kalman gain (K_x [-], K_v [1/s], K_a [1/s^2]) of the triple integrator.

    A pure function of its arguments, remembered per argument values (a controller built
    again with the same sample time and noise model, as every run of a tuning builds one,
    iterates the Riccati recursion once).

    Model: x_{k+1} = F x_k + w_k with F the exact discretisation of d^3x/dt^3 = jerk over
    Ts and Q the exact covariance of white jerk of PSD ``jerk_psd`` [m^2/s^5]; measurement
    z = x + v, var(v) = r [m^2]. Iterates the Riccati recursion to a fixed point. The
    powers of T are products (``**`` would call the platform's libm ``pow``), so the gain is
    the same bits on every platform. C twin: ``kalman_gain`` in
    controller_fmu/c/controller_core.c.
    """
    if not (Ts > 0.0 and jerk_psd > 0.0 and r > 0.0):
        raise ValueError(f"need Ts, jerk_psd, r > 0, got {Ts!r}, {jerk_psd!r}, {r!r}")
    T = Ts
    F = [[1.0, T, T * T / 2.0], [0.0, 1.0, T], [0.0, 0.0, 1.0]]
    q = jerk_psd
    t2 = T * T
    t3 = t2 * T
    t4 = t3 * T
    t5 = t4 * T
    Q = [[q * t5 / 20.0, q * t4 / 8.0, q * t3 / 6.0],
         [q * t4 / 8.0, q * t3 / 3.0, q * t2 / 2.0],
         [q * t3 / 6.0, q * t2 / 2.0, q * T]]
    Ft = _transpose(F)
    P = [row[:] for row in Q]
    gain = (0.0, 0.0, 0.0)
    for _ in range(max_iter):
        # predict
        M = _matmul(_matmul(F, P), Ft)
        M = [[M[i][j] + Q[i][j] for j in range(3)] for i in range(3)]
        # update with H = [1, 0, 0]
        sden = M[0][0] + r
        K = (M[0][0] / sden, M[1][0] / sden, M[2][0] / sden)
        P = [[M[i][j] - K[i] * M[0][j] for j in range(3)] for i in range(3)]
        if all(abs(K[i] - gain[i]) <= rtol * abs(K[i]) for i in range(3)):
            return K
        gain = K
    raise RuntimeError("Kalman Riccati iteration did not converge")


class KalmanDifferentiator:
    """Estimator 1: steady-state Kalman filter x, v, a from the measured position.

    The first sample initialises the state to (x_meas, 0, 0): the plant starts at rest.
    Outputs ``x1`` [m], ``x2`` [m/s], ``x3`` [m/s^2] are the a-posteriori estimates at the
    current sample (no extra delay).
    """

    STATE_NAMES = ("started", "x1", "x2", "x3")

    def __init__(self, Ts: float, jerk_psd: float, x_res: float, x_noise: float = 0.0) -> None:
        """Ts [s]; jerk_psd [m^2/s^5]; x_res, x_noise: assumed sensor resolution and noise
        standard deviation [m] (R = x_res^2/12 + x_noise^2, which must be > 0)."""
        self.Ts = float(Ts)
        self.gain = steady_state_kalman_gain(Ts, jerk_psd,
                                             measurement_variance(x_res, x_noise))
        self._half_ts2 = 0.5 * self.Ts * self.Ts  # s^2, the product update forms first
        self.reset()

    def reset(self) -> None:
        """Back to the not-yet-started state."""
        self.started = False
        self.x1 = 0.0
        self.x2 = 0.0
        self.x3 = 0.0

    def update(self, x_meas: float, v_meas: float = 0.0, a_meas: float = 0.0,
               p1_meas: float = 0.0, p2_meas: float = 0.0) -> None:
        """One sample with the measured position x_meas [m]; other inputs ignored."""
        if not self.started:
            self.x1 = x_meas
            self.x2 = 0.0
            self.x3 = 0.0
            self.started = True
            return
        T = self.Ts
        a = self.x3
        v = self.x2 + T * a
        x = self.x1 + T * self.x2 + self._half_ts2 * a  # 0.5 T^2 a
        kx, kv, ka = self.gain
        innov = x_meas - x
        self.x1 = x + kx * innov
        self.x2 = v + kv * innov
        self.x3 = a + ka * innov

    def get_state(self) -> list[float]:
        """The state, :data:`STATE_NAMES` order (``started`` as 0.0 or 1.0)."""
        return [float(self.started), self.x1, self.x2, self.x3]

    def set_state(self, state: list[float]) -> None:
        """Restore :meth:`get_state` exactly."""
        started, self.x1, self.x2, self.x3 = (float(v) for v in state)
        self.started = started != 0.0


class PressureEstimator:
    """Estimator 2: x, v from :class:`KalmanDifferentiator`, a from Eq. (1) and pressures.

    a = (A1 p1 - A2 p2 - k x - B v) / m with F_L = 0 (unknown load).
    """

    STATE_NAMES = ("kalman_started", "kalman_x1", "kalman_x2", "kalman_x3", "x1", "x2", "x3")

    def __init__(self, differentiator: KalmanDifferentiator, m: float, A1: float, A2: float,
                 B: float = 0.0, k: float = 0.0) -> None:
        """m [kg], A1, A2 [m^2], B [N s/m], k [N/m]: nominal values of Eq. (1)."""
        if not m > 0.0:
            raise ValueError(f"m must be > 0 kg, got {m!r}")
        self.differentiator = differentiator
        self.m = float(m)
        self.A1 = float(A1)
        self.A2 = float(A2)
        self.B = float(B)
        self.k = float(k)
        self.reset()

    def reset(self) -> None:
        """Back to the not-yet-started state."""
        self.differentiator.reset()
        self.x1 = 0.0
        self.x2 = 0.0
        self.x3 = 0.0

    def update(self, x_meas: float, v_meas: float, a_meas: float, p1_meas: float,
               p2_meas: float) -> None:
        """One sample: x_meas [m], p1_meas, p2_meas [Pa]; v_meas, a_meas ignored."""
        d = self.differentiator
        d.update(x_meas)
        self.x1 = d.x1
        self.x2 = d.x2
        self.x3 = (self.A1 * p1_meas - self.A2 * p2_meas - self.k * d.x1
                   - self.B * d.x2) / self.m

    def get_state(self) -> list[float]:
        """The state, :data:`STATE_NAMES` order: the differentiator's, then x1, x2, x3."""
        return [*self.differentiator.get_state(), self.x1, self.x2, self.x3]

    def set_state(self, state: list[float]) -> None:
        """Restore :meth:`get_state` exactly."""
        self.differentiator.set_state(state[:4])
        self.x1, self.x2, self.x3 = (float(v) for v in state[4:])


def build_measured(config: Any) -> FullStateEstimator:
    """The estimator ``measured`` of the registry."""
    return FullStateEstimator()


def build_kalman(config: Any) -> KalmanDifferentiator:
    """The estimator ``kalman`` of the registry from a ControllerConfig: its measurement
    variance (est_x_res, est_x_noise) must be > 0."""
    if not (config.est_x_res > 0.0 or config.est_x_noise > 0.0):
        raise ConfigError("est_x_res", f"est_x_res or est_x_noise must be > 0 for estimator "
                                       f"{config.estimator}, got {config.est_x_res!r}, "
                                       f"{config.est_x_noise!r}")
    r = measurement_variance(config.est_x_res, config.est_x_noise)
    if not r > 0.0:  # both so small that their squares underflow
        raise ConfigError("est_x_res", f"the measurement variance est_x_res^2/12 + "
                                       f"est_x_noise^2 must be > 0 for estimator "
                                       f"{config.estimator}, got {r!r} m^2")
    where = (f"for Ts = {config.Ts!r} s, est_jerk_psd = {config.est_jerk_psd!r} m^2/s^5 "
             f"and a measurement variance of {r!r} m^2")
    try:
        kalman = KalmanDifferentiator(config.Ts, config.est_jerk_psd, config.est_x_res,
                                      config.est_x_noise)
    except RuntimeError:  # no fixed point of the Riccati recursion in double precision
        raise ConfigError("est_jerk_psd", f"the Kalman gain does not converge {where}") \
            from None
    if not all(k > 0.0 for k in kalman.gain):  # the process noise underflows: Q = 0
        raise ConfigError("est_jerk_psd", f"the Kalman gain vanishes {where}")
    return kalman


def build_pressures(config: Any) -> PressureEstimator:
    """The estimator ``pressures`` of the registry from a ControllerConfig."""
    return PressureEstimator(build_kalman(config), config.m_nom, config.A1_nom,
                             config.A2_nom, config.B_nom)
