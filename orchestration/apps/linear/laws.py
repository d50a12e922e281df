"""The controller's linear equivalents: one sample of estimator and law as a discrete
state-space system, from controller_fmu's own modules.

Inputs (in this order, :data:`MEASUREMENTS` then :data:`REFERENCES`): x_meas [m], v_meas
[m/s], a_meas [m/s^2], p1_meas, p2_meas [Pa], x_ref [m], dx_ref [m/s], ddx_ref [m/s^2],
dddx_ref [m/s^3]; output: u [V]; deviations from the operating point. Each sample is

    z_{k+1} = Az z_k + Bz w_k,    u_k = Cz z_k + Dz w_k

with the output stage's saturation inactive (|u| < u_max) and the D/A ideal (its
quantisation, ``dac_bits``, is a nonlinearity the linear model leaves out).

Estimators (``controller_fmu/estimators.py``), giving (x1, x2, x3):

* ``measured``: (x1, x2, x3) = (x_meas, v_meas, a_meas), no state.
* ``kalman``: the a-posteriori estimate q_k = (I - K H) F q_{k-1} + K x_meas, with F the
  triple integrator over Ts, H = [1, 0, 0] and K the steady-state gain (the filter
  after its first sample).
* ``pressures``: x1, x2 from the same filter, x3 = (A1 p1_meas - A2 p2_meas - B x2) / m
  with the nominal m, A1, A2, B (Eq. 1 with F_L = 0).

Laws:

* ``pid`` (``controller_fmu/pid.py``): the law is linear as long as the integrator
  integrates (anti-windup inactive): with err = x_ref - x_meas, state (I, D, e_prev):
  D_k = (Tf D_{k-1} + Kd (err_k - e_prev)) / (Tf + Ts), u_k = Kp err_k + I_k + D_k +
  Kff dx_ref_k, I_{k+1} = I_k + Ki Ts err_k, e_prev = err_k.
* ``smc``, ``asmc`` (``controller_fmu/sliding_mode.py``) inside the boundary layer
  |s| <= sigma, where the switching term of Eq. (28) is -eta s / sigma: with e1 = x1 -
  x_ref, e2 = x2 - dx_ref, e3 = x3 - ddx_ref, s = c1 e1 + c2 e2 + e3 (Eq. 13), w4 =
  dddx_ref - c1 e2 - c2 e3, u = phi1 x1 + phi2 x2 + phi3 x3 + phi4 w4 - (eta / sigma) s
  (Eq. 23 with Eq. 28): linear in (x1, x2, x3, references) for fixed estimates. SMC holds
  the estimates; ASMC updates them by Eq. (22), phi_i <- phi_i - Ts gamma_i s chi_i
  (chi = x1, x2, x3, w4), a product of two signals: linearised at the point (s0, chi0),
  d phi_i <- d phi_i - Ts gamma_i (chi_i0 ds + s0 d chi_i), and u gains the term
  sum chi_i0 d phi_i (the estimate of the sample, before its update). An estimate on a
  projection bound of Eq. (27) is held (the projection clips its update). Outside the
  layer (|s0| > sigma) the switching term is -eta sgn(s) - k_s s, and its slope k_s
  replaces eta / sigma; with sigma = 0 (a pure sign) there is no linear equivalent.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from controller_fmu.config import ControllerConfig
from controller_fmu.estimators import measurement_variance, steady_state_kalman_gain
from controller_fmu.laws import ESTIMATORS, LAWS
from orchestration.errors import UserInputError

__all__ = ["INPUTS", "MEASUREMENTS", "REFERENCES", "LinearLaw", "linear_law"]

#: The controller's measured inputs, in the columns of Bz and Dz.
MEASUREMENTS: tuple[str, ...] = ("x_meas", "v_meas", "a_meas", "p1_meas", "p2_meas")
#: The reference inputs: x_d and its first three derivatives.
REFERENCES: tuple[str, ...] = ("x_ref", "dx_ref", "ddx_ref", "dddx_ref")
#: All inputs, in order.
INPUTS: tuple[str, ...] = MEASUREMENTS + REFERENCES


@dataclass
class LinearLaw:
    """One controller sample as (Az, Bz, Cz, Dz) over :data:`INPUTS` -> u, with its sample
    time Ts [s], the law and estimator names, the state names and a note on the region
    the law was linearised in (``"inside the boundary layer"``, ...)."""

    Az: np.ndarray
    Bz: np.ndarray
    Cz: np.ndarray
    Dz: np.ndarray
    Ts: float
    law: str
    estimator: str
    states: tuple[str, ...]
    region: str

    def state_space(self, samples: int = 1):
        """A python-control discrete ``StateSpace`` of ``samples`` samples per step, the
        inputs held over them and the output that of the last (the FMU's communication
        step of n Ts, ``controller_fmu/sampling.py``); its dt is ``samples`` Ts."""
        import control

        A, B, C, D = held_samples(self.Az, self.Bz, self.Cz, self.Dz, samples)
        return control.ss(A, B, C, D, samples * self.Ts, states=list(self.states) or None,
                          inputs=list(INPUTS), outputs=["u"], name="controller")


def held_samples(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, n: int
                 ) -> tuple[np.ndarray, ...]:
    """n samples of (A, B, C, D) with the input held: z' = A^n z + (sum_{i<n} A^i) B w,
    u = C (A^(n-1) z + (sum_{i<n-1} A^i) B w) + D w (the output of the last sample)."""
    m = A.shape[0]
    power = np.eye(m)
    total = np.zeros((m, m))
    for _ in range(n - 1):
        total = total + power
        power = power @ A
    # power = A^(n-1), total = sum_{i<n-1} A^i
    return (power @ A, (total + power) @ B, C @ power, C @ total @ B + D)


def _estimator(cfg: ControllerConfig) -> tuple[str, np.ndarray, np.ndarray, np.ndarray,
                                               np.ndarray, tuple[str, ...]]:
    """(name, Ae, Be, Ce, De) of the estimator: state q, inputs MEASUREMENTS, outputs
    (x1, x2, x3) of the same sample (see the module text)."""
    name = ESTIMATORS[cfg.estimator].name
    if name == "measured":
        De = np.zeros((3, 5))
        De[0, 0] = De[1, 1] = De[2, 2] = 1.0
        return name, np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((3, 0)), De, ()
    T = cfg.Ts
    K = np.array(steady_state_kalman_gain(
        T, cfg.est_jerk_psd, measurement_variance(cfg.est_x_res, cfg.est_x_noise)))
    F = np.array([[1.0, T, T * T / 2.0], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    G = (np.eye(3) - np.outer(K, [1.0, 0.0, 0.0])) @ F
    Bq = np.zeros((3, 5))
    Bq[:, 0] = K
    Ce, De = G.copy(), Bq.copy()
    if name == "pressures":
        m, A1, A2, B = cfg.m_nom, cfg.A1_nom, cfg.A2_nom, cfg.B_nom
        Ce[2] = -B / m * G[1]
        De[2] = -B / m * Bq[1]
        De[2, 3], De[2, 4] = A1 / m, -A2 / m
    return name, G, Bq, Ce, De, ("kalman_x1", "kalman_x2", "kalman_x3")


def linear_law(config: Mapping[str, float] | ControllerConfig,
               point: Mapping[str, float] | None = None) -> LinearLaw:
    """The linear equivalent of the controller ``config`` (a ControllerConfig or its
    parameters {name: value}) at ``point``: for ASMC the signals there, {"x1", "x2", "x3",
    "e1", "e2", "e3", "dddx_ref"} [SI] (default: at rest on the reference, s0 = 0) and the
    estimates {"phi1_hat", ...} (default: phi*_0). Raises ``UserInputError`` for a law with
    no linear equivalent (a sliding mode law with sigma = 0)."""
    cfg = config if isinstance(config, ControllerConfig) else \
        ControllerConfig(**dict(config)).validate()
    point = dict(point or {})
    est_name, Ae, Be, Ce, De, est_states = _estimator(cfg)
    law = LAWS[cfg.algorithm].name
    ne = Ae.shape[0]
    E = np.zeros((4, 9))  # references picked from the inputs
    E[:, 5:] = np.eye(4)
    if law == "pid":
        # state (I, D, e_prev); err = x_ref - x_meas
        Ts, Tf = cfg.Ts, cfg.Tf
        err = np.zeros(9)
        err[5], err[0] = 1.0, -1.0
        den = Tf + Ts
        # D_k = (Tf D + Kd (err - e_prev)) / den, as a function of (z, w)
        d_state = np.array([0.0, Tf / den, -cfg.Kd / den])
        d_input = cfg.Kd / den * err
        Cl = np.array([1.0, 0.0, 0.0]) + d_state
        Dl = cfg.Kp * err + d_input
        Dl[6] += cfg.Kff
        Al = np.array([[1.0, 0.0, 0.0], d_state, [0.0, 0.0, 0.0]])
        Bl = np.vstack([cfg.Ki * Ts * err, d_input, err])
        # the law reads x_meas alone: the estimator's state does not reach u
        return LinearLaw(Al, Bl, Cl[None, :], Dl[None, :], cfg.Ts, law, est_name,
                         ("integral", "derivative", "e_prev"), "anti-windup inactive")
    if law not in ("smc", "asmc"):
        raise UserInputError(f"controller law {law!r}: no linear equivalent is derived")
    c1, c2 = cfg.c1, cfg.c2
    # the estimates as functions of (q, w): X = Ce q + Dx w, Dx over all 9 inputs
    Dx = _pad(De)
    # e_i = x_i - ref_{i-1}; s = c1 e1 + c2 e2 + e3; w4 = dddx_ref - c1 e2 - c2 e3
    s_q = c1 * Ce[0] + c2 * Ce[1] + Ce[2]
    s_w = c1 * Dx[0] + c2 * Dx[1] + Dx[2] - (c1 * E[0] + c2 * E[1] + E[2])
    w4_q = -c1 * Ce[1] - c2 * Ce[2]
    w4_w = E[3] - c1 * (Dx[1] - E[1]) - c2 * (Dx[2] - E[2])
    s0 = c1 * point.get("e1", 0.0) + c2 * point.get("e2", 0.0) + point.get("e3", 0.0)
    if cfg.sigma > 0.0 and abs(s0) <= cfg.sigma:
        slope, region = cfg.eta / cfg.sigma, "inside the boundary layer"
    elif cfg.sigma > 0.0:
        slope, region = cfg.k_s, "outside the boundary layer"
    else:
        raise UserInputError(f"controller law {law!r} with sigma = 0: the switching term "
                             f"is a sign function, with no linear equivalent")
    settings = cfg.estimate_settings()
    phi = [point.get(f"phi{i}_hat", settings.initial[i - 1]) for i in range(1, 5)]
    chi_q = [Ce[0], Ce[1], Ce[2], w4_q]
    chi_w = [Dx[0], Dx[1], Dx[2], w4_w]
    Cq = sum(phi[i] * chi_q[i] for i in range(4)) - slope * s_q
    Dw = sum(phi[i] * chi_w[i] for i in range(4)) - slope * s_w
    if law == "smc" or not any(getattr(cfg, f"gamma{i}") for i in range(1, 5)):
        return LinearLaw(Ae, _pad(Be), Cq[None, :], Dw[None, :], cfg.Ts, law, est_name,
                         est_states, region + (", estimates held" if law == "asmc" else ""))
    # ASMC: the estimates as states, linearised Eq. (22) with the projection's holds
    chi0 = [point.get("x1", 0.0), point.get("x2", 0.0), point.get("x3", 0.0),
            point.get("dddx_ref", 0.0) - c1 * point.get("e2", 0.0) - c2 * point.get("e3", 0.0)]
    gammas = [cfg.gamma1, cfg.gamma2, cfg.gamma3, cfg.gamma4]
    held = [not settings.minimum[i] < phi[i] < settings.maximum[i] for i in range(4)]
    # the update uses the estimates of the sample, X = Ce q + Dx w with q the estimator's
    # state before it: d phi' = d phi + Aq q + Bw w
    Aq = np.zeros((4, ne))
    Bw = np.zeros((4, 9))
    for i in range(4):
        if held[i] or gammas[i] == 0.0:
            continue
        g = cfg.Ts * gammas[i]
        Aq[i] = -g * (chi0[i] * s_q + s0 * chi_q[i])
        Bw[i] = -g * (chi0[i] * s_w + s0 * chi_w[i])
    Az = np.block([[Ae, np.zeros((ne, 4))], [Aq, np.eye(4)]])
    Bz = np.vstack([_pad(Be), Bw])
    Cz = np.concatenate([Cq, np.array(chi0)])
    states = (*est_states, "phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat")
    return LinearLaw(Az, Bz, Cz[None, :], Dw[None, :], cfg.Ts, law, est_name, states,
                     region + ", estimates adapting (Eq. 22 linearised)")


def _pad(M: np.ndarray) -> np.ndarray:
    """Measurement columns (5) widened to all inputs (9)."""
    out = np.zeros((M.shape[0], 9))
    out[:, :5] = M
    return out
