"""Sampled PID position controller with filtered derivative, anti-windup and velocity
feed-forward; the paper's "traditional PID" comparison law (Section 4.2).

Acts on the error e_pid = x_ref - x_meas [m] (the opposite sign of the paper's e):

    u_k = Kp e_k + I_k + D_k + Kff dx_ref_k                      (then saturation, D/A)
    D_k = (Tf D_{k-1} + Kd (e_k - e_{k-1})) / (Tf + Ts)          (backward Euler of
                                                                  Kd s / (Tf s + 1))
    I_{k+1} = I_k + Ki Ts e_k, except while the unsaturated u_k is beyond +/- u_max and
              e_k would push it further (conditional integration, the anti-windup).

Units: Kp [V/m], Ki [V/(m s)], Kd [V s/m], Tf [s], Kff [V s/m] (0 = no feed-forward).
On the first sample e_{k-1} = e_k, so there is no derivative kick.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    paper's sign, as the FMU output ``e``) and ``u`` the command [V]."""

    def __init__(self, gains: PidGains, actuator: Actuator, Ts: float) -> None:
        """Ts: sample time [s] (> 0); Tf >= 0."""
        if gains.Tf < 0.0:
            raise ValueError(f"Tf must be >= 0 s, got {gains.Tf!r}")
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

    def get_state(self) -> dict:
        """Everything carried between samples, JSON-serialisable."""
        return {"integral": self.integral, "derivative": self.derivative,
                "e_prev": self.e_prev, "started": self.started, "e": self.e, "u": self.u}

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` result exactly."""
        self.integral = float(state["integral"])
        self.derivative = float(state["derivative"])
        self.e_prev = float(state["e_prev"])
        self.started = bool(state["started"])
        self.e = float(state["e"])
        self.u = float(state["u"])
