"""Sampled ASMC (Eqs. 13, 22, 23, 27, 28) and SMC (Eqs. 13, 17, 18), standard library only.

Units (u in V, x in m): s in m/s^2; c1 in 1/s^2, c2 in 1/s; k_s in V s^2/m; eta in V;
sigma in m/s^2; phi1..phi4 as in :mod:`.nominal`; gamma_i such that gamma_i s x_i has the
unit of phi_i per second: gamma1 V s/m^3, gamma2 V s^3/m^3, gamma3 V s^5/m^3,
gamma4 V s^7/m^3.

The six steps of one sample follow ``docs/interfaces.md`` exactly; each correction of
the paper's text is noted where it is applied. Registered as the laws ``asmc`` and ``smc``
(:func:`build_asmc`, :func:`build_smc`; controller_fmu/laws.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .actuation import Actuator
from .config import ConfigError
from .nominal import EstimateSettings


@dataclass(frozen=True)
class SlidingModeGains:
    """Surface and switching gains: s = c1 e1 + c2 e2 + e3 (Eq. 13); Eq. (28) switching.

    c1 [1/s^2], c2 [1/s], k_s [V s^2/m], eta [V], sigma [m/s^2] (0 = pure sign, Eq. 18).
    """

    c1: float
    c2: float
    k_s: float
    eta: float
    sigma: float


def switching_term(s: float, k_s: float, eta: float, sigma: float) -> float:
    """u_sw [V] of Eq. (28) with the signs of Eq. (18).

    Correction: Eqs. (28)-(29) print +eta sgn(s) + k_s s, and Eq. (29) drops the factor s
    of k_s s; the Lyapunov argument (Eqs. 15, 18, 30) needs -eta sgn(s) - k_s s outside the
    boundary layer and -eta s / sigma inside it. sigma = 0 gives Eq. (18).
    """
    if s > sigma:
        return -eta - k_s * s
    if s < -sigma:
        return eta - k_s * s
    if sigma > 0.0:
        return -eta * s / sigma
    return 0.0  # s == 0 exactly with sigma == 0: sgn(0) = 0


class SlidingModeController:
    """One sample of ASMC (``adaptive=True``) or SMC (estimates held at their initial values).

    After :meth:`sample` (or :meth:`step`) the attributes ``e`` [m], ``s`` [m/s^2], ``u`` [V]
    and ``phi_hat`` (list of 4 floats: phi1, phi2, phi3, beta) hold the sample's results;
    ``phi_hat`` is the estimate *after* the step-6 update, i.e. the one the next sample will
    use. The state between samples is :data:`STATE_NAMES`.
    """

    #: The state a sample carries to the next, in :meth:`get_state` order.
    STATE_NAMES = ("phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat", "e", "s", "u")

    def __init__(
        self,
        gains: SlidingModeGains,
        estimates: EstimateSettings,
        gammas: tuple[float, float, float, float],
        actuator: Actuator,
        Ts: float,
        adaptive: bool = True,
    ) -> None:
        """Ts: sample time [s]; gammas: adaptation gains gamma1..gamma4 of Eq. (22)."""
        for i, (lo, x0, hi) in enumerate(zip(estimates.minimum, estimates.initial,
                                             estimates.maximum, strict=True), start=1):
            if not lo <= x0 <= hi:
                raise ConfigError(f"phi{i}_0", f"initial estimate {x0!r} outside "
                                               f"[phi{i}_min, phi{i}_max] = [{lo!r}, {hi!r}]")
        self.gains = gains
        self.estimates = estimates
        self.gammas = tuple(float(g) for g in gammas)
        self.actuator = actuator
        self.Ts = float(Ts)
        self.adaptive = bool(adaptive)
        self.phi_hat = [0.0, 0.0, 0.0, 0.0]
        # hoisted for the per-sample path (plain floats and tuples, unpacked in step)
        self._c1, self._c2 = float(gains.c1), float(gains.c2)
        self._k_s, self._eta, self._sigma = (float(gains.k_s), float(gains.eta),
                                             float(gains.sigma))
        self._lo = tuple(float(v) for v in estimates.minimum)
        self._hi = tuple(float(v) for v in estimates.maximum)
        self._apply = actuator.apply
        self.reset()

    def reset(self) -> None:
        """Estimates back to their initial values, outputs to zero."""
        self.phi_hat[:] = self.estimates.initial
        self.e = 0.0
        self.s = 0.0
        self.u = 0.0

    def step(self, x1: float, x2: float, x3: float, x_ref: float, dx_ref: float,
             ddx_ref: float, dddx_ref: float) -> float:
        """One sample: x1 [m], x2 [m/s], x3 [m/s^2] from the estimator; reference x_d and
        its first three derivatives. Returns the valve command u [V] (saturated, quantised).
        """
        return self.sample(x1, x1, x2, x3, x_ref, dx_ref, ddx_ref, dddx_ref)

    def sample(self, x_meas: float, x1: float, x2: float, x3: float, x_ref: float,
               dx_ref: float, ddx_ref: float, dddx_ref: float) -> float:
        """:meth:`step` with the registry's arguments (``x_meas`` [m] is not used)."""
        c1 = self._c1
        c2 = self._c2
        phi = self.phi_hat
        # 1. errors and sliding variable, Eq. (13); e = x - x_d (the paper's sign).
        e1 = x1 - x_ref
        e2 = x2 - dx_ref
        e3 = x3 - ddx_ref
        s = c1 * e1 + c2 * e2 + e3
        # 2. Correction: Eqs. (14), (18), (22), (23) write ddx_d where ds/dt needs the
        #    third derivative dddx_d of the reference.
        w4 = dddx_ref - c1 * e2 - c2 * e3
        # 3. equivalent control, Eq. (23)
        u_eq = phi[0] * x1 + phi[1] * x2 + phi[2] * x3 + phi[3] * w4
        # 4. switching term, Eq. (28) with the signs of Eq. (18)
        u_sw = switching_term(s, self._k_s, self._eta, self._sigma)
        # 5. saturation and D/A
        u = self._apply(u_eq + u_sw)
        # 6. adaptation, Eq. (22), explicit Euler over Ts, then the projection of Eq. (27)
        #    in its discrete form (clip to the bounds). Correction: Eq. (27) writes
        #    chi_4 = -s (x_d'' - c1 e1 - c2 e2); Eq. (22) (and the Lyapunov proof) needs
        #    chi_4 = -s w4 with w4 built from e2, e3 and dddx_d.
        if self.adaptive:
            ts_s = self.Ts * s
            g1, g2, g3, g4 = self.gammas
            lo1, lo2, lo3, lo4 = self._lo
            hi1, hi2, hi3, hi4 = self._hi
            p = phi[0] - ts_s * g1 * x1
            phi[0] = lo1 if p < lo1 else (hi1 if p > hi1 else p)
            p = phi[1] - ts_s * g2 * x2
            phi[1] = lo2 if p < lo2 else (hi2 if p > hi2 else p)
            p = phi[2] - ts_s * g3 * x3
            phi[2] = lo3 if p < lo3 else (hi3 if p > hi3 else p)
            p = phi[3] - ts_s * g4 * w4
            phi[3] = lo4 if p < lo4 else (hi4 if p > hi4 else p)
        self.e = e1
        self.s = s
        self.u = u
        return u

    def get_state(self) -> list[float]:
        """Everything a sample carries to the next, :data:`STATE_NAMES` order."""
        return [*self.phi_hat, self.e, self.s, self.u]

    def set_state(self, state: list[float]) -> None:
        """Restore a :meth:`get_state` result exactly."""
        *phi, e, s, u = (float(v) for v in state)
        self.phi_hat[:] = phi
        self.e, self.s, self.u = e, s, u


def _build(config: Any, actuator: Actuator, adaptive: bool) -> SlidingModeController:
    return SlidingModeController(
        SlidingModeGains(config.c1, config.c2, config.k_s, config.eta, config.sigma),
        config.estimate_settings(), (config.gamma1, config.gamma2, config.gamma3,
                                     config.gamma4), actuator, config.Ts, adaptive=adaptive)


def build_asmc(config: Any, actuator: Actuator) -> SlidingModeController:
    """The law ``asmc`` of the registry from a ControllerConfig."""
    return _build(config, actuator, adaptive=True)


def build_smc(config: Any, actuator: Actuator) -> SlidingModeController:
    """The law ``smc`` of the registry from a ControllerConfig (no adaptation)."""
    return _build(config, actuator, adaptive=False)
