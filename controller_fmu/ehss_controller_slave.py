"""pythonfmu slave ``EhssController``: a thin FMI 2.0 wrapper of
:class:`ehss_controller_core.controller.SampledController` (shared/INTERFACES.md).

Inside the FMU the plain modules of ``controller_fmu`` are bundled as the package
``ehss_controller_core`` (see controller_fmu/build.py), so this script never imports the
installed project.

Errors: pythonfmu 0.7 turns a Python exception into fmi2Fatal and destroys the instance,
so this slave never raises. It logs the cause with status fmi2Error, sets the Integer
local ``controller_error`` and refuses to step until ``fmi2Reset`` (or
``fmi2SetFMUstate`` to a state saved before the error); the status shim compiled into the
FMU's linux64 binary (``plant_fmu/shim``) then reports fmi2Error from
fmi2ExitInitializationMode (``controller_error`` != 0) and from fmi2DoStep (pythonfmu's
fmi2Discard, which ``do_step`` returning False gives).

Shared with ``EhssPlant`` through ``SlaveSupport`` and ``ExchangeTable`` (the bundled
copy ``ehss_controller_core.slave_support`` of ``plant_fmu/shim/slave_support.py``): the
exchange table the FMU binary reads and writes directly (every input and output lives
there; ``do_step`` reads the inputs from it and writes the outputs into it), fast
fmi2GetReal/fmi2SetReal of the parameters, units and ``<UnitDefinitions>``, recording an
error without raising.
"""

from __future__ import annotations

import struct
from typing import Any

from ehss_controller_core.controller import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    ControllerConfig,
    SampledController,
)
from ehss_controller_core.sampling import NonFiniteInputError, StepSizeError
from ehss_controller_core.slave_support import ERROR_INTERNAL, ExchangeTable, SlaveSupport
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Integer, Real

#: ``controller_error`` codes.
ERROR_NONE, ERROR_PARAMETER, ERROR_NON_FINITE_INPUT, ERROR_STEP_SIZE = 0, 1, 2, 3
ERROR_DESCRIPTION = ("0: no error; 1: non-physical parameter; 2: NaN/inf input; "
                     "3: communication step not a whole multiple of Ts; "
                     f"{ERROR_INTERNAL}: internal error (see the log)")

INPUTS = (
    ("x_ref", "m", "desired position x_d"),
    ("dx_ref", "m/s", "first derivative of x_d"),
    ("ddx_ref", "m/s2", "second derivative of x_d"),
    ("dddx_ref", "m/s3", "third derivative of x_d"),
    ("x_meas", "m", "measured position"),
    ("v_meas", "m/s", "measured velocity (read only when estimator = 0)"),
    ("a_meas", "m/s2", "measured acceleration (read only when estimator = 0)"),
    ("p1_meas", "Pa", "measured pressure of chamber 1 (read only when estimator = 2)"),
    ("p2_meas", "Pa", "measured pressure of chamber 2 (read only when estimator = 2)"),
)

OUTPUTS = (
    ("u", "V", "valve command (saturated, D/A-quantised)"),
    ("e", "m", "tracking error x - x_d (the paper's sign)"),
    ("s", "m/s2", "sliding variable s = c1 e1 + c2 e2 + e3, Eq. (13)"),
    ("phi1_hat", "V/m", "estimate of phi1, Eq. (11)"),
    ("phi2_hat", "V.s/m", "estimate of phi2, Eq. (11)"),
    ("phi3_hat", "V.s2/m", "estimate of phi3, Eq. (11)"),
    ("phi4_hat", "V.s3/m", "estimate of beta (the paper's beta-hat), Eq. (11)"),
    ("v_est", "m/s", "velocity the law used"),
    ("a_est", "m/s2", "acceleration the law used"),
)

INTEGER_PARAMETERS = (
    ("algorithm", "control law: 1 = ASMC, 2 = SMC, 3 = PID"),
    ("dac_bits", "D/A resolution in bits (0 = ideal)"),
    ("estimator", "0 = v_meas/a_meas; 1 = Kalman differentiator on x_meas; "
                  "2 = differentiator velocity + acceleration from pressures (Eq. 1)"),
)

