"""pythonfmu slave ``EhssPlant``: a thin FMI 2.0 Co-Simulation wrapper of the plant.

The physics lives in the bundled plain package ``ehss_plant_core`` (a build-time copy of
``plant_fmu/parameters.py``, ``physics.py``, ``sensors.py``); this script only maps FMI
variables onto it. Interface: ``shared/INTERFACES.md``; numerics: ``docs/plant.md``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any
from xml.etree.ElementTree import Element

from ehss_plant_core.parameters import (
    PARAMETER_INFO,
    ParameterError,
    PlantParameters,
)
from ehss_plant_core.physics import HydraulicPlant
from ehss_plant_core.sensors import SensorModel
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

#: SI base-unit exponents of every unit the FMU uses (FMI 2.0 <UnitDefinitions>).
UNIT_EXPONENTS: dict[str, dict[str, int]] = {
    "m": {"m": 1}, "m2": {"m": 2}, "m3": {"m": 3}, "kg": {"kg": 1}, "s": {"s": 1},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "m3/s": {"m": 3, "s": -1},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2}, "N.s/m": {"kg": 1, "s": -1}, "kg/m3": {"kg": 1, "m": -3},
    "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1}, "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "m/V": {"kg": -1, "m": -1, "s": 3, "A": 1}, "rad/s": {"rad": 1, "s": -1},
}

ERROR_NONE, ERROR_PARAMETER, ERROR_NON_FINITE = 0, 1, 2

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


#: Output name -> function of the slave returning that output's getter (see OUTPUTS).
_OUTPUT_GETTERS: dict[str, Callable[[EhssPlant], Callable[[], float]]] = {
    "x": lambda s: lambda: s._plant.x,
    "v": lambda s: lambda: s._plant.v,
    "a": lambda s: lambda: s._plant.a,
    "p1": lambda s: lambda: s._plant.p1,
    "p2": lambda s: lambda: s._plant.p2,
    "pL": lambda s: lambda: s._plant.pL,
    "q1": lambda s: lambda: s._plant.q1,
    "q2": lambda s: lambda: s._plant.q2,
    "xv": lambda s: lambda: s._plant.xv,
    "F_spring": lambda s: lambda: s._plant.F_spring,
    "x_meas": lambda s: lambda: s._sensors.x_meas,
    "p1_meas": lambda s: lambda: s._sensors.p1_meas,
    "p2_meas": lambda s: lambda: s._sensors.p2_meas,
}

class UnitReal(Real):
    """pythonfmu ``Real`` that also writes the ``unit`` attribute of FMI 2.0."""

    def __init__(self, name: str, unit: str = "", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        node = super().to_xml()
        if self.unit and self.unit != "1":
            node.find("Real").set("unit", self.unit)
        return node


class EhssPlant(Fmi2Slave):
    """Valve-controlled single-rod cylinder of Yang et al. (Eqs. 1, 2, 5), RK4 inside."""

    author = "ehss-cosim"
    description = ("Nonlinear electro-hydraulic servo cylinder (Yang et al., Eqs. 1, 2, 5), "
                   "fixed-step RK4 with internal steps <= h_max")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        defaults = PlantParameters()
        self.u = 0.0
        self.F_ext = 0.0
        for name, value in defaults.as_dict().items():
            setattr(self, name, value)
        self._plant = HydraulicPlant(defaults)
        self._sensors = SensorModel(defaults.x_res, defaults.x_noise, defaults.p_res,
                                    defaults.p_noise, defaults.seed)
        self._sensors.sample(self._plant.x, self._plant.p1, self._plant.p2)
        self._initialized = False
        self._start_time = 0.0
        self.plant_error = ERROR_NONE
        self._error_message = ""

        self.register_variable(UnitReal("u", unit="V", causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous, start=0.0,
                                        description="valve command voltage"))
        self.register_variable(UnitReal(
            "F_ext", unit="N", causality=Fmi2Causality.input,
            variability=Fmi2Variability.continuous, start=0.0,
            description="external load force, positive opposes extension (F_L of Eq. 1)"))
        for name, unit, text, owner in OUTPUTS:
            self.register_variable(UnitReal(
                name, unit=unit, causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous, initial=Fmi2Initial.exact,
                description=text, getter=self._output_getter(owner, name)))
        self.register_variable(Integer(
            "plant_error", causality=Fmi2Causality.local, variability=Fmi2Variability.discrete,
            initial=Fmi2Initial.exact, start=ERROR_NONE,
            description="0: no error; 1: non-physical parameter; 2: NaN/inf input or state, "
                        "or a step size <= 0"))
        for name, (unit, text) in PARAMETER_INFO.items():
            if name == "seed":
                self.register_variable(Integer(name, causality=Fmi2Causality.parameter,
                                               variability=Fmi2Variability.fixed,
                                               description=text))
            else:
                self.register_variable(UnitReal(name, unit=unit,
                                                causality=Fmi2Causality.parameter,
                                                variability=Fmi2Variability.fixed,
                                                description=text))
        # value reference -> getter / setter of every Real, for get_real and set_real
        reals = {vr: var for vr, var in self.vars.items() if isinstance(var, Real)}
        self._real_getters = {vr: var.getter for vr, var in reals.items()}
        self._real_setters = {vr: var.setter for vr, var in reals.items()
                              if var.setter is not None}

    def _output_getter(self, owner: str, name: str) -> Any:
        """Getter reading ``name`` from the current plant or sensor object.

        One lambda per output with the attribute name written out (no ``getattr`` call per
        read: fmi2GetReal calls it for every value reference). The plant's derived outputs
        ``a``, ``q1``, ``q2``, ``F_spring`` are evaluated once per step, on the first read
        after the step (:class:`HydraulicPlant` caches them); ``pL`` is p1 - eps p2.
        """
        return _OUTPUT_GETTERS[name](self)

    # -- fmi2GetReal / fmi2SetReal -------------------------------------------------------
    def get_real(self, vrs: list[int]) -> list[float]:
        """fmi2GetReal: ``float(getter())`` of each value reference, as pythonfmu does.

        pythonfmu's loop checks ``isinstance(var, Real)`` for every value (an ABC check, about
        half a microsecond each); here the getters of the Reals are looked up in a dict
        built once. Any other reference goes to pythonfmu (its TypeError).
        """
        getters = self._real_getters
        try:
            return [float(getters[vr]()) for vr in vrs]
        except KeyError:
            return super().get_real(vrs)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        """fmi2SetReal: each Real's setter, as pythonfmu does (without its per-value check)."""
        setters = self._real_setters
        for vr, value in zip(vrs, values, strict=False):  # pythonfmu's zip
            setter = setters.get(vr)
            if setter is None:
                super().set_real([vr], [value])  # pythonfmu's behaviour (TypeError)
            else:
                setter(value)

    # -- model description ---------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        """pythonfmu's description plus FMI 2.0 <UnitDefinitions> after <CoSimulation>."""
        root = super().to_xml(model_options or {})
        units = Element("UnitDefinitions")
        for unit, exponents in UNIT_EXPONENTS.items():
            node = Element("Unit", {"name": unit})
            node.append(Element("BaseUnit", {k: str(v) for k, v in exponents.items()}))
            units.append(node)
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, units)
        return root

    # -- FMI life cycle ------------------------------------------------------------------
    def _fail(self, code: int, message: str) -> None:
        """Record an error: log ``message`` with fmi2Error status and set ``plant_error``.

        pythonfmu turns any Python exception into fmi2Fatal and destroys the instance, so
        errors are never raised: ``do_step`` returns False and the status shim compiled
        into the FMU binary (``plant_fmu/shim``) reports fmi2Error, as it does after
        fmi2ExitInitializationMode when ``plant_error`` != 0.
        """
        self.plant_error = code
        self._error_message = message
        self.log(message, Fmi2Status.error)

    def exit_initialization_mode(self) -> None:
        """Validate the parameters, then build the plant and take the first measurement."""
        values = {name: getattr(self, name) for name in PARAMETER_INFO}
        try:
            values["seed"] = int(values["seed"])
            params = PlantParameters(**values).validate()
        except ParameterError as err:
            self._fail(ERROR_PARAMETER, f"EhssPlant: {err}")
            return
        self._plant = HydraulicPlant(params)
        self._plant.t = self._start_time  # the clock starts at fmi2SetupExperiment's time
        self._sensors = SensorModel(params.x_res, params.x_noise, params.p_res,
                                    params.p_noise, params.seed)
        self._sensors.sample(self._plant.x, self._plant.p1, self._plant.p2)
        self._initialized = True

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
        plant = self._plant
        try:
            plant.advance(current_time, step_size, self.u, self.F_ext)
        except ValueError as err:  # NonFiniteError, or a step size <= 0
            self._fail(ERROR_NON_FINITE, f"EhssPlant: {err}")
            return False
        self._sensors.sample(plant.x, plant.p1, plant.p2)
        return True

    # -- FMU state -----------------------------------------------------------------------
    def _get_fmu_state(self) -> dict[str, Any]:
        """Complete internal state: parameters, inputs, plant state and clock, PRNG."""
        plant = self._plant
        return {
            "variables": {name: getattr(self, name) for name in ("u", "F_ext",
                                                                  *PARAMETER_INFO)},
            "active_parameters": plant.params.as_dict(),
            "plant": [plant.t, *plant.state, plant.u, plant.F_ext],
            "sensors": self._sensors.get_state(),
            "initialized": self._initialized,
            "error": [self.plant_error, self._error_message],
        }

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`_get_fmu_state` (continues bit for bit)."""
        for name, value in state["variables"].items():
            setattr(self, name, value)
        active = state["active_parameters"]
        if active != self._plant.params.as_dict():
            params = PlantParameters(**active)
            self._plant = HydraulicPlant(params)
            self._sensors = SensorModel(params.x_res, params.x_noise, params.p_res,
                                        params.p_noise, params.seed)
        t, x, v, p1, p2, xv, vxv, u_last, F_last = state["plant"]
        self._plant.set_state([x, v, p1, p2, xv, vxv], t)
        self._plant.u, self._plant.F_ext = u_last, F_last
        self._sensors.set_state(state["sensors"])
        self._initialized = bool(state["initialized"])
        self.plant_error, self._error_message = state["error"]

