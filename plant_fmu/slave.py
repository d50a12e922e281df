"""pythonfmu slave ``EhssPlant``: a thin FMI 2.0 Co-Simulation wrapper of the plant.

Bundled into the FMU as ``ehss_plant_slave.py`` beside the package ``ehss_plant_core``
(plant_fmu/build.py): the model modules, the generated ``_variables.py`` (the variable table,
plant_fmu/variables.toml), the bundled runtime ``slave_support`` and ``param_check`` of
``fmu_common``, and the C core ``_plant_core.abi3.so``. Interface: the table; numerics:
docs/plant.md.

Every variable is registered in one loop over the table (row order = value reference). The
inputs and outputs live in the exchange table (``slave_support.ExchangeTable``) that the
FMU binary reads and writes directly; the parameters are plain attributes. One step is one
call of the core's ``step``, which reads the inputs from the exchange table and writes all
outputs into it: the C core (``rk4_core`` 0 or 2) or :class:`ReferencePlant`, the plain
``physics.py`` and ``sensors.py`` behind the same interface (``rk4_core`` 1; the same
numbers bit for bit).

Errors are never raised (pythonfmu would turn them into fmi2Fatal and destroy the
instance): ``do_step`` returns False and the status shim compiled into the FMU binary
(fmu_common/c/pythonfmu_shim.c) reports fmi2Error, as it does after
fmi2ExitInitializationMode when ``plant_error`` != 0.
"""

from __future__ import annotations

from typing import Any

from ehss_plant_core import core
from ehss_plant_core._variables import ENUMERATIONS, OUTPUTS, PARAMETERS, VARIABLES
from ehss_plant_core.parameters import ParameterError, PlantParameters
from ehss_plant_core.physics import HydraulicPlant, StateRangeError
from ehss_plant_core.sensors import SensorModel
from ehss_plant_core.slave_support import ExchangeTable, SlaveSupport
from pythonfmu import Fmi2Slave, Real
from pythonfmu.enums import Fmi2Status

#: The slave class (the FMU's entry module, fmu_common/pythonfmu_entry.py, binds it).
__all__ = ["EhssPlant"]

PLANT_ERROR = {name: value for name, value, _, _ in ENUMERATIONS["plant_error"]}
RK4_CORE = core.RK4_CORES
#: Names of the model parameters (the fields of PlantParameters), row order.
PARAMETER_NAMES = tuple(name for name, *_ in PARAMETERS)


class ReferencePlant:
    """``rk4_core`` = 1: :class:`HydraulicPlant` and :class:`SensorModel` with the C core's
    interface (``py_core.c``): ``step(t, h)`` reads ``u``, ``F_ext`` from and writes every
    output into the exchange table, returning None or (``plant_error`` code, message)."""

    def __init__(self, params: PlantParameters, t0: float, table: ExchangeTable) -> None:
        self.plant = HydraulicPlant(params)
        self.plant.t = t0
        self.sensors = SensorModel(params.x_res, params.x_noise, params.p_res,
                                   params.p_noise, params.seed)
        self.sensors.sample(self.plant.x, self.plant.p1, self.plant.p2)
        self._values = table.array
        self._u, self._F_ext = table.slot["u"], table.slot["F_ext"]
        self._outputs = [(table.slot[name], self.sensors if name.endswith("_meas")
                          else self.plant, name) for name in OUTPUTS]

    def publish(self) -> None:
        """Write the outputs of the current state into the exchange table."""
        values = self._values
        for slot, owner, name in self._outputs:
            values[slot] = getattr(owner, name)

    def step(self, t: float, h: float) -> tuple[int, str] | None:
        """One step (HydraulicPlant.advance, SensorModel.sample); None or (code, error)."""
        plant = self.plant
        try:
            plant.advance(t, h, self._values[self._u], self._values[self._F_ext])
        except StateRangeError as err:
            return PLANT_ERROR["out_of_range"], str(err)
        except ValueError as err:  # NonFiniteError, or a step size <= 0
            return PLANT_ERROR["non_finite"], str(err)
        self.sensors.sample(plant.x, plant.p1, plant.p2)
        self.publish()
        return None

    def get_state(self) -> list:
        """[[t, x, v, p1, p2, xv, vxv, u, F_ext], sensor state]: the C core's format."""
        plant = self.plant
        return [[plant.t, *plant.state, plant.u, plant.F_ext], self.sensors.get_state()]

    def set_state(self, state: list) -> None:
        """Restore a :meth:`get_state` (or the C core's ``get_state``) result."""
        (t, x, v, p1, p2, xv, vxv, u, F_ext), sensors = state
        self.plant.set_state([x, v, p1, p2, xv, vxv], t)
        self.plant.u, self.plant.F_ext = u, F_ext
        self.sensors.set_state(sensors)


