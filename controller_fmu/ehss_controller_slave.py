"""pythonfmu slave ``EhssController``: a thin FMI 2.0 wrapper of
:class:`ehss_controller_core.controller.SampledController` (shared/INTERFACES.md).

Inside the FMU the plain modules of ``controller_fmu`` are bundled as the package
``ehss_controller_core`` (see controller_fmu/build.py), so this script never imports the
installed project.
"""

from __future__ import annotations

from ehss_controller_core.controller import ControllerConfig, SampledController
from ehss_controller_core.sampling import NonFiniteInputError, StepSizeError
from ehss_controller_core.unit_definitions import unit_definitions_element
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Integer, Real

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

_UNIT_OF = {name: unit for name, unit, _ in INPUTS + OUTPUTS + REAL_PARAMETERS}
_CORE_STATE_KEY = "__ehss_controller_state__"


class EhssController(Fmi2Slave):
    """ASMC / SMC / PID valve controller of Yang et al., sampled at Ts."""

    author = "ehss-cosim"
    description = ("ASMC / SMC / PID position controller of an electro-hydraulic servo "
                   "system (Yang et al.), FMI 2.0 co-simulation, SI units")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        defaults = ControllerConfig()
        for name in ControllerConfig.names():
            setattr(self, name, getattr(defaults, name))
        for name, _, _ in INPUTS:
            setattr(self, name, 0.0)
        self._core = SampledController(defaults)
        self._copy_outputs()
        fixed = Fmi2Variability.fixed
        for name, desc in INTEGER_PARAMETERS:
            self.register_variable(Integer(name, causality=Fmi2Causality.parameter,
                                           variability=fixed, description=desc))
        for name, _, desc in REAL_PARAMETERS:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=fixed, description=desc))
        for name, _, desc in INPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        description=desc))
        for name, _, desc in OUTPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        initial=Fmi2Initial.exact, description=desc))

    def to_xml(self, model_options: dict | None = None):
        """pythonfmu's model description plus SI units (pythonfmu 0.7 writes none)."""
        root = super().to_xml(model_options or {})
        used = set()
        for sv in root.iter("ScalarVariable"):
            unit = _UNIT_OF.get(sv.get("name"))
            real = sv.find("Real")
            if unit is not None and real is not None:
                real.set("unit", unit)
                used.add(unit)
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, unit_definitions_element(used))
        return root

    def _config(self) -> ControllerConfig:
        return ControllerConfig(**{name: getattr(self, name)
                                   for name in ControllerConfig.names()})

    def _copy_outputs(self) -> None:
        core = self._core
        self.u = core.u
        self.e = core.e
        self.s = core.s
        self.phi1_hat, self.phi2_hat, self.phi3_hat, self.phi4_hat = core.phi_hat
        self.v_est = core.v_est
        self.a_est = core.a_est

    def exit_initialization_mode(self) -> None:
        """Build the controller from the parameters. A bad value raises ValueError naming
        the parameter, which pythonfmu 0.7 reports as fmi2Fatal (docs/controller.md)."""
        self._core = SampledController(self._config())
        self._copy_outputs()

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Sample the inputs at current_time and run step_size / Ts samples."""
        core = self._core
        core.x_ref = self.x_ref
        core.dx_ref = self.dx_ref
        core.ddx_ref = self.ddx_ref
        core.dddx_ref = self.dddx_ref
        core.x_meas = self.x_meas
        core.v_meas = self.v_meas
        core.a_meas = self.a_meas
        core.p1_meas = self.p1_meas
        core.p2_meas = self.p2_meas
        try:
            core.do_step(step_size)
        except (StepSizeError, NonFiniteInputError) as exc:
            self.log(str(exc), Fmi2Status.error)
            return False
        self._copy_outputs()
        return True

    def _get_fmu_state(self) -> dict:
        """Registered variables plus the controller's internal state (JSON-able)."""
        state = super()._get_fmu_state()
        state[_CORE_STATE_KEY] = self._core.get_state()
        return state

    def _set_fmu_state(self, state: dict) -> None:
        """Restore variables, rebuild the controller if parameters differ, restore it."""
        variables = {k: v for k, v in state.items() if k != _CORE_STATE_KEY}
        super()._set_fmu_state(variables)
        config = self._config()
        if config != self._core.config:
            self._core = SampledController(config)
        self._core.set_state(state[_CORE_STATE_KEY])
        self._copy_outputs()
