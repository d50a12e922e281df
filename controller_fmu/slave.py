"""pythonfmu slave ``EhssController``: a thin FMI 2.0 wrapper of
:class:`ehss_controller_core.controller.SampledController` (docs/interfaces.md).

Bundled into the FMU as ``ehss_controller_slave.py`` beside the package
``ehss_controller_core`` (controller_fmu/build.py): the model modules, the generated
``_variables.py`` (the variable table, controller_fmu/variables.toml) and ``fmu_common``'s
runtime ``slave_support`` and ``param_check``; so this script never imports the installed
project. Every variable is registered in one loop over the table
(``SlaveSupport.register_table``): the inputs and outputs in the exchange table the FMU
binary reads and writes directly, the parameters as plain attributes.

Errors: pythonfmu 0.7 turns a Python exception into fmi2Fatal and destroys the instance,
so this slave never raises. It logs the cause with status fmi2Error, sets the Integer
local ``controller_error`` and refuses to step until ``fmi2Reset`` (or
``fmi2SetFMUstate`` to a state saved before the error); the status shim compiled into the
FMU's linux64 binary (fmu_common/c/pythonfmu_shim.c) then reports fmi2Error from
fmi2ExitInitializationMode (``controller_error`` != 0) and from fmi2DoStep (pythonfmu's
fmi2Discard, which ``do_step`` returning False gives).
"""

from __future__ import annotations

import struct
from typing import Any

from ehss_controller_core._variables import ENUMERATIONS, INPUTS, OUTPUTS, VARIABLES
from ehss_controller_core.controller import ControllerConfig, SampledController
from ehss_controller_core.sampling import NonFiniteInputError, StepSizeError
from ehss_controller_core.slave_support import SlaveSupport
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Real

CONTROLLER_ERROR = {name: value for name, value, _, _ in ENUMERATIONS["controller_error"]}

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
        self._error_message = ""
        self._exchange = self.register_table(VARIABLES)
        self._values = self._exchange.array
        self._core = SampledController(ControllerConfig())
        self._copy_outputs()
        self.index_reals(Real)  # the fast fmi2GetReal / fmi2SetReal (slave_support)
        self.attach_exchange(self._exchange)  # when the FMU binary is the status shim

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
        """Build the controller from the parameters; a refused value (the message names the
        parameter) sets ``controller_error`` = 1, so the call returns fmi2Error."""
        try:
            core = SampledController(self._config())
        except Exception as exc:  # noqa: BLE001 - raising here would be fmi2Fatal
            self.fail(CONTROLLER_ERROR["parameter"], f"EhssController: {exc}",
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
            self.fail(CONTROLLER_ERROR["step_size"],
                      f"EhssController: {exc} (at t = {current_time!r} s)", Fmi2Status.error)
            return False
        except NonFiniteInputError as exc:
            self.fail(CONTROLLER_ERROR["non_finite_input"],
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
        if self.controller_error == CONTROLLER_ERROR["parameter"]:
            return
        config = self._config()
        if config != self._core.config:
            self._core = SampledController(config)
        self._core.set_state(state[_CORE_STATE_KEY])
        self._copy_outputs()