class EhssPlant(SlaveSupport, Fmi2Slave):
    """Valve-controlled single-rod cylinder of Yang et al. (Eqs. 1, 2, 5), RK4 inside."""

    error_variable = "plant_error"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._start_time = 0.0
        self._error_message = ""
        self._exchange = self.register_table(VARIABLES)
        self._use(ReferencePlant(PlantParameters(), 0.0, self._exchange), RK4_CORE["python"])
        self.index_reals(Real)  # the fast fmi2GetReal / fmi2SetReal (slave_support)
        self.attach_exchange(self._exchange)  # when the FMU binary is the status shim

    def _use(self, plant: Any, active: int) -> None:
        """Make ``plant`` (a C core Plant or a ReferencePlant) the one that steps."""
        self._plant = self.use_core(plant, active, RK4_CORE["native"], "rk4_core_active")

    def _build(self, values: dict[str, Any], active: int, t0: float) -> Any:
        """A plant of the core ``active`` for the parameter ``values`` (ParameterError or
        ValueError naming the refused parameter)."""
        if active == RK4_CORE["native"]:
            return core.load().Plant(tuple(float(values[n]) for n in PARAMETER_NAMES), t0)
        return ReferencePlant(PlantParameters(**values).validate(), t0, self._exchange)

    # -- FMI life cycle ------------------------------------------------------------------
    def exit_initialization_mode(self) -> None:
        """Choose the core, check the parameters by the table's rules, start the plant."""
        active = self._choose_core()
        if active is None:
            return
        values = {name: getattr(self, name) for name in PARAMETER_NAMES}
        try:
            values["seed"] = int(values["seed"])
            plant = self._build(values, active, self._start_time)
        except (ParameterError, ValueError, TypeError) as err:
            self.fail(PLANT_ERROR["parameter"], f"EhssPlant: {err}", Fmi2Status.error)
            return
        self._parameters = values
        self._use(plant, active)

    def _choose_core(self) -> int | None:
        """The core ``rk4_core`` asks for (python or native), or None after recording the
        error (an unknown value, or native where the C core cannot load)."""
        return self.choose_core("rk4_core", RK4_CORE, PLANT_ERROR["parameter"], core.load,
                                core.CoreUnavailableError, "physics.py reference")

    def setup_experiment(self, start_time: float, stop_time: float | None,
                         tolerance: float | None) -> None:
        """Remember the start time (the plant's clock starts there, s)."""
        self._start_time = start_time

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Integrate over [current_time, current_time + step_size] with u, F_ext held."""
        if self.plant_error:
            self.log(f"{self._error_message} (no step taken)", Fmi2Status.error)
            return False
        problem = self._step(current_time, step_size)
        if problem is None:
            return True
        code, message = problem
        self.fail(code, f"EhssPlant: {message}", Fmi2Status.error)
        return False

    # -- FMU state -----------------------------------------------------------------------
    def _get_fmu_state(self) -> dict[str, Any]:
        """Complete internal state: variables, active parameters, core and its state."""
        table = self._exchange
        return {
            "variables": {**{name: table.array[table.slot[name]]
                             for name in ("u", "F_ext")},
                          **{name: getattr(self, name) for name in (*PARAMETER_NAMES,
                                                                    "rk4_core")}},
            "active_parameters": getattr(self, "_parameters", None),
            "plant": self._plant.get_state(),
            "rk4_core_active": self.rk4_core_active,
            "error": [self.plant_error, self._error_message],
        }

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`_get_fmu_state` (continues bit for bit)."""
        table = self._exchange
        for name, value in state["variables"].items():
            if name in table.slot:
                table.array[table.slot[name]] = value
            else:
                setattr(self, name, value)
        parameters = state["active_parameters"]
        active = self.restored_core(state["rk4_core_active"], RK4_CORE, core.load,
                                    core.CoreUnavailableError, "physics.py reference")
        if parameters != getattr(self, "_parameters", None) or active != self.rk4_core_active:
            values = parameters if parameters is not None else PlantParameters().as_dict()
            self._use(self._build(values, active, 0.0), active)
            self._parameters = parameters
        self._plant.set_state(state["plant"])
        self.plant_error, self._error_message = state["error"]
        self._plant.publish()
