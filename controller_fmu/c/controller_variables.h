/* The variables of EhssController, generated from controller_fmu/variables.toml by
 * fmu_common/codegen.py: do not edit (make generate rewrites it). */
#ifndef CONTROLLER_VARIABLES_H
#define CONTROLLER_VARIABLES_H

#define CONTROLLER_MODEL_IDENTIFIER "EhssController"

/* The model parameters in row order: their index in the parameter vector. */
enum {
    CONTROLLER_P_algorithm, /* -: control law */
    CONTROLLER_P_dac_bits, /* -: D/A resolution in bits (0 = ideal) */
    CONTROLLER_P_estimator, /* -: state estimator */
    CONTROLLER_P_Ts, /* s: sample time; communication steps must be whole multiples of it */
    CONTROLLER_P_u_max, /* V: saturation of u */
    CONTROLLER_P_c1, /* 1/s2: sliding surface coefficient of e1, Eq. (13) */
    CONTROLLER_P_c2, /* 1/s: sliding surface coefficient of e2, Eq. (13) */
    CONTROLLER_P_k_s, /* V.s2/m: proportional reaching gain, Eqs. (18), (28) */
    CONTROLLER_P_eta, /* V: switching gain, Eqs. (18), (28) */
    CONTROLLER_P_sigma, /* m/s2: boundary layer thickness, Eq. (28) (0 = sign function) */
    CONTROLLER_P_gamma1, /* V.s/m3: adaptation gain of phi1, Eq. (22) */
    CONTROLLER_P_gamma2, /* V.s3/m3: adaptation gain of phi2, Eq. (22) */
    CONTROLLER_P_gamma3, /* V.s5/m3: adaptation gain of phi3, Eq. (22) */
    CONTROLLER_P_gamma4, /* V.s7/m3: adaptation gain of beta, Eq. (22) */
    CONTROLLER_P_phi1_0, /* V/m: initial phi1 estimate (also SMC's fixed value; any sign, within [phi1_min, phi1_max] for ASMC and SMC) */
    CONTROLLER_P_phi2_0, /* V.s/m: initial phi2 estimate (also SMC's fixed value; any sign, within [phi2_min, phi2_max] for ASMC and SMC) */
    CONTROLLER_P_phi3_0, /* V.s2/m: initial phi3 estimate (also SMC's fixed value; any sign, within [phi3_min, phi3_max] for ASMC and SMC) */
    CONTROLLER_P_phi4_0, /* V.s3/m: initial beta estimate (also SMC's fixed value; any sign, within [phi4_min, phi4_max] for ASMC and SMC) */
    CONTROLLER_P_phi1_min, /* V/m: lower projection bound of phi1, Eq. (27); any sign */
    CONTROLLER_P_phi2_min, /* V.s/m: lower projection bound of phi2, Eq. (27); any sign */
    CONTROLLER_P_phi3_min, /* V.s2/m: lower projection bound of phi3, Eq. (27); any sign */
    CONTROLLER_P_phi4_min, /* V.s3/m: lower projection bound of beta, Eq. (27); any sign */
    CONTROLLER_P_phi1_max, /* V/m: upper projection bound of phi1, Eq. (27); any sign */
    CONTROLLER_P_phi2_max, /* V.s/m: upper projection bound of phi2, Eq. (27); any sign */
    CONTROLLER_P_phi3_max, /* V.s2/m: upper projection bound of phi3, Eq. (27); any sign */
    CONTROLLER_P_phi4_max, /* V.s3/m: upper projection bound of beta, Eq. (27); any sign */
    CONTROLLER_P_Kp, /* V/m: PID proportional gain (on x_ref - x_meas) */
    CONTROLLER_P_Ki, /* V/(m.s): PID integral gain */
    CONTROLLER_P_Kd, /* V.s/m: PID derivative gain */
    CONTROLLER_P_Tf, /* s: PID derivative filter time constant */
    CONTROLLER_P_Kff, /* V.s/m: PID velocity feed-forward gain on dx_ref (0 = off; any sign) */
    CONTROLLER_P_est_jerk_psd, /* m2/s5: Kalman differentiator: white-jerk spectral density */
    CONTROLLER_P_est_x_res, /* m: Kalman differentiator: assumed sensor resolution */
    CONTROLLER_P_est_x_noise, /* m: Kalman differentiator: assumed sensor noise std */
    CONTROLLER_P_m_nom, /* kg: nominal moving mass for estimator 2, Eq. (1) */
    CONTROLLER_P_A1_nom, /* m2: nominal cap-side area for estimator 2, Eq. (1) */
    CONTROLLER_P_A2_nom, /* m2: nominal rod-side area for estimator 2, Eq. (1) */
    CONTROLLER_P_B_nom, /* N.s/m: nominal viscous damping for estimator 2, Eq. (1) */
    CONTROLLER_N_PARAMETERS
};