REAL_PARAMETERS = (
    ("Ts", "s", "sample time; communication steps must be whole multiples of it"),
    ("u_max", "V", "saturation of u"),
    ("c1", "1/s2", "sliding surface coefficient of e1, Eq. (13)"),
    ("c2", "1/s", "sliding surface coefficient of e2, Eq. (13)"),
    ("k_s", "V.s2/m", "proportional reaching gain, Eqs. (18), (28)"),
    ("eta", "V", "switching gain, Eqs. (18), (28)"),
    ("sigma", "m/s2", "boundary layer thickness, Eq. (28) (0 = sign function)"),
    ("gamma1", "V.s/m3", "adaptation gain of phi1, Eq. (22)"),
    ("gamma2", "V.s3/m3", "adaptation gain of phi2, Eq. (22)"),
    ("gamma3", "V.s5/m3", "adaptation gain of phi3, Eq. (22)"),
    ("gamma4", "V.s7/m3", "adaptation gain of beta, Eq. (22)"),
    ("phi1_0", "V/m", "initial phi1 estimate (also SMC's fixed value)"),
    ("phi2_0", "V.s/m", "initial phi2 estimate (also SMC's fixed value)"),
    ("phi3_0", "V.s2/m", "initial phi3 estimate (also SMC's fixed value)"),
    ("phi4_0", "V.s3/m", "initial beta estimate (also SMC's fixed value)"),
    ("phi1_min", "V/m", "lower projection bound of phi1, Eq. (27)"),
    ("phi2_min", "V.s/m", "lower projection bound of phi2, Eq. (27)"),
    ("phi3_min", "V.s2/m", "lower projection bound of phi3, Eq. (27)"),
    ("phi4_min", "V.s3/m", "lower projection bound of beta, Eq. (27)"),
    ("phi1_max", "V/m", "upper projection bound of phi1, Eq. (27)"),
    ("phi2_max", "V.s/m", "upper projection bound of phi2, Eq. (27)"),
    ("phi3_max", "V.s2/m", "upper projection bound of phi3, Eq. (27)"),
    ("phi4_max", "V.s3/m", "upper projection bound of beta, Eq. (27)"),
    ("Kp", "V/m", "PID proportional gain (on x_ref - x_meas)"),
    ("Ki", "V/(m.s)", "PID integral gain"),
    ("Kd", "V.s/m", "PID derivative gain"),
    ("Tf", "s", "PID derivative filter time constant"),
    ("Kff", "V.s/m", "PID velocity feed-forward gain on dx_ref (0 = off)"),
    ("est_jerk_psd", "m2/s5", "Kalman differentiator: white-jerk spectral density"),
    ("est_x_res", "m", "Kalman differentiator: assumed sensor resolution"),
    ("est_x_noise", "m", "Kalman differentiator: assumed sensor noise std"),
    ("m_nom", "kg", "nominal moving mass for estimator 2, Eq. (1)"),
    ("A1_nom", "m2", "nominal cap-side area for estimator 2, Eq. (1)"),
    ("A2_nom", "m2", "nominal rod-side area for estimator 2, Eq. (1)"),
    ("B_nom", "N.s/m", "nominal viscous damping for estimator 2, Eq. (1)"),
)

if tuple(name for name, _, _ in INPUTS) != INPUT_NAMES or \
        tuple(name for name, _, _ in OUTPUTS) != OUTPUT_NAMES:  # pragma: no cover
    raise RuntimeError("INPUTS / OUTPUTS must be in SampledController.exchange's order")

#: Reads the inputs (INPUTS order, first in the exchange table) / writes the outputs
#: (OUTPUTS order, after the inputs).
_UNPACK_INPUTS = struct.Struct(f"{len(INPUTS)}d").unpack_from
_PACK_OUTPUTS = struct.Struct(f"{len(OUTPUTS)}d").pack_into
_OUTPUTS_OFFSET = len(INPUTS) * 8  # bytes

_CORE_STATE_KEY = "__ehss_controller_state__"
_ERROR_MESSAGE_KEY = "__ehss_controller_error_message__"


