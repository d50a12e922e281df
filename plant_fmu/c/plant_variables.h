/* The variables of EhssPlant, generated from plant_fmu/variables.toml by
 * fmu_common/codegen.py: do not edit (make generate rewrites it). */
#ifndef PLANT_VARIABLES_H
#define PLANT_VARIABLES_H

#define PLANT_MODEL_IDENTIFIER "EhssPlant"

/* The model parameters in row order: their index in the parameter vector. */
enum {
    PLANT_P_m, /* kg: moving mass (Eq. 1) */
    PLANT_P_A1, /* m2: cap-side piston area, chamber 1 */
    PLANT_P_A2, /* m2: rod-side annulus area, chamber 2 */
    PLANT_P_B, /* N.s/m: viscous damping coefficient B_t (Eq. 1) */
    PLANT_P_k, /* N/m: elastic coefficient k (Eq. 1) */
    PLANT_P_F_c, /* N: Coulomb friction level, smoothed as F_c tanh(v/v_c) */
    PLANT_P_v_c, /* m/s: velocity scale of the smoothed Coulomb friction */
    PLANT_P_ps, /* Pa: supply pressure */
    PLANT_P_p0, /* Pa: tank pressure and cavitation floor (gauge, like every pressure here; any sign) */
    PLANT_P_beta_e, /* Pa: effective bulk modulus (Eq. 5) */
    PLANT_P_rho, /* kg/m3: oil density (Eq. 2), assumed */
    PLANT_P_Ci, /* m3/(s.Pa): internal leakage coefficient, the paper's C_l (Eq. 5) */
    PLANT_P_Ce, /* m3/(s.Pa): external leakage coefficient (Eq. 5) */
    PLANT_P_V10, /* m3: chamber 1 volume at x = 0: V1 = V10 + A1 x */
    PLANT_P_V20, /* m3: chamber 2 volume at x = 0: V2 = V20 - A2 x */
    PLANT_P_dp_lam, /* Pa: orifice laminar transition pressure drop (0: pure square-root law) */
    PLANT_P_Cd, /* -: discharge coefficient (Eq. 2) */
    PLANT_P_w, /* m: spool area gradient (Eq. 2) */
    PLANT_P_Kv, /* m/V: spool gain x_v = Kv u (Eq. 3) */
    PLANT_P_u_max, /* V: valve command saturation */
    PLANT_P_xv_max, /* m: spool stroke limit (0: Kv u_max) */
    PLANT_P_omega_v, /* rad/s: spool natural frequency (0: static valve of Eq. 3) */
    PLANT_P_zeta_v, /* -: spool damping ratio */
    PLANT_P_x_min, /* m: retracted end stop (any sign: the position's origin is free) */
    PLANT_P_x_max, /* m: extended end stop (any sign, above x_min) */
    PLANT_P_k_stop, /* N/m: end-stop contact stiffness */
    PLANT_P_c_stop, /* N.s/m: end-stop contact damping */
    PLANT_P_k_spring, /* N/m: stiffness of the tension-spring disturbance */
    PLANT_P_x_spring0, /* m: piston position at which the spring is unstretched (any sign) */
    PLANT_P_F_spring0, /* N: spring preload (any sign: < 0 is a slack spring) */
    PLANT_P_t_spring_on, /* s: time the spring starts to act (any sign: before the start time it acts from the start) */
    PLANT_P_t_spring_off, /* s: time the spring stops acting */
    PLANT_P_x_res, /* m: position sensor resolution (0: ideal) */
    PLANT_P_x_noise, /* m: position sensor noise standard deviation (0: none) */
    PLANT_P_p_res, /* Pa: pressure sensor resolution (0: ideal) */
    PLANT_P_p_noise, /* Pa: pressure sensor noise standard deviation (0: none) */
    PLANT_P_seed, /* -: seed of the sensor noise generator (any sign; seed and -seed give the same sequence, as in random.Random) */
    PLANT_P_x0, /* m: initial piston position */
    PLANT_P_v0, /* m/s: initial piston velocity */
    PLANT_P_p1_0, /* Pa: initial chamber 1 pressure (default: null_pressures of the defaults) */
    PLANT_P_p2_0, /* Pa: initial chamber 2 pressure (default: null_pressures of the defaults) */
    PLANT_P_h_max, /* s: largest internal RK4 substep */
    PLANT_P_F_st, /* N: Stribeck friction: excess of the breakaway force over F_c at rest (0: off) */
    PLANT_P_v_st, /* m/s: Stribeck velocity: F_st decays as exp(-(v/v_st)^2) */
    PLANT_P_C_vl, /* m3/(s.Pa): valve leakage conductance of each of the four metering edges, laminar (Eq. 2 with leakage, docs/plant.md): the flow-pressure coefficient at null Kc0 = C_vl, and a null leakage flow C_vl (ps - p0) from supply to tank; 0 for the ideal critically-centred valve */
    PLANT_N_PARAMETERS
};

