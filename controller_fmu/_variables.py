# ruff: noqa: E501
"""The variables of EhssController, generated from controller_fmu/variables.toml by
fmu_common/codegen.py: do not edit (``make generate`` rewrites it).

Data only, no imports: bundled into the FMU with the model modules. Row order is
the value reference of the pythonfmu FMU."""

MODEL_IDENTIFIER = 'EhssController'
ERROR_VARIABLE = 'controller_error'

#: Every variable in row order: (name, causality, variability, type, unit, start,
#: description with the enumeration's values).
VARIABLES = (
    ('algorithm', 'parameter', 'fixed', 'Integer', '', 1, 'control law: 1 = ASMC, adaptive sliding mode control (Eqs. 13, 22, 23, 27, 28); 2 = SMC, the same law with the estimates held at phi*_0 (Eqs. 13, 17, 18); 3 = PID on x_ref - x_meas with filtered derivative, anti-windup, feed-forward'),
    ('dac_bits', 'parameter', 'fixed', 'Integer', '', 12, 'D/A resolution in bits (0 = ideal)'),
    ('estimator', 'parameter', 'fixed', 'Integer', '', 0, 'state estimator: 0 = v_meas/a_meas; 1 = Kalman differentiator on x_meas; 2 = differentiator velocity + acceleration from pressures (Eq. 1)'),
    ('Ts', 'parameter', 'fixed', 'Real', 's', 0.001, 'sample time; communication steps must be whole multiples of it'),
    ('u_max', 'parameter', 'fixed', 'Real', 'V', 10.0, 'saturation of u'),
    ('c1', 'parameter', 'fixed', 'Real', '1/s2', 970000.0, 'sliding surface coefficient of e1, Eq. (13)'),
    ('c2', 'parameter', 'fixed', 'Real', '1/s', 600.0, 'sliding surface coefficient of e2, Eq. (13)'),
    ('k_s', 'parameter', 'fixed', 'Real', 'V.s2/m', 0.00014, 'proportional reaching gain, Eqs. (18), (28)'),
    ('eta', 'parameter', 'fixed', 'Real', 'V', 0.007, 'switching gain, Eqs. (18), (28)'),
    ('sigma', 'parameter', 'fixed', 'Real', 'm/s2', 50.0, 'boundary layer thickness, Eq. (28) (0 = sign function)'),
    ('gamma1', 'parameter', 'fixed', 'Real', 'V.s/m3', 0.0, 'adaptation gain of phi1, Eq. (22)'),
    ('gamma2', 'parameter', 'fixed', 'Real', 'V.s3/m3', 1.0, 'adaptation gain of phi2, Eq. (22)'),
    ('gamma3', 'parameter', 'fixed', 'Real', 'V.s5/m3', 1e-06, 'adaptation gain of phi3, Eq. (22)'),
    ('gamma4', 'parameter', 'fixed', 'Real', 'V.s7/m3', 1e-11, 'adaptation gain of beta, Eq. (22)'),
    ('phi1_0', 'parameter', 'fixed', 'Real', 'V/m', 0.0, "initial phi1 estimate (also SMC's fixed value; any sign, within [phi1_min, phi1_max] for ASMC and SMC)"),
    ('phi2_0', 'parameter', 'fixed', 'Real', 'V.s/m', 0.7440537574151553, "initial phi2 estimate (also SMC's fixed value; any sign, within [phi2_min, phi2_max] for ASMC and SMC)"),
    ('phi3_0', 'parameter', 'fixed', 'Real', 'V.s2/m', 8.171924848052229e-06, "initial phi3 estimate (also SMC's fixed value; any sign, within [phi3_min, phi3_max] for ASMC and SMC)"),
    ('phi4_0', 'parameter', 'fixed', 'Real', 'V.s3/m', 5.163852418828192e-07, "initial beta estimate (also SMC's fixed value; any sign, within [phi4_min, phi4_max] for ASMC and SMC)"),
    ('phi1_min', 'parameter', 'fixed', 'Real', 'V/m', -1.0, 'lower projection bound of phi1, Eq. (27); any sign'),
    ('phi2_min', 'parameter', 'fixed', 'Real', 'V.s/m', 0.37202687870757767, 'lower projection bound of phi2, Eq. (27); any sign'),
    ('phi3_min', 'parameter', 'fixed', 'Real', 'V.s2/m', 0.0, 'lower projection bound of phi3, Eq. (27); any sign'),
    ('phi4_min', 'parameter', 'fixed', 'Real', 'V.s3/m', 4.131081935062554e-07, 'lower projection bound of beta, Eq. (27); any sign'),
    ('phi1_max', 'parameter', 'fixed', 'Real', 'V/m', 1.0, 'upper projection bound of phi1, Eq. (27); any sign'),
    ('phi2_max', 'parameter', 'fixed', 'Real', 'V.s/m', 0.818459133156671, 'upper projection bound of phi2, Eq. (27); any sign'),
    ('phi3_max', 'parameter', 'fixed', 'Real', 'V.s2/m', 8.171924848052229e-05, 'upper projection bound of phi3, Eq. (27); any sign'),
    ('phi4_max', 'parameter', 'fixed', 'Real', 'V.s3/m', 6.196622902593831e-07, 'upper projection bound of beta, Eq. (27); any sign'),
    ('Kp', 'parameter', 'fixed', 'Real', 'V/m', 10.0, 'PID proportional gain (on x_ref - x_meas)'),
    ('Ki', 'parameter', 'fixed', 'Real', 'V/(m.s)', 100.0, 'PID integral gain'),
    ('Kd', 'parameter', 'fixed', 'Real', 'V.s/m', 0.0, 'PID derivative gain'),
    ('Tf', 'parameter', 'fixed', 'Real', 's', 0.002, 'PID derivative filter time constant'),
    ('Kff', 'parameter', 'fixed', 'Real', 'V.s/m', 0.0, 'PID velocity feed-forward gain on dx_ref (0 = off; any sign)'),
    ('est_jerk_psd', 'parameter', 'fixed', 'Real', 'm2/s5', 0.01, 'Kalman differentiator: white-jerk spectral density'),
    ('est_x_res', 'parameter', 'fixed', 'Real', 'm', 1e-05, 'Kalman differentiator: assumed sensor resolution'),
    ('est_x_noise', 'parameter', 'fixed', 'Real', 'm', 0.0, 'Kalman differentiator: assumed sensor noise std'),
    ('m_nom', 'parameter', 'fixed', 'Real', 'kg', 4.0, 'nominal moving mass for estimator 2, Eq. (1)'),
    ('A1_nom', 'parameter', 'fixed', 'Real', 'm2', 0.00049, 'nominal cap-side area for estimator 2, Eq. (1)'),
    ('A2_nom', 'parameter', 'fixed', 'Real', 'm2', 0.00029, 'nominal rod-side area for estimator 2, Eq. (1)'),
    ('B_nom', 'parameter', 'fixed', 'Real', 'N.s/m', 0.0, 'nominal viscous damping for estimator 2, Eq. (1)'),
    ('x_ref', 'input', 'continuous', 'Real', 'm', 0.0, 'desired position x_d'),
    ('dx_ref', 'input', 'continuous', 'Real', 'm/s', 0.0, 'first derivative of x_d'),
    ('ddx_ref', 'input', 'continuous', 'Real', 'm/s2', 0.0, 'second derivative of x_d'),
    ('dddx_ref', 'input', 'continuous', 'Real', 'm/s3', 0.0, 'third derivative of x_d'),
    ('x_meas', 'input', 'continuous', 'Real', 'm', 0.0, 'measured position'),
    ('v_meas', 'input', 'continuous', 'Real', 'm/s', 0.0, 'measured velocity (read only when estimator = 0)'),
    ('a_meas', 'input', 'continuous', 'Real', 'm/s2', 0.0, 'measured acceleration (read only when estimator = 0)'),
    ('p1_meas', 'input', 'continuous', 'Real', 'Pa', 0.0, 'measured pressure of chamber 1 (read only when estimator = 2)'),
    ('p2_meas', 'input', 'continuous', 'Real', 'Pa', 0.0, 'measured pressure of chamber 2 (read only when estimator = 2)'),
    ('u', 'output', 'continuous', 'Real', 'V', None, 'valve command (saturated, D/A-quantised)'),
    ('e', 'output', 'continuous', 'Real', 'm', None, "tracking error x - x_d (the paper's sign)"),
    ('s', 'output', 'continuous', 'Real', 'm/s2', None, 'sliding variable s = c1 e1 + c2 e2 + e3, Eq. (13)'),
    ('phi1_hat', 'output', 'continuous', 'Real', 'V/m', None, 'estimate of phi1, Eq. (11)'),
    ('phi2_hat', 'output', 'continuous', 'Real', 'V.s/m', None, 'estimate of phi2, Eq. (11)'),
    ('phi3_hat', 'output', 'continuous', 'Real', 'V.s2/m', None, 'estimate of phi3, Eq. (11)'),
    ('phi4_hat', 'output', 'continuous', 'Real', 'V.s3/m', None, "estimate of beta (the paper's beta-hat), Eq. (11)"),
    ('v_est', 'output', 'continuous', 'Real', 'm/s', None, 'velocity the law used'),
    ('a_est', 'output', 'continuous', 'Real', 'm/s2', None, 'acceleration the law used'),
    ('controller_error', 'local', 'discrete', 'Integer', '', 0, 'error code (the call that set it returned fmi2Error): 0 = no error; 1 = non-physical parameter; 2 = NaN/inf input; 3 = communication step not a whole multiple of Ts; 9 = internal error (see the log)'),
    ('controller_core', 'parameter', 'fixed', 'Integer', '', 0, 'controller core: 0 = the C core when it loads on this host, else the plain Python reference with a warning; 1 = the plain Python reference (controller.py and the law modules; slow, the same numbers bit for bit); 2 = the C core (fmi2Error if it cannot load here)'),
    ('controller_core_active', 'local', 'discrete', 'Integer', '', 1, 'controller core in use, set when initialisation ends (1 or 2): 0 = the C core when it loads on this host, else the plain Python reference with a warning; 1 = the plain Python reference (controller.py and the law modules; slow, the same numbers bit for bit); 2 = the C core (fmi2Error if it cannot load here)'),
)