/* The derived quantities a rule may name, computed by the model from the
 * parameters: their index in the checked vector (after the parameters). */
enum {
    CONTROLLER_N_CHECKED = CONTROLLER_N_PARAMETERS
};
#define CONTROLLER_N_DERIVED (CONTROLLER_N_CHECKED - CONTROLLER_N_PARAMETERS)

#define CONTROLLER_PARAMETER_NAMES {"algorithm", "dac_bits", "estimator", "Ts", "u_max", "c1", "c2", "k_s", "eta", "sigma", "gamma1", "gamma2", "gamma3", "gamma4", "phi1_0", "phi2_0", "phi3_0", "phi4_0", "phi1_min", "phi2_min", "phi3_min", "phi4_min", "phi1_max", "phi2_max", "phi3_max", "phi4_max", "Kp", "Ki", "Kd", "Tf", "Kff", "est_jerk_psd", "est_x_res", "est_x_noise", "m_nom", "A1_nom", "A2_nom", "B_nom"}
#define CONTROLLER_PARAMETER_STARTS {1.0, 12.0, 0.0, 0.001, 10.0, 970000.0, 600.0, 0.00014, 0.007, 50.0, 0.0, 1.0, 1e-06, 1e-11, 0.0, 0.7440537574151553, 8.171924848052229e-06, 5.163852418828192e-07, -1.0, 0.37202687870757767, 0.0, 4.131081935062554e-07, 1.0, 0.818459133156671, 8.171924848052229e-05, 6.196622902593831e-07, 10.0, 100.0, 0.0, 0.002, 0.0, 0.01, 1e-05, 0.0, 4.0, 0.00049, 0.00029, 0.0}
#define CONTROLLER_PARAMETER_TYPES {PARAM_INTEGER, PARAM_INTEGER, PARAM_INTEGER, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL}

/* The values an Integer parameter may take: X(parameter, value). */
#define CONTROLLER_ALLOWED(X) \
    X(CONTROLLER_P_algorithm, 1) \
    X(CONTROLLER_P_algorithm, 2) \
    X(CONTROLLER_P_algorithm, 3) \
    X(CONTROLLER_P_estimator, 0) \
    X(CONTROLLER_P_estimator, 1) \
    X(CONTROLLER_P_estimator, 2) \

/* The accept rules in row order: X(parameter, op, number, sign, ref_a, ref_b,
 * when, when_op, when_value, bound_text, when_text, note); -1: no reference. */