/* The derived quantities a rule may name, computed by the model from the
 * parameters: their index in the checked vector (after the parameters). */
enum {
    PLANT_D_h_stable = PLANT_N_PARAMETERS, /* s: the largest stable RK4 substep with these parameters */
    PLANT_D_v_max, /* m/s: the fastest piston speed the valve can drive */
    PLANT_D_F_max, /* N: the largest force the cylinder can make */
    PLANT_D_x_margin, /* m: how far the piston can pass an end stop */
    PLANT_D_F_hold, /* N: the largest steady force the end stops hold within x_margin against the cylinder */
    PLANT_D_p_max, /* Pa: the highest chamber pressure the oil's compressibility allows */
    PLANT_N_CHECKED
};
#define PLANT_N_DERIVED (PLANT_N_CHECKED - PLANT_N_PARAMETERS)

#define PLANT_PARAMETER_NAMES {"m", "A1", "A2", "B", "k", "F_c", "v_c", "ps", "p0", "beta_e", "rho", "Ci", "Ce", "V10", "V20", "dp_lam", "Cd", "w", "Kv", "u_max", "xv_max", "omega_v", "zeta_v", "x_min", "x_max", "k_stop", "c_stop", "k_spring", "x_spring0", "F_spring0", "t_spring_on", "t_spring_off", "x_res", "x_noise", "p_res", "p_noise", "seed", "x0", "v0", "p1_0", "p2_0", "h_max", "F_st", "v_st", "C_vl"}
#define PLANT_PARAMETER_STARTS {4.0, 0.00049, 0.00029, 0.0, 0.0, 0.0, 0.001, 4000000.0, 0.0, 800000000.0, 850.0, 5e-13, 0.0, 4.5e-05, 4.5e-05, 10000.0, 0.8, 0.012, 0.001, 10.0, 0.0, 0.0, 0.7, 0.0, 0.1, 10000000.0, 10000.0, 0.0, 0.0, 0.0, 0.0, 1000000000.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.035, 0.0, 686830.2848533491, 1160506.3433729003, 0.0005, 0.0, 0.005, 0.0}
#define PLANT_PARAMETER_TYPES {PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_INTEGER, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL, PARAM_REAL}

/* The values an Integer parameter may take: X(parameter, value). */
#define PLANT_ALLOWED(X) \

/* The accept rules in row order: X(parameter, op, number, sign, ref_a, ref_b,
 * when, when_op, when_value, bound_text, when_text, note); -1: no reference. */
