"""The complete sampled controller: estimator + law + output stage, as one plain object.

:class:`ControllerConfig` holds every parameter of the FMU (same names, SI units);
:class:`SampledController` runs whole samples and carries the state that
``getFMUstate`` must save. The pythonfmu slave is a thin wrapper around it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .actuation import Actuator
from .estimators import FullStateEstimator, KalmanDifferentiator, PressureEstimator
from .nominal import (
    PAPER_HYDRAULICS,
    EstimateSettings,
    default_estimate_settings,
    nominal_model_parameters,
)
from .pid import PidController, PidGains
from .sampling import NonFiniteInputError, samples_in_step
from .sliding_mode import SlidingModeController, SlidingModeGains

ASMC, SMC, PID = 1, 2, 3
ALGORITHMS = {ASMC: "ASMC", SMC: "SMC", PID: "PID"}
ESTIMATORS = {0: "full state", 1: "Kalman differentiator", 2: "differentiator + pressures"}
INPUT_NAMES = ("x_ref", "dx_ref", "ddx_ref", "dddx_ref", "x_meas", "v_meas", "a_meas",
               "p1_meas", "p2_meas")

_NOMINAL = default_estimate_settings(nominal_model_parameters(PAPER_HYDRAULICS))


@dataclass
class ControllerConfig:
    """All controller parameters (names as in the FMU; SI units, see docs/controller.md).

    Defaults: the paper's Section 4.2 plant (nominal estimates from
    :func:`.nominal.nominal_model_parameters`), Ts = 1 ms, 12-bit D/A, and gains chosen
    as documented in docs/controller.md.
    """

    algorithm: int = ASMC
    Ts: float = 1e-3                  # s
    u_max: float = 10.0               # V
    dac_bits: int = 12                # 0 = ideal D/A
    estimator: int = 0
    # sliding mode (Eqs. 13, 18, 28)
    c1: float = 9.7e5                 # 1/s^2
    c2: float = 600.0                 # 1/s
    k_s: float = 1.4e-4               # V s^2/m
    eta: float = 7e-3                 # V  (= k_s sigma: same slope inside the layer)
    sigma: float = 50.0               # m/s^2
    # adaptation (Eq. 22)
    gamma1: float = 0.0
    gamma2: float = 1.0
    gamma3: float = 1e-6
    gamma4: float = 1e-11
    # estimates: initial values and projection bounds (Eq. 27)
    phi1_0: float = _NOMINAL.initial[0]
    phi2_0: float = _NOMINAL.initial[1]
    phi3_0: float = _NOMINAL.initial[2]
    phi4_0: float = _NOMINAL.initial[3]
    phi1_min: float = _NOMINAL.minimum[0]
    phi2_min: float = _NOMINAL.minimum[1]
    phi3_min: float = _NOMINAL.minimum[2]
    phi4_min: float = _NOMINAL.minimum[3]
    phi1_max: float = _NOMINAL.maximum[0]
    phi2_max: float = _NOMINAL.maximum[1]
    phi3_max: float = _NOMINAL.maximum[2]
    phi4_max: float = _NOMINAL.maximum[3]
    # PID
    Kp: float = 10.0                  # V/m
    Ki: float = 100.0                 # V/(m s)
    Kd: float = 0.0                   # V s/m  (velocity feedback does not damp the
                                      #         hydraulic mode; see docs/controller.md)
    Tf: float = 2e-3                  # s
    Kff: float = 0.0                  # V s/m, velocity feed-forward (0 = off)
    # estimators 1 and 2
    est_jerk_psd: float = 1e-2        # m^2/s^5 (bandwidth ~33 rad/s at 10 um)
    est_x_res: float = 1e-5           # m, sensor resolution the filter assumes
    est_x_noise: float = 0.0          # m, sensor noise std the filter assumes
    # nominal Eq. (1) coefficients for estimator 2
    m_nom: float = PAPER_HYDRAULICS.m        # kg
    A1_nom: float = PAPER_HYDRAULICS.A1      # m2
    A2_nom: float = PAPER_HYDRAULICS.A2      # m2
    B_nom: float = PAPER_HYDRAULICS.B        # N s/m

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The parameter names, in declaration order."""
        return tuple(f.name for f in fields(cls))

    def estimate_settings(self) -> EstimateSettings:
        """The phi*_0 / phi*_min / phi*_max parameters as an :class:`EstimateSettings`."""
        return EstimateSettings(
            initial=(self.phi1_0, self.phi2_0, self.phi3_0, self.phi4_0),
            minimum=(self.phi1_min, self.phi2_min, self.phi3_min, self.phi4_min),
            maximum=(self.phi1_max, self.phi2_max, self.phi3_max, self.phi4_max),
        )


