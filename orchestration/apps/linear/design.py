"""Rule-based designs of the three laws on the plant's linear model: the documented points
every ``ehss tune`` search starts from.

Each design is given in the coordinates of the study's search spaces
(``orchestration/apps/study/define/spaces.py``), so the same numbers map to the FMU's
gains there. The plant is linearised at rest at the operating position ``x_op`` [m] (the
trajectory's mid-stroke), as :func:`orchestration.apps.linear.linearize` does.

PID, a crossover and phase-margin rule on the sampled loop (:mod:`.loop`, broken at the
plant input):

- integral corner omega_i = omega_c / :data:`PID_CORNER_RATIO` [rad/s] (about 11 deg of
  phase lag at the crossover), no derivative action (tau_d = 0: the hydraulic mode is
  lightly damped, and a derivative lifts the loop gain at its resonance), derivative filter
  tau_f = :data:`PID_FILTER_SAMPLES` Ts [s];
- full velocity feed-forward, kappa_ff = 1 (Kff = 1 / K_x, the valve command the
  linearised speed per volt K_x [m/s/V] needs for dx_ref);
- crossover omega_c = Kp K_x [rad/s]: on a log grid of :data:`GRID_PER_DECADE` points per
  decade from ``omega_min`` up to the Nyquist limit pi / Ts, the largest value below which
  every grid point keeps the closed loop stable with a gain margin of at least
  :data:`PID_GAIN_MARGIN_DB` and a phase margin of at least :data:`PID_PHASE_MARGIN_DEG`.

SMC and ASMC, a pole and bandwidth rule (the sliding surface of Eq. 13,
s = e3 + c2 e2 + c1 e1 with c1 = lambda^2, c2 = 2 zeta lambda):

- a critically damped double pole, zeta = 1, at lambda = omega_lim /
  :data:`SLIDING_BANDWIDTH_RATIO` [rad/s], where omega_lim is the lowest of the hydraulic
  mode omega_h (the textbook figure at x_op, :mod:`.textbook`), the spool's natural
  frequency omega_v (when the valve has dynamics) and the Nyquist limit pi / Ts: the
  equivalent control cancels the model only below these;
- reaching rate r = lambda [1/s] (ds/dt = -r s as fast as the surface itself);
- switching gain as a piston speed eta_v = ``spread`` x the trajectory's peak speed
  [m/s]: the equivalent control's error when the flow gain is off by the robust set's
  spread;
- boundary layer sigma = c1 x ``x_res`` [m/s^2]: one position-sensor code of error fills
  the layer, so the sensor's quantisation alone does not switch the command;
- ASMC: adaptation factor g = 1 (the controller FMU's documented gamma_i, scaled to the
  plant's nominal coefficients by the study).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .laws import linear_law
from .loop import close_loop
from .plant import linearize_plant
from .textbook import textbook_coefficients

__all__ = ["Design", "pid_design", "sliding_design"]

PID_PHASE_MARGIN_DEG = 60.0
PID_GAIN_MARGIN_DB = 6.0
PID_CORNER_RATIO = 5.0
PID_FILTER_SAMPLES = 2.0
GRID_PER_DECADE = 12
SLIDING_BANDWIDTH_RATIO = 3.0


@dataclass(frozen=True)
class Design:
    """A rule-based design: the law, its values in the study's search coordinates, the
    rule in one sentence and the figures it was read from (margins, frequencies)."""

    law: str
    values: dict[str, float]
    rule: str
    figures: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (a tuning record's ``start``)."""
        return {"law": self.law, "values": dict(self.values), "rule": self.rule,
                "figures": dict(self.figures)}


def _model(scenario: Any, x_op: float):
    from . import plant_parameters, point_of

    params = plant_parameters(scenario)
    return params, linearize_plant(params, point_of(scenario, point={"x": x_op}))


def _margins(loop) -> tuple[float, float, bool]:
    """(gain margin [dB], phase margin [deg], closed loop stable) on 800 frequencies."""
    import control

    f = loop.frequencies(800)
    L = control.frd(loop.response(loop.loop_gain, f), 2.0 * math.pi * f)
    gm, pm, *_ = control.stability_margins(L)
    gm_db = 20.0 * math.log10(gm) if gm > 0.0 and math.isfinite(gm) else math.inf
    stable = bool(np.all(np.abs(loop.closed.poles()) < 1.0 - 1e-12))
    return gm_db, float(pm), stable