#define PLANT_RULES(X) \
    X(PLANT_P_m, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_A1, PARAM_GE, 1e-09, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-9", "", "") \
    X(PLANT_P_A2, PARAM_GE, 1e-09, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-9", "", "") \
    X(PLANT_P_B, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_k, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_F_c, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_F_c, PARAM_LE, 0.0, 1.0, PLANT_D_F_max, -1, -1, PARAM_GT, 0.0, "F_max", "", "the largest force the cylinder can make") \
    X(PLANT_P_v_c, PARAM_GE, 1e-09, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-9", "", "") \
    X(PLANT_P_ps, PARAM_GT, 0.0, 1.0, PLANT_P_p0, -1, -1, PARAM_GT, 0.0, "p0", "", "") \
    X(PLANT_P_ps, PARAM_GE, 1.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1", "", "") \
    X(PLANT_P_beta_e, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_rho, PARAM_GE, 1.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1", "", "") \
    X(PLANT_P_Ci, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_Ce, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_V10, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_V10, PARAM_GT, 0.0, -1.0, PLANT_P_A1, PLANT_P_x_min, -1, PARAM_GT, 0.0, "-A1*x_min", "", "") \
    X(PLANT_P_V20, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_V20, PARAM_GT, 0.0, 1.0, PLANT_P_A2, PLANT_P_x_max, -1, PARAM_GT, 0.0, "A2*x_max", "", "") \
    X(PLANT_P_dp_lam, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_dp_lam, PARAM_GE, 0.001, 1.0, -1, -1, PLANT_P_dp_lam, PARAM_GT, 0.0, "1e-3", "dp_lam > 0", "") \
    X(PLANT_P_Cd, PARAM_GE, 1e-06, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-6", "", "") \
    X(PLANT_P_w, PARAM_GE, 1e-06, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-6", "", "") \
    X(PLANT_P_Kv, PARAM_GE, 1e-09, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-9", "", "") \
    X(PLANT_P_u_max, PARAM_GE, 1e-06, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-6", "", "") \
    X(PLANT_P_xv_max, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_xv_max, PARAM_GE, 1e-09, 1.0, -1, -1, PLANT_P_xv_max, PARAM_GT, 0.0, "1e-9", "xv_max > 0", "") \
    X(PLANT_P_omega_v, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_zeta_v, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_zeta_v, PARAM_GT, 0.0, 1.0, -1, -1, PLANT_P_omega_v, PARAM_GT, 0.0, "0", "omega_v > 0", "") \
    X(PLANT_P_x_max, PARAM_GT, 0.0, 1.0, PLANT_P_x_min, -1, -1, PARAM_GT, 0.0, "x_min", "", "") \
    X(PLANT_P_k_stop, PARAM_GE, 1.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1", "", "") \
    X(PLANT_P_c_stop, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_k_spring, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_F_spring0, PARAM_LE, 0.0, 1.0, PLANT_D_F_hold, -1, -1, PARAM_GT, 0.0, "F_hold", "", "the largest steady force the end stops hold within x_margin against the cylinder") \
    X(PLANT_P_t_spring_off, PARAM_GE, 0.0, 1.0, PLANT_P_t_spring_on, -1, -1, PARAM_GT, 0.0, "t_spring_on", "", "") \
    X(PLANT_P_x_res, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_x_res, PARAM_GE, 1e-12, 1.0, -1, -1, PLANT_P_x_res, PARAM_GT, 0.0, "1e-12", "x_res > 0", "") \
    X(PLANT_P_x_noise, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_p_res, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_p_res, PARAM_GE, 1e-06, 1.0, -1, -1, PLANT_P_p_res, PARAM_GT, 0.0, "1e-6", "p_res > 0", "") \
    X(PLANT_P_p_noise, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_x0, PARAM_GE, 0.0, 1.0, PLANT_P_x_min, -1, -1, PARAM_GT, 0.0, "x_min", "", "") \
    X(PLANT_P_x0, PARAM_LE, 0.0, 1.0, PLANT_P_x_max, -1, -1, PARAM_GT, 0.0, "x_max", "", "") \
    X(PLANT_P_v0, PARAM_GE, 0.0, -1.0, PLANT_D_v_max, -1, -1, PARAM_GT, 0.0, "-v_max", "", "the fastest piston speed the valve can drive") \
    X(PLANT_P_v0, PARAM_LE, 0.0, 1.0, PLANT_D_v_max, -1, -1, PARAM_GT, 0.0, "v_max", "", "the fastest piston speed the valve can drive") \
    X(PLANT_P_p1_0, PARAM_GE, 0.0, 1.0, PLANT_P_p0, -1, -1, PARAM_GT, 0.0, "p0", "", "") \
    X(PLANT_P_p1_0, PARAM_LE, 0.0, 1.0, PLANT_D_p_max, -1, -1, PARAM_GT, 0.0, "p_max", "", "the highest chamber pressure the oil's compressibility allows") \
    X(PLANT_P_p2_0, PARAM_GE, 0.0, 1.0, PLANT_P_p0, -1, -1, PARAM_GT, 0.0, "p0", "", "") \
    X(PLANT_P_p2_0, PARAM_LE, 0.0, 1.0, PLANT_D_p_max, -1, -1, PARAM_GT, 0.0, "p_max", "", "the highest chamber pressure the oil's compressibility allows") \
    X(PLANT_P_h_max, PARAM_GT, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_h_max, PARAM_LE, 0.0, 1.0, PLANT_D_h_stable, -1, -1, PARAM_GT, 0.0, "h_stable", "", "the largest stable RK4 substep with these parameters") \
    X(PLANT_P_F_st, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \
    X(PLANT_P_v_st, PARAM_GE, 1e-09, 1.0, -1, -1, -1, PARAM_GT, 0.0, "1e-9", "", "") \
    X(PLANT_P_C_vl, PARAM_GE, 0.0, 1.0, -1, -1, -1, PARAM_GT, 0.0, "0", "", "") \

/* The inputs in row order: their index in the input vector. */
enum {
    PLANT_IN_u,
    PLANT_IN_F_ext,
    PLANT_N_INPUTS
};

/* The outputs in row order: their index in the output vector. */
enum {
    PLANT_OUT_x,
    PLANT_OUT_v,
    PLANT_OUT_a,
    PLANT_OUT_p1,
    PLANT_OUT_p2,
    PLANT_OUT_pL,
    PLANT_OUT_q1,
    PLANT_OUT_q2,
    PLANT_OUT_xv,
    PLANT_OUT_F_spring,
    PLANT_OUT_x_meas,
    PLANT_OUT_p1_meas,
    PLANT_OUT_p2_meas,
    PLANT_N_OUTPUTS
};

/* enumeration plant_error */
enum {
    PLANT_PLANT_ERROR_NONE = 0, /* no error */
    PLANT_PLANT_ERROR_PARAMETER = 1, /* non-physical parameter */
    PLANT_PLANT_ERROR_NON_FINITE = 2, /* NaN/inf input or state, or a step size that is not finite and > 0 or needs more than 10000 substeps */
    PLANT_PLANT_ERROR_OUT_OF_RANGE = 3, /* a state left its physical range: the position beyond an end stop by more than x_margin, or a pressure above p_max */
    PLANT_PLANT_ERROR_INTERNAL = 9, /* internal error (see the log) */
};

/* enumeration rk4_core */
enum {
    PLANT_RK4_CORE_AUTO = 0, /* the C core when it loads on this host, else the plain physics.py reference with a warning */
    PLANT_RK4_CORE_PYTHON = 1, /* the plain physics.py reference (slow; the same numbers bit for bit) */
    PLANT_RK4_CORE_NATIVE = 2, /* the C core (fmi2Error if it cannot load here) */
};

/* The locals of the native variants in value-reference order: their index in the
 * local vector. */
enum {
    PLANT_L_dp1, /* Pa/s: pressure rate of chamber 1, dp1/dt (Eq. 5; Model Exchange state derivative) */
    PLANT_L_dp2, /* Pa/s: pressure rate of chamber 2, dp2/dt (Eq. 5; Model Exchange state derivative) */
    PLANT_L_spool_x, /* m: spool position state (Model Exchange): xv when omega_v > 0; with the static valve (omega_v = 0) it stays at 0 and xv is Kv sat(u) clipped to the stroke */
    PLANT_L_spool_v, /* m/s: spool velocity state (Model Exchange; 0 with the static valve) */
    PLANT_L_spool_a, /* m/s2: spool acceleration omega_v^2 (Kv sat(u) - spool_x) - 2 zeta_v omega_v spool_v (Eq. 3 with dynamics; 0 with the static valve) */
    PLANT_N_LOCALS
};

/* Model Exchange: the continuous states in order, X(index, value reference of
 * the state, value reference of its derivative). */
#define PLANT_STATES(X) \
    X(0, 2, 3) \
    X(1, 3, 4) \
    X(2, 5, 59) \
    X(3, 6, 60) \
    X(4, 61, 62) \
    X(5, 62, 63) \

#define PLANT_N_STATES 6

/* Model Exchange: the event indicators, in order. */
enum {
    PLANT_Z_stop_extended, /* x - x_max: the piston meets or leaves the extended end stop */
    PLANT_Z_stop_retracted, /* x - x_min: the piston meets or leaves the retracted end stop */
    PLANT_Z_command_high, /* u - u_max: the valve command saturates high */
    PLANT_Z_command_low, /* u + u_max: the valve command saturates low */
    PLANT_Z_spool_sign, /* the spool opening (Kv sat(u), or spool_x): the metering edges switch */
    PLANT_Z_stroke_high, /* s - lim, s = Kv u (static valve) or spool_x: the spool meets its stroke limit */
    PLANT_Z_stroke_low, /* s + lim: the spool meets its stroke limit on the other side */
    PLANT_Z_floor_p1, /* p1 - p0: chamber 1 meets the cavitation floor */
    PLANT_Z_floor_p2, /* p2 - p0: chamber 2 meets the cavitation floor */
    PLANT_Z_spring_slack, /* k_spring (x - x_spring0) + F_spring0: the tension spring goes slack */
    PLANT_N_EVENT_INDICATORS
};

/* The variables of the native variants, by value reference: X(value reference,
 * type, kind, index in the vector of that kind, states it may be set in). */
#define PLANT_NATIVE_VARIABLES(X) \
    X(0, FMU_REAL, FMU_INPUT, PLANT_IN_u, SETTABLE_INPUT) \
    X(1, FMU_REAL, FMU_INPUT, PLANT_IN_F_ext, SETTABLE_INPUT) \
    X(2, FMU_REAL, FMU_OUTPUT, PLANT_OUT_x, SETTABLE_NEVER) \
    X(3, FMU_REAL, FMU_OUTPUT, PLANT_OUT_v, SETTABLE_NEVER) \
    X(4, FMU_REAL, FMU_OUTPUT, PLANT_OUT_a, SETTABLE_NEVER) \
    X(5, FMU_REAL, FMU_OUTPUT, PLANT_OUT_p1, SETTABLE_NEVER) \
    X(6, FMU_REAL, FMU_OUTPUT, PLANT_OUT_p2, SETTABLE_NEVER) \
    X(7, FMU_REAL, FMU_OUTPUT, PLANT_OUT_pL, SETTABLE_NEVER) \
    X(8, FMU_REAL, FMU_OUTPUT, PLANT_OUT_q1, SETTABLE_NEVER) \
    X(9, FMU_REAL, FMU_OUTPUT, PLANT_OUT_q2, SETTABLE_NEVER) \
    X(10, FMU_REAL, FMU_OUTPUT, PLANT_OUT_xv, SETTABLE_NEVER) \
    X(11, FMU_REAL, FMU_OUTPUT, PLANT_OUT_F_spring, SETTABLE_NEVER) \
    X(12, FMU_REAL, FMU_OUTPUT, PLANT_OUT_x_meas, SETTABLE_NEVER) \
    X(13, FMU_REAL, FMU_OUTPUT, PLANT_OUT_p1_meas, SETTABLE_NEVER) \
    X(14, FMU_REAL, FMU_OUTPUT, PLANT_OUT_p2_meas, SETTABLE_NEVER) \
    X(15, FMU_REAL, FMU_PARAMETER, PLANT_P_m, SETTABLE_PARAMETER) \
    X(16, FMU_REAL, FMU_PARAMETER, PLANT_P_A1, SETTABLE_PARAMETER) \
    X(17, FMU_REAL, FMU_PARAMETER, PLANT_P_A2, SETTABLE_PARAMETER) \
    X(18, FMU_REAL, FMU_PARAMETER, PLANT_P_B, SETTABLE_PARAMETER) \
    X(19, FMU_REAL, FMU_PARAMETER, PLANT_P_k, SETTABLE_PARAMETER) \
    X(20, FMU_REAL, FMU_PARAMETER, PLANT_P_F_c, SETTABLE_PARAMETER) \
    X(21, FMU_REAL, FMU_PARAMETER, PLANT_P_v_c, SETTABLE_PARAMETER) \
    X(22, FMU_REAL, FMU_PARAMETER, PLANT_P_ps, SETTABLE_PARAMETER) \
    X(23, FMU_REAL, FMU_PARAMETER, PLANT_P_p0, SETTABLE_PARAMETER) \
    X(24, FMU_REAL, FMU_PARAMETER, PLANT_P_beta_e, SETTABLE_PARAMETER) \
    X(25, FMU_REAL, FMU_PARAMETER, PLANT_P_rho, SETTABLE_PARAMETER) \
    X(26, FMU_REAL, FMU_PARAMETER, PLANT_P_Ci, SETTABLE_PARAMETER) \
    X(27, FMU_REAL, FMU_PARAMETER, PLANT_P_Ce, SETTABLE_PARAMETER) \
    X(28, FMU_REAL, FMU_PARAMETER, PLANT_P_V10, SETTABLE_PARAMETER) \
    X(29, FMU_REAL, FMU_PARAMETER, PLANT_P_V20, SETTABLE_PARAMETER) \
    X(30, FMU_REAL, FMU_PARAMETER, PLANT_P_dp_lam, SETTABLE_PARAMETER) \
    X(31, FMU_REAL, FMU_PARAMETER, PLANT_P_Cd, SETTABLE_PARAMETER) \
    X(32, FMU_REAL, FMU_PARAMETER, PLANT_P_w, SETTABLE_PARAMETER) \
    X(33, FMU_REAL, FMU_PARAMETER, PLANT_P_Kv, SETTABLE_PARAMETER) \
    X(34, FMU_REAL, FMU_PARAMETER, PLANT_P_u_max, SETTABLE_PARAMETER) \
    X(35, FMU_REAL, FMU_PARAMETER, PLANT_P_xv_max, SETTABLE_PARAMETER) \
    X(36, FMU_REAL, FMU_PARAMETER, PLANT_P_omega_v, SETTABLE_PARAMETER) \
    X(37, FMU_REAL, FMU_PARAMETER, PLANT_P_zeta_v, SETTABLE_PARAMETER) \
    X(38, FMU_REAL, FMU_PARAMETER, PLANT_P_x_min, SETTABLE_PARAMETER) \
    X(39, FMU_REAL, FMU_PARAMETER, PLANT_P_x_max, SETTABLE_PARAMETER) \
    X(40, FMU_REAL, FMU_PARAMETER, PLANT_P_k_stop, SETTABLE_PARAMETER) \
    X(41, FMU_REAL, FMU_PARAMETER, PLANT_P_c_stop, SETTABLE_PARAMETER) \
    X(42, FMU_REAL, FMU_PARAMETER, PLANT_P_k_spring, SETTABLE_PARAMETER) \
    X(43, FMU_REAL, FMU_PARAMETER, PLANT_P_x_spring0, SETTABLE_PARAMETER) \
    X(44, FMU_REAL, FMU_PARAMETER, PLANT_P_F_spring0, SETTABLE_PARAMETER) \
    X(45, FMU_REAL, FMU_PARAMETER, PLANT_P_t_spring_on, SETTABLE_PARAMETER) \
    X(46, FMU_REAL, FMU_PARAMETER, PLANT_P_t_spring_off, SETTABLE_PARAMETER) \
    X(47, FMU_REAL, FMU_PARAMETER, PLANT_P_x_res, SETTABLE_PARAMETER) \
    X(48, FMU_REAL, FMU_PARAMETER, PLANT_P_x_noise, SETTABLE_PARAMETER) \
    X(49, FMU_REAL, FMU_PARAMETER, PLANT_P_p_res, SETTABLE_PARAMETER) \
    X(50, FMU_REAL, FMU_PARAMETER, PLANT_P_p_noise, SETTABLE_PARAMETER) \
    X(51, FMU_REAL, FMU_PARAMETER, PLANT_P_x0, SETTABLE_PARAMETER) \
    X(52, FMU_REAL, FMU_PARAMETER, PLANT_P_v0, SETTABLE_PARAMETER) \
    X(53, FMU_REAL, FMU_PARAMETER, PLANT_P_p1_0, SETTABLE_PARAMETER) \
    X(54, FMU_REAL, FMU_PARAMETER, PLANT_P_p2_0, SETTABLE_PARAMETER) \
    X(55, FMU_REAL, FMU_PARAMETER, PLANT_P_h_max, SETTABLE_PARAMETER) \
    X(56, FMU_INTEGER, FMU_PARAMETER, PLANT_P_seed, SETTABLE_PARAMETER) \
    X(57, FMU_REAL, FMU_PARAMETER, PLANT_P_F_st, SETTABLE_PARAMETER) \
    X(58, FMU_REAL, FMU_PARAMETER, PLANT_P_v_st, SETTABLE_PARAMETER) \
    X(59, FMU_REAL, FMU_LOCAL, PLANT_L_dp1, SETTABLE_NEVER) \
    X(60, FMU_REAL, FMU_LOCAL, PLANT_L_dp2, SETTABLE_NEVER) \
    X(61, FMU_REAL, FMU_LOCAL, PLANT_L_spool_x, SETTABLE_NEVER) \
    X(62, FMU_REAL, FMU_LOCAL, PLANT_L_spool_v, SETTABLE_NEVER) \
    X(63, FMU_REAL, FMU_LOCAL, PLANT_L_spool_a, SETTABLE_NEVER) \
    X(64, FMU_REAL, FMU_PARAMETER, PLANT_P_C_vl, SETTABLE_PARAMETER) \

#define PLANT_N_NATIVE_VARIABLES 65

#endif