INPUTS = ('x_ref', 'dx_ref', 'ddx_ref', 'dddx_ref', 'x_meas', 'v_meas', 'a_meas', 'p1_meas', 'p2_meas')
OUTPUTS = ('u', 'e', 's', 'phi1_hat', 'phi2_hat', 'phi3_hat', 'phi4_hat', 'v_est', 'a_est')

#: The model parameters in row order: (name, type, start, allowed values or None).
PARAMETERS = (
    ('algorithm', 'Integer', 1, (1, 2, 3)),
    ('dac_bits', 'Integer', 12, None),
    ('estimator', 'Integer', 0, (0, 1, 2)),
    ('Ts', 'Real', 0.001, None),
    ('u_max', 'Real', 10.0, None),
    ('c1', 'Real', 970000.0, None),
    ('c2', 'Real', 600.0, None),
    ('k_s', 'Real', 0.00014, None),
    ('eta', 'Real', 0.007, None),
    ('sigma', 'Real', 50.0, None),
    ('gamma1', 'Real', 0.0, None),
    ('gamma2', 'Real', 1.0, None),
    ('gamma3', 'Real', 1e-06, None),
    ('gamma4', 'Real', 1e-11, None),
    ('phi1_0', 'Real', 0.0, None),
    ('phi2_0', 'Real', 0.7440537574151553, None),
    ('phi3_0', 'Real', 8.171924848052229e-06, None),
    ('phi4_0', 'Real', 5.163852418828192e-07, None),
    ('phi1_min', 'Real', -1.0, None),
    ('phi2_min', 'Real', 0.37202687870757767, None),
    ('phi3_min', 'Real', 0.0, None),
    ('phi4_min', 'Real', 4.131081935062554e-07, None),
    ('phi1_max', 'Real', 1.0, None),
    ('phi2_max', 'Real', 0.818459133156671, None),
    ('phi3_max', 'Real', 8.171924848052229e-05, None),
    ('phi4_max', 'Real', 6.196622902593831e-07, None),
    ('Kp', 'Real', 10.0, None),
    ('Ki', 'Real', 100.0, None),
    ('Kd', 'Real', 0.0, None),
    ('Tf', 'Real', 0.002, None),
    ('Kff', 'Real', 0.0, None),
    ('est_jerk_psd', 'Real', 0.01, None),
    ('est_x_res', 'Real', 1e-05, None),
    ('est_x_noise', 'Real', 0.0, None),
    ('m_nom', 'Real', 4.0, None),
    ('A1_nom', 'Real', 0.00049, None),
    ('A2_nom', 'Real', 0.00029, None),
    ('B_nom', 'Real', 0.0, None),
)

