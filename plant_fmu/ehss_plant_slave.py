"""pythonfmu slave ``EhssPlant``: a thin FMI 2.0 Co-Simulation wrapper of the plant.

The physics lives in the bundled plain package ``ehss_plant_core`` (a build-time copy of
``plant_fmu/parameters.py``, ``physics.py``, ``sensors.py``); this script only maps FMI
variables onto it. Interface: ``shared/INTERFACES.md``; numerics: ``docs/plant.md``.

What it shares with ``EhssController`` (the exchange table the FMU binary reads and
writes directly, fast fmi2GetReal/fmi2SetReal of the parameters, units and
``<UnitDefinitions>``, recording an error without raising) is ``SlaveSupport`` and
``ExchangeTable``, the bundled copy ``ehss_plant_core.slave_support`` of
``plant_fmu/shim/slave_support.py``. The inputs ``u``, ``F_ext`` and every output live in
the exchange table; ``do_step`` reads the inputs from it and writes all outputs into it.
Errors are never raised (pythonfmu would turn them into fmi2Fatal and destroy the
instance): ``do_step`` returns False and the status shim compiled into the FMU binary
(``plant_fmu/shim``) reports fmi2Error, as it does after fmi2ExitInitializationMode when
``plant_error`` != 0.
"""

from __future__ import annotations

import struct
from typing import Any

from ehss_plant_core.parameters import (
    PARAMETER_INFO,
    ParameterError,
    PlantParameters,
)
from ehss_plant_core.physics import HydraulicPlant, StepperFactory
from ehss_plant_core.rk4_native import NativeCoreUnavailableError, NativeSteppers, load
from ehss_plant_core.rk4_steppers import make_steppers as python_steppers
from ehss_plant_core.sensors import SensorModel
from ehss_plant_core.slave_support import ERROR_INTERNAL, ExchangeTable, SlaveSupport
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

ERROR_NONE, ERROR_PARAMETER, ERROR_NON_FINITE = 0, 1, 2
#: Values of the parameter ``rk4_core`` (and of ``rk4_core_active``: 1 or 2).
RK4_CORE_AUTO, RK4_CORE_PYTHON, RK4_CORE_NATIVE = 0, 1, 2
RK4_CORE_TEXT = ("RK4 core: 0 = the native (C) core when it loads on this host, else the "
                 "Python core with a warning; 1 = Python; 2 = native (fmi2Error if it cannot "
                 "load). Both give the same results bit for bit (docs/plant.md)")

#: Outputs: name -> (unit, description, attribute of HydraulicPlant or SensorModel).
OUTPUTS: tuple[tuple[str, str, str, str], ...] = (
    ("x", "m", "true piston position", "plant"),
    ("v", "m/s", "true piston velocity", "plant"),
    ("a", "m/s2", "true piston acceleration (Eq. 1)", "plant"),
    ("p1", "Pa", "true pressure of chamber 1 (cap side)", "plant"),
    ("p2", "Pa", "true pressure of chamber 2 (rod side)", "plant"),
    ("pL", "Pa", "load pressure p1 - eps p2 (Eq. 7)", "plant"),
    ("q1", "m3/s", "valve flow into chamber 1 (Eq. 2)", "plant"),
    ("q2", "m3/s", "valve flow out of chamber 2 (Eq. 2)", "plant"),
    ("xv", "m", "spool position", "plant"),
    ("F_spring", "N", "force of the tension-spring disturbance (opposes extension)", "plant"),
    ("x_meas", "m", "measured position (sensor model applied)", "sensors"),
    ("p1_meas", "Pa", "measured chamber 1 pressure (sensor model applied)", "sensors"),
    ("p2_meas", "Pa", "measured chamber 2 pressure (sensor model applied)", "sensors"),
)


#: The inputs, first in the exchange table (then the outputs, in OUTPUTS order).
INPUTS: tuple[str, ...] = ("u", "F_ext")
#: Packs the outputs, in OUTPUTS order, into the exchange table after the inputs.
_PACK_OUTPUTS = struct.Struct(f"{len(OUTPUTS)}d").pack_into
_OUTPUTS_OFFSET = len(INPUTS) * 8  # bytes


