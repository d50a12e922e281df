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
#: The inputs, in the order :meth:`SampledController.exchange` takes them (the FMU's).
INPUT_NAMES = ("x_ref", "dx_ref", "ddx_ref", "dddx_ref", "x_meas", "v_meas", "a_meas",
               "p1_meas", "p2_meas")
#: The outputs, in the order :meth:`SampledController.exchange` returns them (the FMU's).
OUTPUT_NAMES = ("u", "e", "s", "phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat", "v_est",
                "a_est")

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

    :meth:`exchange` is the same step with the inputs passed and the outputs returned
    (the FMU's hot path: no attribute round trip). The configuration, estimator and law
    are fixed at construction (build a new controller to reconfigure); :meth:`reset` and
    :meth:`set_state` change their state in place.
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
        # hoisted for the per-step path: the parts are never replaced (reset and
        # set_state work in place), so these stay bound to the right objects
        self._est_update = self.estimator.update
        self._law_step = self.law.step
        # samples of the last valid communication step: its size [s] (NaN: none yet,
        # equal to nothing) and range(n), recomputed only when the step size changes
        self._step_size = math.nan
        self._samples = range(0)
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
        self.exchange(step_size, (self.x_ref, self.dx_ref, self.ddx_ref, self.dddx_ref,
                                  self.x_meas, self.v_meas, self.a_meas, self.p1_meas,
                                  self.p2_meas))
        return len(self._samples)  # exchange left the samples of step_size there

    def exchange(self, step_size: float, inputs: tuple[float, ...]) -> tuple[float, ...]:
        """:meth:`do_step` with the inputs given and the outputs returned (the FMU's path).

        ``inputs``: the 9 input values in :data:`INPUT_NAMES` order (units as the
        attributes; the input attributes are neither read nor written). Returns the 9
        output values in :data:`OUTPUT_NAMES` order: u [V], e [m], s [m/s^2], phi1..phi4
        (``phi_hat`` after the step), v_est [m/s], a_est [m/s^2]; the output attributes
        are updated as by :meth:`do_step`. Same errors as :meth:`do_step` (the step size
        is checked first), with nothing run.
        """
        # n is recomputed (and checked) only when the step size changes
        samples = (self._samples if step_size == self._step_size
                   else self._samples_for(step_size))
        x_ref, dx_ref, ddx_ref, dddx_ref, x_meas, v_meas, a_meas, p1, p2 = inputs
        # one sum instead of nine isfinite calls: NaN or inf in any input makes it NaN or
        # inf (total - total != 0); only then (or on an overflow of finite inputs) the
        # inputs are checked one by one
        total = x_ref + dx_ref + ddx_ref + dddx_ref + x_meas + v_meas + a_meas + p1 + p2
        if total - total != 0.0:
            _check_finite(inputs)
        # the samples: as run(n), inlined (one Python call less per step)
        est = self.estimator
        law = self.law
        est_update = self._est_update
        law_step = self._law_step
        if self._is_pid:
            for _ in samples:
                est_update(x_meas, v_meas, a_meas, p1, p2)
                law_step(x_meas, x_ref, dx_ref)
            s = self.s
        else:
            for _ in samples:
                est_update(x_meas, v_meas, a_meas, p1, p2)
                law_step(est.x1, est.x2, est.x3, x_ref, dx_ref, ddx_ref, dddx_ref)
            self.s = s = law.s
        self.u = u = law.u
        self.e = e = law.e
        self.v_est = v_est = est.x2
        self.a_est = a_est = est.x3
        phi = self.phi_hat
        return u, e, s, phi[0], phi[1], phi[2], phi[3], v_est, a_est

    def run(self, n: int) -> None:
        """Run n >= 1 samples with the current inputs (no step-size or input check)."""
        est = self.estimator
        law = self.law
        est_update = self._est_update
        law_step = self._law_step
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

    def _samples_for(self, step_size: float) -> range:
        """range(n) for a communication step of n samples (StepSizeError otherwise),
        remembered for the next step of the same size."""
        samples = range(samples_in_step(step_size, self.config.Ts))
        self._step_size = step_size
        self._samples = samples
        return samples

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


def _check_finite(inputs: tuple[float, ...]) -> None:
    """Raise :class:`.sampling.NonFiniteInputError` naming the first NaN/inf of ``inputs``
    (INPUT_NAMES order); return if all are finite."""
    for name, value in zip(INPUT_NAMES, inputs, strict=True):
        if not math.isfinite(value):
            raise NonFiniteInputError(f"input {name} is not finite: {value!r}")