#: The derived quantities a rule may name (the model computes them):
#: (name, unit, description).
DERIVED = (
)

#: The accept rules in row order: (name, op, number, sign, refs, when,
#: bound text, when text, note); see fmu_common/param_check.py.
RULES = (
    ('dac_bits', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('dac_bits', '<=', 32.0, 1.0, (), None, '32', '', ''),
    ('Ts', '>', 0.0, 1.0, (), None, '0', '', ''),
    ('u_max', '>=', 1e-06, 1.0, (), None, '1e-6', '', ''),
    ('c1', '>', 0.0, 1.0, (), None, '0', '', ''),
    ('c2', '>', 0.0, 1.0, (), None, '0', '', ''),
    ('k_s', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('eta', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('sigma', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('gamma1', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('gamma2', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('gamma3', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('gamma4', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('Kp', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('Ki', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('Kd', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('Tf', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('est_jerk_psd', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('est_jerk_psd', '>', 0.0, 1.0, (), ('estimator', '>=', 1.0), '0', 'estimator >= 1', ''),
    ('est_x_res', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('est_x_noise', '>=', 0.0, 1.0, (), None, '0', '', ''),
    ('m_nom', '>=', 1e-06, 1.0, (), None, '1e-6', '', ''),
    ('A1_nom', '>=', 1e-09, 1.0, (), None, '1e-9', '', ''),
    ('A2_nom', '>=', 1e-09, 1.0, (), None, '1e-9', '', ''),
    ('B_nom', '>=', 0.0, 1.0, (), None, '0', '', ''),
)

#: Every enumeration: name -> ((item, value, description, extra), ...).
ENUMERATIONS = {
    'algorithm': (
        ('asmc', 1, 'ASMC, adaptive sliding mode control (Eqs. 13, 22, 23, 27, 28)', {'title': 'ASMC', 'module': 'sliding_mode', 'factory': 'build_asmc'}),
        ('smc', 2, 'SMC, the same law with the estimates held at phi*_0 (Eqs. 13, 17, 18)', {'title': 'SMC', 'module': 'sliding_mode', 'factory': 'build_smc'}),
        ('pid', 3, 'PID on x_ref - x_meas with filtered derivative, anti-windup, feed-forward', {'title': 'PID', 'module': 'pid', 'factory': 'build_pid'}),
    ),
    'estimator': (
        ('measured', 0, 'v_meas/a_meas', {'module': 'estimators', 'factory': 'build_measured'}),
        ('kalman', 1, 'Kalman differentiator on x_meas', {'module': 'estimators', 'factory': 'build_kalman'}),
        ('pressures', 2, 'differentiator velocity + acceleration from pressures (Eq. 1)', {'module': 'estimators', 'factory': 'build_pressures'}),
    ),
    'controller_error': (
        ('none', 0, 'no error', {}),
        ('parameter', 1, 'non-physical parameter', {}),
        ('non_finite_input', 2, 'NaN/inf input', {}),
        ('step_size', 3, 'communication step not a whole multiple of Ts', {}),
        ('internal', 9, 'internal error (see the log)', {}),
    ),
    'controller_core': (
        ('auto', 0, 'the C core when it loads on this host, else the plain Python reference with a warning', {}),
        ('python', 1, 'the plain Python reference (controller.py and the law modules; slow, the same numbers bit for bit)', {}),
        ('native', 2, 'the C core (fmi2Error if it cannot load here)', {}),
    ),
}