def pid_design(scenario: Any, vel_per_volt: float, *, x_op: float,
               omega_min: float = 0.3) -> Design:
    """The PID's crossover and phase-margin design (module text) on ``scenario`` (a loaded
    Scenario whose controller is the PID) with the speed per volt K_x = ``vel_per_volt``
    [m/s/V], linearised at ``x_op`` [m]; ``omega_min`` [rad/s]: the grid's start."""
    from controller_fmu.config import ControllerConfig

    _params, model = _model(scenario, x_op)
    base = ControllerConfig(**dict(scenario.controller_parameters)).validate()
    ts = base.Ts
    tau_f = PID_FILTER_SAMPLES * ts
    top = math.pi / ts
    n = int(math.floor(GRID_PER_DECADE * math.log10(top / omega_min))) + 1
    grid = omega_min * 10.0 ** (np.arange(n) / GRID_PER_DECADE)
    chosen, figures = None, {}
    for wc in grid:
        kp = float(wc) / vel_per_volt
        cfg = replace(base, Kp=kp, Ki=kp * wc / PID_CORNER_RATIO, Kd=0.0, Tf=tau_f,
                      Kff=1.0 / vel_per_volt)
        gm, pm, stable = _margins(close_loop(model, linear_law(cfg), scenario.step))
        if not (stable and gm >= PID_GAIN_MARGIN_DB and pm >= PID_PHASE_MARGIN_DEG):
            break
        chosen, figures = float(wc), {"gain_margin_db": gm, "phase_margin_deg": pm}
    if chosen is None:
        chosen, figures = float(grid[0]), {"gain_margin_db": None, "phase_margin_deg": None}
    values = {"omega_c": chosen, "omega_i": chosen / PID_CORNER_RATIO, "tau_d": 0.0,
              "kappa_ff": 1.0, "tau_f": tau_f}
    rule = (f"crossover omega_c the largest of a {GRID_PER_DECADE}-per-decade grid from "
            f"{omega_min:g} rad/s that keeps the sampled linear loop stable with gain margin "
            f">= {PID_GAIN_MARGIN_DB:g} dB and phase margin >= {PID_PHASE_MARGIN_DEG:g} deg "
            f"(at x = {1e3 * x_op:g} mm, at rest); omega_i = omega_c / "
            f"{PID_CORNER_RATIO:g}; no derivative; tau_f = {PID_FILTER_SAMPLES:g} Ts; full "
            "velocity feed-forward (kappa_ff = 1)")
    return Design("pid", values, rule, {**figures, "x_op_m": x_op, "Ts_s": ts})


def sliding_design(scenario: Any, law: str, *, x_op: float, peak_speed: float,
                   spread: float, x_res: float) -> Design:
    """The SMC's or ASMC's pole and bandwidth design (module text) on ``scenario``,
    linearised at ``x_op`` [m]; ``peak_speed`` [m/s] of the trajectory, the robust set's
    relative ``spread`` [-] and the position sensor's resolution ``x_res`` [m]."""
    from controller_fmu.config import ControllerConfig

    params, model = _model(scenario, x_op)
    omega_h = float(textbook_coefficients(params, model)["omega_h"])
    ts = ControllerConfig(**dict(scenario.controller_parameters)).validate().Ts
    limits = {"omega_h": omega_h, "nyquist": math.pi / ts}
    if params.omega_v > 0.0:
        limits["omega_v"] = float(params.omega_v)
    finite = [v for v in limits.values() if math.isfinite(v)]
    lam = min(finite) / SLIDING_BANDWIDTH_RATIO
    values = {"lambda": lam, "zeta": 1.0, "r": lam, "eta_v": spread * peak_speed,
              "sigma": lam * lam * x_res}
    if law == "asmc":
        values["g"] = 1.0
    rule = (f"lambda = min(omega_h, omega_v, pi / Ts) / {SLIDING_BANDWIDTH_RATIO:g} (at x = "
            f"{1e3 * x_op:g} mm, at rest), zeta = 1, r = lambda, eta_v = {spread:g} x the "
            "peak reference speed, sigma = c1 x one position-sensor code"
            + ("; g = 1" if law == "asmc" else ""))
    return Design(law, values, rule, {**{f"{k}_rad_s": v for k, v in limits.items()},
                                      "peak_speed_m_s": peak_speed, "x_res_m": x_res,
                                      "x_op_m": x_op})
