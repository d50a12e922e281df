"""pythonfmu slave ``EhssController``: a thin FMI 2.0 wrapper of the controller core.

Bundled into the FMU as ``ehss_controller_slave.py`` beside the package
``ehss_controller_core`` (controller_fmu/build.py): the model modules, the generated
``_variables.py`` (the variable table, controller_fmu/variables.toml), ``fmu_common``'s
runtime files and the C core ``_controller_core.abi3.so``; so this script never imports the
installed project. Every variable is registered in one loop over the table
(``SlaveSupport.register_table``): the inputs and outputs in the exchange table the FMU
binary reads and writes directly, the parameters as plain attributes. One step is one call
of the core's ``step``, which reads the inputs from the exchange table and writes all
outputs into it: the C core (``controller_core`` 0 or 2, controller_fmu/c/controller_core.c)
or :class:`ReferenceController`, the plain :class:`SampledController` behind the same
interface (``controller_core`` 1; the same numbers bit for bit).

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

from ehss_controller_core import core
from ehss_controller_core._variables import ENUMERATIONS, INPUTS, OUTPUTS, VARIABLES
from ehss_controller_core.controller import ControllerConfig, SampledController
from ehss_controller_core.sampling import NonFiniteInputError, StepSizeError
from ehss_controller_core.slave_support import ExchangeTable, SlaveSupport
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Real

#: The slave class (the FMU's entry module, fmu_common/pythonfmu_entry.py, binds it).
__all__ = ["EhssController"]

CONTROLLER_ERROR = {name: value for name, value, _, _ in ENUMERATIONS["controller_error"]}
CORE = core.CONTROLLER_CORES

#: Reads the inputs (INPUTS order, first in the exchange table) / writes the outputs
#: (OUTPUTS order, after the inputs).
_UNPACK_INPUTS = struct.Struct(f"{len(INPUTS)}d").unpack_from
_PACK_OUTPUTS = struct.Struct(f"{len(OUTPUTS)}d").pack_into
_OUTPUTS_OFFSET = len(INPUTS) * 8  # bytes

_CORE_STATE_KEY = "__ehss_controller_state__"
_CORE_ACTIVE_KEY = "__ehss_controller_core_active__"
_ERROR_MESSAGE_KEY = "__ehss_controller_error_message__"


class ReferenceController:
    """``controller_core`` = 1: :class:`SampledController` with the C core's interface
    (``py_core.c``): ``step(h)`` reads the inputs from and writes every output into the
    exchange table, returning None or (error code, message)."""

    def __init__(self, config: ControllerConfig, table: ExchangeTable) -> None:
        self.controller = SampledController(config)
        self._exchange = self.controller.exchange
        self._values = table.array

    def publish(self) -> None:
        """Write the outputs of the current state into the exchange table."""
        c = self.controller
        phi = c.phi_hat
        _PACK_OUTPUTS(self._values, _OUTPUTS_OFFSET, c.u, c.e, c.s, phi[0], phi[1], phi[2],
                      phi[3], c.v_est, c.a_est)

    def step(self, step_size: float) -> tuple[int, str] | None:
        """One communication step (SampledController.exchange); None or the error."""
        values = self._values
        try:
            u, e, s, phi1, phi2, phi3, phi4, v_est, a_est = self._exchange(
                step_size, _UNPACK_INPUTS(values))
        except StepSizeError as exc:
            return CONTROLLER_ERROR["step_size"], str(exc)
        except NonFiniteInputError as exc:
            return CONTROLLER_ERROR["non_finite_input"], str(exc)
        except (FloatingPointError, ValueError) as exc:  # an overflow of finite inputs
            return CONTROLLER_ERROR["internal"], str(exc)
        _PACK_OUTPUTS(values, _OUTPUTS_OFFSET, u, e, s, phi1, phi2, phi3, phi4, v_est, a_est)
        return None

    def get_state(self) -> dict:
        """SampledController.get_state (the C core's format too)."""
        return self.controller.get_state()

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` (or the C core's ``get_state``) result."""
        self.controller.set_state(state)


class EhssController(SlaveSupport, Fmi2Slave):
    """ASMC / SMC / PID valve controller of Yang et al., sampled at Ts."""

    error_variable = "controller_error"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._error_message = ""
        self._exchange = self.register_table(VARIABLES)
        self._config_active = ControllerConfig()
        self._use(ReferenceController(self._config_active, self._exchange), CORE["python"])
        self.index_reals(Real)  # the fast fmi2GetReal / fmi2SetReal (slave_support)
        self.attach_exchange(self._exchange)  # when the FMU binary is the status shim

    def _config(self) -> ControllerConfig:
        """The controller configuration the parameter variables hold."""
        return ControllerConfig(**{name: getattr(self, name)
                                   for name in ControllerConfig.names()})

    def _use(self, controller: Any, active: int) -> None:
        """Make ``controller`` (a C core Controller or a ReferenceController) the one that
        steps, and publish its outputs."""
        self._controller = self.use_core(controller, active, CORE["native"],
                                         "controller_core_active")

    def _build(self, config: ControllerConfig, active: int) -> Any:
        """A controller of the core ``active`` (ConfigError or ValueError naming the
        refused parameter, as SampledController and the C core's check word it)."""
        if active == CORE["native"]:
            values = tuple(float(getattr(config, name)) for name in ControllerConfig.names())
            return core.load().Controller(values)
        return ReferenceController(config, self._exchange)

    def _choose_core(self) -> int | None:
        """The core ``controller_core`` asks for (python or native), or None after recording the
        error (an unknown value, or native where the C core cannot load)."""
        return self.choose_core("controller_core", CORE, CONTROLLER_ERROR["parameter"], core.load,
                                core.CoreUnavailableError, "Python reference")

    def _core_for(self, config: ControllerConfig, active: int) -> int:
        """``active``, or python when ``controller_core`` = 0 (auto) and the C core lacks
        the configured law or estimator (a new one registered in the table only)."""
        if active != CORE["native"] or self.controller_core != CORE["auto"]:
            return active
        c = core.load()
        if config.algorithm in c.LAWS and config.estimator in c.ESTIMATORS:
            return active
        self.log(f"EhssController: law {config.algorithm} / estimator {config.estimator} "
                 "is not in the C core; controller_core = 0 runs the Python reference",
                 Fmi2Status.warning)
        return CORE["python"]

    def exit_initialization_mode(self) -> None:
        """Choose the core and build the controller from the parameters; a refused value
        (the message names the parameter) sets ``controller_error`` = 1, so the call
        returns fmi2Error."""
        active = self._choose_core()
        if active is None:
            return
        try:
            config = self._config()
            active = self._core_for(config, active)
            controller = self._build(config, active)
        except Exception as exc:  # noqa: BLE001 - raising here would be fmi2Fatal
            self.fail(CONTROLLER_ERROR["parameter"], f"EhssController: {exc}",
                      Fmi2Status.error)
            return
        self._config_active = config
        self._use(controller, active)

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
        problem = self._step(step_size)
        if problem is None:
            return True
        code, message = problem
        self.fail(code, f"EhssController: {message} (at t = {current_time!r} s)",
                  Fmi2Status.error)
        return False

    def _get_fmu_state(self) -> dict[str, Any]:
        """Registered variables plus the controller's internal state (JSON-able)."""
        state = super()._get_fmu_state()
        state[_CORE_STATE_KEY] = self._controller.get_state()
        state[_CORE_ACTIVE_KEY] = self.controller_core_active
        state[_ERROR_MESSAGE_KEY] = self._error_message
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        """Restore variables, rebuild the controller if parameters or core differ, restore
        it. A state saved after a parameter error restores only the variables and the
        error (its parameters cannot build a controller)."""
        keys = (_CORE_STATE_KEY, _CORE_ACTIVE_KEY, _ERROR_MESSAGE_KEY)
        super()._set_fmu_state({k: v for k, v in state.items() if k not in keys})
        self._error_message = state.get(_ERROR_MESSAGE_KEY, "")
        if self.controller_error == CONTROLLER_ERROR["parameter"]:
            return
        active = self.restored_core(state.get(_CORE_ACTIVE_KEY, CORE["python"]), CORE,
                                    core.load, core.CoreUnavailableError, "Python reference")
        config = self._config()
        if config != self._config_active or active != self.controller_core_active:
            self._use(self._build(config, active), active)
            self._config_active = config
        self._controller.set_state(state[_CORE_STATE_KEY])
        self._controller.publish()