class SampledController:
    """Estimator, law and output stage; inputs and outputs are plain attributes.

    Set the inputs (``x_ref``, ``dx_ref``, ``ddx_ref``, ``dddx_ref`` [m, m/s, m/s^2,
    m/s^3], ``x_meas`` [m], ``v_meas`` [m/s], ``a_meas`` [m/s^2], ``p1_meas``,
    ``p2_meas`` [Pa]), call :meth:`run(n)` or :meth:`do_step(h)`, read the outputs ``u``
    [V], ``e`` [m], ``s`` [m/s^2], ``phi_hat`` (4 floats), ``v_est`` [m/s], ``a_est``
    [m/s^2]. Inputs are held constant over the n samples of one call.
    """

    def __init__(self, config: ControllerConfig | None = None) -> None:
        """Validate ``config`` (ValueError naming the parameter) and build the parts."""
        cfg = config if config is not None else ControllerConfig()
        for name in ControllerConfig.names():
            value = getattr(cfg, name)
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")
        if cfg.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {sorted(ALGORITHMS)}, "
                             f"got {cfg.algorithm!r}")
        if cfg.estimator not in ESTIMATORS:
            raise ValueError(f"estimator must be one of {sorted(ESTIMATORS)}, "
                             f"got {cfg.estimator!r}")
        if not cfg.Ts > 0.0:
            raise ValueError(f"Ts must be > 0 s, got {cfg.Ts!r}")
        if cfg.sigma < 0.0:
            raise ValueError(f"sigma must be >= 0 m/s2 (0 = sign function), got {cfg.sigma!r}")
        if cfg.estimator in (1, 2):
            if not cfg.est_jerk_psd > 0.0:
                raise ValueError(f"est_jerk_psd must be > 0 m2/s5, got {cfg.est_jerk_psd!r}")
            if not (cfg.est_x_res > 0.0 or cfg.est_x_noise > 0.0):
                raise ValueError("est_x_res or est_x_noise must be > 0 m for estimator "
                                 f"{cfg.estimator}, got {cfg.est_x_res!r}, {cfg.est_x_noise!r}")
        self.config = cfg
        self.actuator = Actuator(cfg.u_max, cfg.dac_bits)
        if cfg.estimator == 0:
            self.estimator = FullStateEstimator()
        else:
            diff = KalmanDifferentiator(cfg.Ts, cfg.est_jerk_psd, cfg.est_x_res,
                                        cfg.est_x_noise)
            self.estimator = diff if cfg.estimator == 1 else PressureEstimator(
                diff, cfg.m_nom, cfg.A1_nom, cfg.A2_nom, cfg.B_nom)
        if cfg.algorithm == PID:
            self.law = PidController(PidGains(cfg.Kp, cfg.Ki, cfg.Kd, cfg.Tf, cfg.Kff),
                                     self.actuator, cfg.Ts)
            self.phi_hat = list(cfg.estimate_settings().initial)
        else:
            self.law = SlidingModeController(
                SlidingModeGains(cfg.c1, cfg.c2, cfg.k_s, cfg.eta, cfg.sigma),
                cfg.estimate_settings(),
                (cfg.gamma1, cfg.gamma2, cfg.gamma3, cfg.gamma4),
                self.actuator, cfg.Ts, adaptive=cfg.algorithm == ASMC)
            self.phi_hat = self.law.phi_hat  # the same list, updated in place
        self._is_pid = cfg.algorithm == PID
        self.x_ref = self.dx_ref = self.ddx_ref = self.dddx_ref = 0.0
        self.x_meas = self.v_meas = self.a_meas = 0.0
        self.p1_meas = self.p2_meas = 0.0
        self.reset()

    def reset(self) -> None:
        """State as after construction (estimates at phi*_0, filters not started)."""
        self.estimator.reset()
        self.law.reset()
        self.u = 0.0
        self.e = 0.0
        self.s = 0.0
        self.v_est = 0.0
        self.a_est = 0.0

    def do_step(self, step_size: float) -> int:
        """Run the samples of one communication step of ``step_size`` [s]; returns their
        number. Raises :class:`.sampling.StepSizeError` unless step_size = n Ts and
        :class:`.sampling.NonFiniteInputError` for a NaN/inf input; either way nothing runs.
        """
        n = samples_in_step(step_size, self.config.Ts)
        # one sum instead of nine isfinite calls: NaN or inf in any input makes it NaN or
        # inf (total - total != 0); only then (or on an overflow of finite inputs) the
        # inputs are checked one by one
        total = (self.x_ref + self.dx_ref + self.ddx_ref + self.dddx_ref + self.x_meas
                 + self.v_meas + self.a_meas + self.p1_meas + self.p2_meas)
        if total - total != 0.0:
            bad = next((k for k in INPUT_NAMES if not math.isfinite(getattr(self, k))), None)
            if bad is not None:
                raise NonFiniteInputError(f"input {bad} is not finite: {getattr(self, bad)!r}")
        self.run(n)
        return n

    def run(self, n: int) -> None:
        """Run n >= 1 samples with the current inputs."""
        est = self.estimator
        law = self.law
        est_update = est.update
        law_step = law.step
        x_ref, dx_ref, ddx_ref, dddx_ref = self.x_ref, self.dx_ref, self.ddx_ref, self.dddx_ref
        x_meas, v_meas, a_meas = self.x_meas, self.v_meas, self.a_meas
        p1, p2 = self.p1_meas, self.p2_meas
        if self._is_pid:
            for _ in range(n):
                est_update(x_meas, v_meas, a_meas, p1, p2)
                law_step(x_meas, x_ref, dx_ref)
        else:
            for _ in range(n):
                est_update(x_meas, v_meas, a_meas, p1, p2)
                law_step(est.x1, est.x2, est.x3, x_ref, dx_ref, ddx_ref, dddx_ref)
            self.s = law.s
        self.u = law.u
        self.e = law.e
        self.v_est = est.x2
        self.a_est = est.x3

    def get_state(self) -> dict:
        """Everything that evolves between samples, JSON-serialisable (floats round-trip
        exactly through json, so a restored run continues bit for bit)."""
        return {
            "estimator": self.estimator.get_state(),
            "law": self.law.get_state(),
            "outputs": [self.u, self.e, self.s, self.v_est, self.a_est],
        }

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` result (same configuration)."""
        self.estimator.set_state(state["estimator"])
        self.law.set_state(state["law"])
        self.u, self.e, self.s, self.v_est, self.a_est = (float(v) for v in state["outputs"])