class EhssController(SlaveSupport, Fmi2Slave):
    """ASMC / SMC / PID valve controller of Yang et al., sampled at Ts."""

    author = "ehss-cosim"
    description = ("ASMC / SMC / PID position controller of an electro-hydraulic servo "
                   "system (Yang et al.), FMI 2.0 co-simulation, SI units")
    #: unit of every Real variable (model description, slave_support.add_units)
    variable_units = {name: unit for name, unit, _ in INPUTS + OUTPUTS + REAL_PARAMETERS}
    error_variable = "controller_error"

    @property
    def _core(self) -> SampledController:
        """The controller; setting it also binds its :meth:`SampledController.exchange`
        for ``do_step`` (so a rebuilt controller is always the one that steps)."""
        return self._core_controller

    @_core.setter
    def _core(self, core: SampledController) -> None:
        self._core_controller = core
        self._core_exchange = core.exchange

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        defaults = ControllerConfig()
        for name in ControllerConfig.names():
            setattr(self, name, getattr(defaults, name))
        self._exchange = ExchangeTable([name for name, _, _ in INPUTS + OUTPUTS])
        self._values = self._exchange.array
        self._core = SampledController(defaults)
        self._copy_outputs()
        self.controller_error = ERROR_NONE
        self._error_message = ""
        fixed = Fmi2Variability.fixed
        for name, desc in INTEGER_PARAMETERS:
            self.register_variable(Integer(name, causality=Fmi2Causality.parameter,
                                           variability=fixed, description=desc))
        for name, _, desc in REAL_PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=fixed, description=desc,
                                        **self.attribute_access(name)))
        table = self._exchange
        for name, _, desc in INPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        description=desc, **table.accessors(name)))
        for name, _, desc in OUTPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        initial=Fmi2Initial.exact, description=desc,
                                        **table.accessors(name)))
        self.register_variable(Integer(
            "controller_error", causality=Fmi2Causality.local,
            variability=Fmi2Variability.discrete, initial=Fmi2Initial.exact,
            start=ERROR_NONE, description=ERROR_DESCRIPTION))
        self.index_reals(Real)  # the fast fmi2GetReal / fmi2SetReal (slave_support)
        self.attach_exchange(table)  # when the FMU binary is the status shim

    def _config(self) -> ControllerConfig:
        """The controller configuration the parameter variables hold."""
        return ControllerConfig(**{name: getattr(self, name)
                                   for name in ControllerConfig.names()})

    def _copy_outputs(self) -> None:
        """Write the controller's outputs into the exchange table (OUTPUTS order)."""
        core = self._core
        phi = core.phi_hat
        _PACK_OUTPUTS(self._values, _OUTPUTS_OFFSET, core.u, core.e, core.s, phi[0], phi[1],
                      phi[2], phi[3], core.v_est, core.a_est)

    def exit_initialization_mode(self) -> None:
        """Build the controller from the parameters; a bad value (the message names the
        parameter) sets ``controller_error`` = 1, so the call returns fmi2Error."""
        try:
            core = SampledController(self._config())
        except Exception as exc:  # noqa: BLE001 - raising here would be fmi2Fatal
            self.fail(ERROR_PARAMETER, f"EhssController: non-physical parameter: {exc}",
                      Fmi2Status.error)
            return
        self._core = core
        self._copy_outputs()

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Sample the inputs at current_time and run step_size / Ts samples.

        Returns False (fmi2Error through the status shim) with nothing computed for a
        step that is not a whole multiple of Ts, a NaN/inf input, or after an earlier
        error.
        """
        if self.controller_error:
            self.log(f"{self._error_message} (no step taken until fmi2Reset)",
                     Fmi2Status.error)
            return False
        values = self._values
        try:
            u, e, s, phi1, phi2, phi3, phi4, v_est, a_est = self._core_exchange(
                step_size, _UNPACK_INPUTS(values))
        except StepSizeError as exc:
            self.fail(ERROR_STEP_SIZE, f"EhssController: {exc} (at t = {current_time!r} s)",
                      Fmi2Status.error)
            return False
        except NonFiniteInputError as exc:
            self.fail(ERROR_NON_FINITE_INPUT,
                      f"EhssController: {exc} (at t = {current_time!r} s)", Fmi2Status.error)
            return False
        # the outputs, as _copy_outputs (inlined, from locals: no call, no star-unpacking)
        _PACK_OUTPUTS(values, _OUTPUTS_OFFSET, u, e, s, phi1, phi2, phi3, phi4, v_est, a_est)
        return True

    def _get_fmu_state(self) -> dict[str, Any]:
        """Registered variables plus the controller's internal state (JSON-able)."""
        state = super()._get_fmu_state()
        state[_CORE_STATE_KEY] = self._core.get_state()
        state[_ERROR_MESSAGE_KEY] = self._error_message
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        """Restore variables, rebuild the controller if parameters differ, restore it.

        A state saved after a parameter error restores only the variables and the error
        (its parameters cannot build a controller).
        """
        variables = {k: v for k, v in state.items()
                     if k not in (_CORE_STATE_KEY, _ERROR_MESSAGE_KEY)}
        super()._set_fmu_state(variables)
        self._error_message = state.get(_ERROR_MESSAGE_KEY, "")
        if self.controller_error == ERROR_PARAMETER:
            return
        config = self._config()
        if config != self._core.config:
            self._core = SampledController(config)
        self._core.set_state(state[_CORE_STATE_KEY])
        self._copy_outputs()
