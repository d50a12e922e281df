"""Sampled PID position controller with filtered derivative, anti-windup and velocity
feed-forward; the paper's "traditional PID" comparison law (Section 4.2).

Acts on the error e_pid = x_ref - x_meas [m] (the opposite sign of the paper's e):

    u_k = Kp e_k + I_k + D_k + Kff dx_ref_k                      (then saturation, D/A)
    D_k = (Tf D_{k-1} + Kd (e_k - e_{k-1})) / (Tf + Ts)          (backward Euler of
                                                                  Kd s / (Tf s + 1))
    I_{k+1} = I_k + Ki Ts e_k, except while the unsaturated u_k is beyond +/- u_max and
              e_k would push it further (conditional integration, the anti-windup).

Units: Kp [V/m], Ki [V/(m s)], Kd [V s/m], Tf [s], Kff [V s/m] (0 = no feed-forward).
On the first sample e_{k-1} = e_k, so there is no derivative kick. Registered as the law
``pid`` (:func:`build_pid`; controller_fmu/laws.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .actuation import Actuator


@dataclass(frozen=True)
class PidGains:
    """Kp [V/m], Ki [V/(m s)], Kd [V s/m], Tf [s] derivative filter, Kff [V s/m]."""

    Kp: float
    Ki: float
    Kd: float
    Tf: float
    Kff: float = 0.0


class PidController:
    """One sample at a time; after :meth:`step`, ``e`` holds x_meas - x_ref [m] (the
    paper's sign, as the FMU output ``e``) and ``u`` the command [V]. ``s`` stays 0 and
    ``phi_hat`` holds what it was given (the law has no sliding variable or estimates).
    The state between samples is :data:`STATE_NAMES` (``started`` as 0.0 or 1.0)."""

    #: The state a sample carries to the next, in :meth:`get_state` order.
    STATE_NAMES = ("integral", "derivative", "e_prev", "started", "e", "u")

    def __init__(self, gains: PidGains, actuator: Actuator, Ts: float,
                 phi_hat: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)) -> None:
        """Ts: sample time [s] (> 0); ``phi_hat``: the estimates it reports. The gains are
        those :meth:`ControllerConfig.validate` accepted (the table's rules: Tf >= 0, so
        that Tf + Ts > 0)."""
        self.s = 0.0
        self.phi_hat = list(phi_hat)
        self.gains = gains
        self.actuator = actuator
        self.Ts = float(Ts)
        self._d_den = gains.Tf + self.Ts
        self.reset()

    def reset(self) -> None:
        """Integrator, derivative filter and outputs to zero; next sample is a first one."""
        self.integral = 0.0
        self.derivative = 0.0
        self.e_prev = 0.0
        self.started = False
        self.e = 0.0
        self.u = 0.0

    def step(self, x_meas: float, x_ref: float, dx_ref: float) -> float:
        """One sample: measured position, reference position [m] and velocity [m/s] -> u [V]."""
        return self.sample(x_meas, 0.0, 0.0, 0.0, x_ref, dx_ref, 0.0, 0.0)

    def sample(self, x_meas: float, x1: float, x2: float, x3: float, x_ref: float,
               dx_ref: float, ddx_ref: float, dddx_ref: float) -> float:
        """:meth:`step` with the registry's arguments (only x_meas, x_ref, dx_ref used)."""
        g = self.gains
        err = x_ref - x_meas
        if not self.started:
            self.e_prev = err
            self.started = True
        d = (g.Tf * self.derivative + g.Kd * (err - self.e_prev)) / self._d_den
        i = self.integral
        u_raw = g.Kp * err + i + d + g.Kff * dx_ref
        u = self.actuator.apply(u_raw)
        # anti-windup: integrate unless saturated and the error drives further out
        if not (self.actuator.saturated and err * u_raw > 0.0):
            self.integral = i + g.Ki * self.Ts * err
        self.derivative = d
        self.e_prev = err
        self.e = -err
        self.u = u
        return u

    def get_state(self) -> list[float]:
        """Everything carried between samples, :data:`STATE_NAMES` order."""
        return [self.integral, self.derivative, self.e_prev, float(self.started), self.e,
                self.u]

    def set_state(self, state: list[float]) -> None:
        """Restore a :meth:`get_state` result exactly."""
        integral, derivative, e_prev, started, e, u = (float(v) for v in state)
        self.integral, self.derivative, self.e_prev = integral, derivative, e_prev
        self.started = started != 0.0
        self.e, self.u = e, u


def build_pid(config: Any, actuator: Actuator) -> PidController:
    """The law ``pid`` of the registry from a ControllerConfig (it reports the initial
    estimates phi*_0 as its ``phi_hat``)."""
    return PidController(PidGains(config.Kp, config.Ki, config.Kd, config.Tf, config.Kff),
                         actuator, config.Ts, config.estimate_settings().initial)