class EhssPlant(SlaveSupport, Fmi2Slave):
    """Valve-controlled single-rod cylinder of Yang et al. (Eqs. 1, 2, 5), RK4 inside."""

    author = "ehss-cosim"
    description = ("Nonlinear electro-hydraulic servo cylinder (Yang et al., Eqs. 1, 2, 5), "
                   "fixed-step RK4 with internal steps <= h_max")
    #: unit of every variable (model description, slave_support.add_units)
    variable_units = {"u": "V", "F_ext": "N",
                      **{name: unit for name, unit, _, _ in OUTPUTS},
                      **{name: unit for name, (unit, _) in PARAMETER_INFO.items()}}
    error_variable = "plant_error"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        defaults = PlantParameters()
        self._exchange = ExchangeTable((*INPUTS, *(name for name, *_ in OUTPUTS)))
        self._values = self._exchange.array
        for name, value in defaults.as_dict().items():
            setattr(self, name, value)
        self._plant = HydraulicPlant(defaults)
        self._sensors = SensorModel(defaults.x_res, defaults.x_noise, defaults.p_res,
                                    defaults.p_noise, defaults.seed)
        self._sensors.sample(self._plant.x, self._plant.p1, self._plant.p2)
        self._publish()
        self._initialized = False
        self._start_time = 0.0
        self.rk4_core = RK4_CORE_AUTO
        self.rk4_core_active = RK4_CORE_PYTHON
        self.plant_error = ERROR_NONE
        self._error_message = ""

        # inputs and outputs: in the exchange table; parameters: plain attributes
        table = self._exchange
        self.register_variable(Real("u", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous, start=0.0,
                                    description="valve command voltage",
                                    **table.accessors("u")))
        self.register_variable(Real(
            "F_ext", causality=Fmi2Causality.input,
            variability=Fmi2Variability.continuous, start=0.0,
            description="external load force, positive opposes extension (F_L of Eq. 1)",
            **table.accessors("F_ext")))
        for name, _unit, text, _owner in OUTPUTS:
            self.register_variable(Real(
                name, causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous, initial=Fmi2Initial.exact,
                description=text, **table.accessors(name)))
        self.register_variable(Integer(
            "plant_error", causality=Fmi2Causality.local, variability=Fmi2Variability.discrete,
            initial=Fmi2Initial.exact, start=ERROR_NONE,
            description="0: no error; 1: non-physical parameter; 2: NaN/inf input or state, "
                        f"or a step size <= 0; {ERROR_INTERNAL}: internal error (see the log)"))
        self.register_variable(Integer("rk4_core", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed,
                                       description=RK4_CORE_TEXT))
        self.register_variable(Integer(
            "rk4_core_active", causality=Fmi2Causality.local,
            variability=Fmi2Variability.discrete, initial=Fmi2Initial.exact,
            start=RK4_CORE_PYTHON,
            description="RK4 core in use: 1 = Python, 2 = native (set when initialisation "
                        "ends)"))
        for name, (_unit, text) in PARAMETER_INFO.items():
            if name == "seed":
                self.register_variable(Integer(name, causality=Fmi2Causality.parameter,
                                               variability=Fmi2Variability.fixed,
                                               description=text))
            else:
                self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                            variability=Fmi2Variability.fixed,
                                            description=text, **self.attribute_access(name)))
        self.index_reals(Real)  # the fast fmi2GetReal / fmi2SetReal (slave_support)
        self.attach_exchange(table)  # when the FMU binary is the status shim

    def _publish(self) -> None:
        """Write every output of the current plant and sensors into the exchange table.

        Called after each change of state (construction, exit of initialisation, doStep,
        fmi2SetFMUstate). The derived outputs ``a``, ``q1``, ``q2``, ``F_spring`` cost one
        right-hand-side evaluation (:class:`HydraulicPlant` computes them together)."""
        plant, sensors = self._plant, self._sensors
        a, q1, q2, fs = plant.derived_outputs()
        _PACK_OUTPUTS(self._values, _OUTPUTS_OFFSET, plant.x, plant.v, a, plant.p1,
                      plant.p2, plant.pL, q1, q2, plant.xv, fs,
                      sensors.x_meas, sensors.p1_meas, sensors.p2_meas)

    # -- FMI life cycle ------------------------------------------------------------------
    def exit_initialization_mode(self) -> None:
        """Validate the parameters, then build the plant and take the first measurement."""
        values = {name: getattr(self, name) for name in PARAMETER_INFO}
        try:
            values["seed"] = int(values["seed"])
            params = PlantParameters(**values).validate()
        except ParameterError as err:
            self.fail(ERROR_PARAMETER, f"EhssPlant: {err}", Fmi2Status.error)
            return
        core = self._choose_core()
        if core is None:
            return
        self.rk4_core_active = core
        self._plant = HydraulicPlant(params, _stepper_factory(core))
        self._plant.t = self._start_time  # the clock starts at fmi2SetupExperiment's time
        self._sensors = SensorModel(params.x_res, params.x_noise, params.p_res,
                                    params.p_noise, params.seed)
        self._sensors.sample(self._plant.x, self._plant.p1, self._plant.p2)
        self._publish()
        self._initialized = True

    def _choose_core(self) -> int | None:
        """The RK4 core that ``rk4_core`` asks for (RK4_CORE_PYTHON or RK4_CORE_NATIVE), or
        None after recording the error (an unknown value, or 2 where the native core
        cannot load)."""
        requested = self.rk4_core
        if requested == RK4_CORE_PYTHON:
            return RK4_CORE_PYTHON
        if requested not in (RK4_CORE_AUTO, RK4_CORE_NATIVE):
            self.fail(ERROR_PARAMETER, f"EhssPlant: parameter rk4_core: expected 0 (auto), 1 "
                      f"(Python) or 2 (native), got {requested!r}", Fmi2Status.error)
            return None
        try:
            load()
        except NativeCoreUnavailableError as err:
            if requested == RK4_CORE_NATIVE:
                self.fail(ERROR_PARAMETER, f"EhssPlant: parameter rk4_core = 2 (native), but "
                          f"the native RK4 core is unavailable: {err}", Fmi2Status.error)
                return None
            self.log(f"EhssPlant: the native RK4 core is unavailable ({err}); rk4_core = 0 "
                     "runs the Python core (same results, slower doStep)", Fmi2Status.warning)
            return RK4_CORE_PYTHON
        return RK4_CORE_NATIVE

    def setup_experiment(self, start_time: float, stop_time: float | None,
                         tolerance: float | None) -> None:
        """Remember the start time (the plant's clock starts there, s)."""
        self._start_time = start_time
        self._plant.t = start_time

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Integrate over [current_time, current_time + step_size] with u, F_ext held."""
        if self.plant_error:
            self.log(f"{self._error_message} (no step taken)", Fmi2Status.error)
            return False
        values = self._values
        try:  # outputs: x, v, a, p1, p2, pL, q1, q2, xv, F_spring (OUTPUTS order)
            out = self._plant.advance(current_time, step_size, values[0], values[1])
        except ValueError as err:  # NonFiniteError, or a step size <= 0
            self.fail(ERROR_NON_FINITE, f"EhssPlant: {err}", Fmi2Status.error)
            return False
        # the outputs, as _publish (inlined: no method call or attribute read per output)
        _PACK_OUTPUTS(values, _OUTPUTS_OFFSET, *out, *self._sensors.sample(out[0], out[3],
                                                                           out[4]))
        return True

    # -- FMU state -----------------------------------------------------------------------
    def _get_fmu_state(self) -> dict[str, Any]:
        """Complete internal state: parameters, inputs, plant state and clock, PRNG."""
        plant = self._plant
        return {
            "variables": {**{name: self._values[i] for i, name in enumerate(INPUTS)},
                          **{name: getattr(self, name) for name in PARAMETER_INFO}},
            "active_parameters": plant.params.as_dict(),
            "plant": [plant.t, *plant.state, plant.u, plant.F_ext],
            "sensors": self._sensors.get_state(),
            "initialized": self._initialized,
            "rk4_core": [self.rk4_core, self.rk4_core_active],
            "error": [self.plant_error, self._error_message],
        }

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`_get_fmu_state` (continues bit for bit)."""
        for name, value in state["variables"].items():
            if name in INPUTS:
                self._values[INPUTS.index(name)] = value
            else:
                setattr(self, name, value)
        self.rk4_core, core = state["rk4_core"]
        if core == RK4_CORE_NATIVE:  # a state saved where the C core ran (same numbers)
            try:
                load()
            except NativeCoreUnavailableError as err:
                self.log(f"EhssPlant: the restored state ran the native RK4 core, which is "
                         f"unavailable here ({err}); continuing with the Python core (same "
                         "results, slower doStep)", Fmi2Status.warning)
                core = RK4_CORE_PYTHON
        active = state["active_parameters"]
        if active != self._plant.params.as_dict() or core != self.rk4_core_active:
            params = PlantParameters(**active)
            self._plant = HydraulicPlant(params, _stepper_factory(core))
            self.rk4_core_active = core
            self._sensors = SensorModel(params.x_res, params.x_noise, params.p_res,
                                        params.p_noise, params.seed)
        t, x, v, p1, p2, xv, vxv, u_last, F_last = state["plant"]
        self._plant.set_state([x, v, p1, p2, xv, vxv], t)
        self._plant.u, self._plant.F_ext = u_last, F_last
        self._sensors.set_state(state["sensors"])
        self._initialized = bool(state["initialized"])
        self.plant_error, self._error_message = state["error"]
        self._publish()


def _stepper_factory(core: int) -> StepperFactory:
    """``make_steppers`` of the RK4 core ``core`` (RK4_CORE_PYTHON or RK4_CORE_NATIVE; the
    native one only after :func:`load` succeeded)."""
    return NativeSteppers(load()) if core == RK4_CORE_NATIVE else python_steppers
