"""The complete sampled controller: estimator + law + output stage, as one plain object.

:class:`~.config.ControllerConfig` holds every parameter of the FMU (same names, SI
units); :class:`SampledController` runs whole samples and carries the state that
``getFMUstate`` must save. The estimator and the law come from the registry
(:mod:`.laws`, the table's ``algorithm`` and ``estimator`` enumerations). The pythonfmu
slave is a thin wrapper around it.
"""

from __future__ import annotations

import math

from ._variables import INPUTS, OUTPUTS
from .actuation import Actuator
from .config import ConfigError, ControllerConfig
from .laws import ESTIMATORS, LAW_CODES, LAWS
from .sampling import NonFiniteInputError, samples_in_step

__all__ = ["ALGORITHMS", "ASMC", "ESTIMATORS", "INPUT_NAMES", "OUTPUT_NAMES", "PID", "SMC",
           "ConfigError", "ControllerConfig", "SampledController"]

#: The codes of the paper's three laws (the ``algorithm`` parameter).
ASMC, SMC, PID = LAW_CODES["asmc"], LAW_CODES["smc"], LAW_CODES["pid"]
#: Law code -> title ("ASMC", ...).
ALGORITHMS = {code: entry.title for code, entry in LAWS.items()}
#: The inputs, in the order :meth:`SampledController.exchange` takes them (the FMU's).
INPUT_NAMES: tuple[str, ...] = INPUTS
#: The outputs, in the order :meth:`SampledController.exchange` returns them (the FMU's).
OUTPUT_NAMES: tuple[str, ...] = OUTPUTS


class SampledController:
    """Estimator, law and output stage; inputs and outputs are plain attributes.

    Set the inputs (``x_ref``, ``dx_ref``, ``ddx_ref``, ``dddx_ref`` [m, m/s, m/s^2,
    m/s^3], ``x_meas`` [m], ``v_meas`` [m/s], ``a_meas`` [m/s^2], ``p1_meas``,
    ``p2_meas`` [Pa]), call :meth:`do_step(h)`, read the outputs ``u``
    [V], ``e`` [m], ``s`` [m/s^2], ``phi_hat`` (4 floats), ``v_est`` [m/s], ``a_est``
    [m/s^2]. Inputs are held constant over the n samples of one call.

    :meth:`exchange` is the same step with the inputs passed and the outputs returned
    (the FMU's hot path: no attribute round trip). The configuration, estimator and law
    are fixed at construction (build a new controller to reconfigure); :meth:`reset` and
    :meth:`set_state` change their state in place.
    """

    def __init__(self, config: ControllerConfig | None = None) -> None:
        """Validate ``config`` (ConfigError naming the parameter) and build the parts."""
        cfg = (config if config is not None else ControllerConfig()).validate()
        self.config = cfg
        self.actuator = Actuator(cfg.u_max, cfg.dac_bits)
        self.estimator = ESTIMATORS[cfg.estimator].build(cfg)
        self.law = LAWS[cfg.algorithm].build(cfg, self.actuator)
        self.phi_hat = self.law.phi_hat  # the same list, updated in place
        # hoisted for the per-step path: the parts are never replaced (reset and
        # set_state work in place), so these stay bound to the right objects
        self._est_update = self.estimator.update
        self._law_sample = self.law.sample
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
        # the samples: estimator, then law (the registry's uniform sample call)
        est = self.estimator
        law = self.law
        est_update = self._est_update
        law_sample = self._law_sample
        for _ in samples:
            est_update(x_meas, v_meas, a_meas, p1, p2)
            law_sample(x_meas, est.x1, est.x2, est.x3, x_ref, dx_ref, ddx_ref, dddx_ref)
        u = law.u
        if u - u != 0.0:  # NaN from finite inputs (an overflow inside the law)
            raise FloatingPointError(f"internal error: the valve command is not finite "
                                     f"({u!r}): an overflow of finite inputs")
        self.s = s = law.s
        self.u = u
        self.e = e = law.e
        self.v_est = v_est = est.x2
        self.a_est = a_est = est.x3
        phi = self.phi_hat
        return u, e, s, phi[0], phi[1], phi[2], phi[3], v_est, a_est

    def _samples_for(self, step_size: float) -> range:
        """range(n) for a communication step of n samples (StepSizeError otherwise),
        remembered for the next step of the same size."""
        samples = range(samples_in_step(step_size, self.config.Ts))
        self._step_size = step_size
        self._samples = samples
        return samples

    def get_state(self) -> dict:
        """Everything that evolves between samples, JSON-serialisable: the estimator's and
        the law's flat state vectors (their ``STATE_NAMES``) and the outputs (floats
        round-trip exactly through json, so a restored run continues bit for bit)."""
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