#define CONTROLLER_RULES(X) \
    X(CONTROLLER_P_dac_bits, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_dac_bits, PARAM_LE, 32.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "32", "", "") \
    X(CONTROLLER_P_Ts, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_u_max, PARAM_GE, 1e-06, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-6", "", "") \
    X(CONTROLLER_P_c1, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_c2, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_k_s, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_eta, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_sigma, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_gamma1, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_gamma2, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_gamma3, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_gamma4, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_Kp, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_Ki, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_Kd, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_Tf, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_est_jerk_psd, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_est_jerk_psd, PARAM_GT, 0.0, 1.0, -1, -1, CONTROLLER_P_estimator, PARAM_GE, 1.0, "0", "estimator >= 1", "") \
    X(CONTROLLER_P_est_x_res, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_est_x_noise, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(CONTROLLER_P_m_nom, PARAM_GE, 1e-06, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-6", "", "") \
    X(CONTROLLER_P_A1_nom, PARAM_GE, 1e-09, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-9", "", "") \
    X(CONTROLLER_P_A2_nom, PARAM_GE, 1e-09, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-9", "", "") \
    X(CONTROLLER_P_B_nom, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \

/* The inputs in row order: their index in the input vector. */
enum {
    CONTROLLER_IN_x_ref,
    CONTROLLER_IN_dx_ref,
    CONTROLLER_IN_ddx_ref,
    CONTROLLER_IN_dddx_ref,
    CONTROLLER_IN_x_meas,
    CONTROLLER_IN_v_meas,
    CONTROLLER_IN_a_meas,
    CONTROLLER_IN_p1_meas,
    CONTROLLER_IN_p2_meas,
    CONTROLLER_N_INPUTS
};

/* The outputs in row order: their index in the output vector. */
enum {
    CONTROLLER_OUT_u,
    CONTROLLER_OUT_e,
    CONTROLLER_OUT_s,
    CONTROLLER_OUT_phi1_hat,
    CONTROLLER_OUT_phi2_hat,
    CONTROLLER_OUT_phi3_hat,
    CONTROLLER_OUT_phi4_hat,
    CONTROLLER_OUT_v_est,
    CONTROLLER_OUT_a_est,
    CONTROLLER_N_OUTPUTS
};

/* enumeration algorithm */
enum {
    CONTROLLER_ALGORITHM_ASMC = 1, /* ASMC, adaptive sliding mode control (Eqs. 13, 22, 23, 27, 28) */
    CONTROLLER_ALGORITHM_SMC = 2, /* SMC, the same law with the estimates held at phi*_0 (Eqs. 13, 17, 18) */
    CONTROLLER_ALGORITHM_PID = 3, /* PID on x_ref - x_meas with filtered derivative, anti-windup, feed-forward */
};

/* enumeration estimator */
enum {
    CONTROLLER_ESTIMATOR_MEASURED = 0, /* v_meas/a_meas */
    CONTROLLER_ESTIMATOR_KALMAN = 1, /* Kalman differentiator on x_meas */
    CONTROLLER_ESTIMATOR_PRESSURES = 2, /* differentiator velocity + acceleration from pressures (Eq. 1) */
};

/* enumeration controller_error */
enum {
    CONTROLLER_CONTROLLER_ERROR_NONE = 0, /* no error */
    CONTROLLER_CONTROLLER_ERROR_PARAMETER = 1, /* non-physical parameter */
    CONTROLLER_CONTROLLER_ERROR_NON_FINITE_INPUT = 2, /* NaN/inf input */
    CONTROLLER_CONTROLLER_ERROR_STEP_SIZE = 3, /* communication step not a whole multiple of Ts */
    CONTROLLER_CONTROLLER_ERROR_INTERNAL = 9, /* internal error (see the log) */
};

/* enumeration controller_core */
enum {
    CONTROLLER_CONTROLLER_CORE_AUTO = 0, /* the C core when it loads on this host, else the plain Python reference with a warning */
    CONTROLLER_CONTROLLER_CORE_PYTHON = 1, /* the plain Python reference (controller.py and the law modules; slow, the same numbers bit for bit) */
    CONTROLLER_CONTROLLER_CORE_NATIVE = 2, /* the C core (fmi2Error if it cannot load here) */
};

/* The locals of the native variants in value-reference order: their index in the
 * local vector. */
enum {
    CONTROLLER_N_LOCALS
};

/* The variables of the native variants, by value reference: X(value reference,
 * type, kind, index in the vector of that kind, states it may be set in). */
#define CONTROLLER_NATIVE_VARIABLES(X) \
    X(0, FMU_INTEGER, FMU_PARAMETER, CONTROLLER_P_algorithm, SETTABLE_PARAMETER) \
    X(1, FMU_INTEGER, FMU_PARAMETER, CONTROLLER_P_dac_bits, SETTABLE_PARAMETER) \
    X(2, FMU_INTEGER, FMU_PARAMETER, CONTROLLER_P_estimator, SETTABLE_PARAMETER) \
    X(3, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_Ts, SETTABLE_PARAMETER) \
    X(4, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_u_max, SETTABLE_PARAMETER) \
    X(5, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_c1, SETTABLE_PARAMETER) \
    X(6, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_c2, SETTABLE_PARAMETER) \
    X(7, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_k_s, SETTABLE_PARAMETER) \
    X(8, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_eta, SETTABLE_PARAMETER) \
    X(9, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_sigma, SETTABLE_PARAMETER) \
    X(10, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_gamma1, SETTABLE_PARAMETER) \
    X(11, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_gamma2, SETTABLE_PARAMETER) \
    X(12, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_gamma3, SETTABLE_PARAMETER) \
    X(13, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_gamma4, SETTABLE_PARAMETER) \
    X(14, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi1_0, SETTABLE_PARAMETER) \
    X(15, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi2_0, SETTABLE_PARAMETER) \
    X(16, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi3_0, SETTABLE_PARAMETER) \
    X(17, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi4_0, SETTABLE_PARAMETER) \
    X(18, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi1_min, SETTABLE_PARAMETER) \
    X(19, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi2_min, SETTABLE_PARAMETER) \
    X(20, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi3_min, SETTABLE_PARAMETER) \
    X(21, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi4_min, SETTABLE_PARAMETER) \
    X(22, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi1_max, SETTABLE_PARAMETER) \
    X(23, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi2_max, SETTABLE_PARAMETER) \
    X(24, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi3_max, SETTABLE_PARAMETER) \
    X(25, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_phi4_max, SETTABLE_PARAMETER) \
    X(26, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_Kp, SETTABLE_PARAMETER) \
    X(27, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_Ki, SETTABLE_PARAMETER) \
    X(28, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_Kd, SETTABLE_PARAMETER) \
    X(29, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_Tf, SETTABLE_PARAMETER) \
    X(30, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_Kff, SETTABLE_PARAMETER) \
    X(31, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_est_jerk_psd, SETTABLE_PARAMETER) \
    X(32, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_est_x_res, SETTABLE_PARAMETER) \
    X(33, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_est_x_noise, SETTABLE_PARAMETER) \
    X(34, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_m_nom, SETTABLE_PARAMETER) \
    X(35, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_A1_nom, SETTABLE_PARAMETER) \
    X(36, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_A2_nom, SETTABLE_PARAMETER) \
    X(37, FMU_REAL, FMU_PARAMETER, CONTROLLER_P_B_nom, SETTABLE_PARAMETER) \
    X(38, FMU_REAL, FMU_INPUT, CONTROLLER_IN_x_ref, SETTABLE_INPUT) \
    X(39, FMU_REAL, FMU_INPUT, CONTROLLER_IN_dx_ref, SETTABLE_INPUT) \
    X(40, FMU_REAL, FMU_INPUT, CONTROLLER_IN_ddx_ref, SETTABLE_INPUT) \
    X(41, FMU_REAL, FMU_INPUT, CONTROLLER_IN_dddx_ref, SETTABLE_INPUT) \
    X(42, FMU_REAL, FMU_INPUT, CONTROLLER_IN_x_meas, SETTABLE_INPUT) \
    X(43, FMU_REAL, FMU_INPUT, CONTROLLER_IN_v_meas, SETTABLE_INPUT) \
    X(44, FMU_REAL, FMU_INPUT, CONTROLLER_IN_a_meas, SETTABLE_INPUT) \
    X(45, FMU_REAL, FMU_INPUT, CONTROLLER_IN_p1_meas, SETTABLE_INPUT) \
    X(46, FMU_REAL, FMU_INPUT, CONTROLLER_IN_p2_meas, SETTABLE_INPUT) \
    X(47, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_u, SETTABLE_NEVER) \
    X(48, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_e, SETTABLE_NEVER) \
    X(49, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_s, SETTABLE_NEVER) \
    X(50, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_phi1_hat, SETTABLE_NEVER) \
    X(51, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_phi2_hat, SETTABLE_NEVER) \
    X(52, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_phi3_hat, SETTABLE_NEVER) \
    X(53, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_phi4_hat, SETTABLE_NEVER) \
    X(54, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_v_est, SETTABLE_NEVER) \
    X(55, FMU_REAL, FMU_OUTPUT, CONTROLLER_OUT_a_est, SETTABLE_NEVER) \

#define CONTROLLER_N_NATIVE_VARIABLES 56

#endif
