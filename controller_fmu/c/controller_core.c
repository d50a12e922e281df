/*
 * The controller core (controller_core.h): each function names the Python function it
 * transcribes.
 */
#include "controller_core.h"

#include <stdio.h>
#include <string.h>

#include "ehss_math.h"
#include "param_check.h"

/* A parameter of the controller by its table name (its CONTROLLER_P_* index in c->p). */
#define P(name) (c->p[CONTROLLER_P_##name])

/* ---- parameter check: the table's rules (ControllerConfig.validate) ------------------- */

PARAM_TABLE(CONTROLLER);

static const char *const INPUT_NAMES[CONTROLLER_N_INPUTS] = {"x_ref",    "dx_ref",  "ddx_ref",
                                                             "dddx_ref", "x_meas",  "v_meas",
                                                             "a_meas",   "p1_meas", "p2_meas"};

/* ConfigError(name, text): "parameter 'NAME': text"; returns the index. */
static int refuse(int index, const char *text, char *message, size_t size) {
    snprintf(message, size, "parameter '%s': %s", PARAMETER_NAMES[index], text);
    return index;
}

/* ---- estimators (estimators.py) -------------------------------------------------------- */

/* estimators.steady_state_kalman_gain: the Riccati recursion of the triple integrator to
 * its fixed point; 0 with (kx, kv, ka), or 1 when it does not converge. */
static int kalman_gain(double Ts, double jerk_psd, double r, double *gain) {
    double T = Ts;
    double F[3][3] = {{1.0, T, T * T / 2.0}, {0.0, 1.0, T}, {0.0, 0.0, 1.0}};
    double q = jerk_psd;
    double t2 = T * T, t3 = t2 * T, t4 = t3 * T, t5 = t4 * T;
    double Q[3][3] = {{q * t5 / 20.0, q * t4 / 8.0, q * t3 / 6.0},
                      {q * t4 / 8.0, q * t3 / 3.0, q * t2 / 2.0},
                      {q * t3 / 6.0, q * t2 / 2.0, q * T}};
    double P[3][3], FP[3][3], M[3][3];
    double K[3], last[3] = {0.0, 0.0, 0.0};
    memcpy(P, Q, sizeof P);
    for (int it = 0; it < CONTROLLER_KALMAN_MAX_ITER; it++) {
        /* predict: M = (F P) F^T + Q (estimators._matmul, _transpose) */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                FP[i][j] = F[i][0] * P[0][j] + F[i][1] * P[1][j] + F[i][2] * P[2][j];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                M[i][j] =
                    (FP[i][0] * F[j][0] + FP[i][1] * F[j][1] + FP[i][2] * F[j][2]) + Q[i][j];
        /* update with H = [1, 0, 0] */
        double sden = M[0][0] + r;
        for (int i = 0; i < 3; i++) K[i] = M[i][0] / sden;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) P[i][j] = M[i][j] - K[i] * M[0][j];
        int done = 1;
        for (int i = 0; i < 3; i++) {
            double d = K[i] - last[i];
            double a = K[i] < 0.0 ? -K[i] : K[i];
            if (!((d < 0.0 ? -d : d) <= CONTROLLER_KALMAN_RTOL * a)) done = 0;
        }
        if (done) {
            memcpy(gain, K, sizeof K);
            return 0;
        }
        memcpy(last, K, sizeof K);
    }
    return 1;
}

/* The estimator's part of SampledController.__init__ (build_kalman,
 * steady_state_kalman_gain): -1, or the index of the refused parameter. */
static int setup_estimator(ControllerConstants *c, char *message, size_t size) {
    char a[32], b[32], d[32], text[256];
    if (c->estimator == CONTROLLER_ESTIMATOR_MEASURED) return -1;
    if (!(P(est_x_res) > 0.0 || P(est_x_noise) > 0.0)) {
        format_repr(P(est_x_res), a, sizeof a);
        format_repr(P(est_x_noise), b, sizeof b);
        snprintf(text, sizeof text,
                 "est_x_res or est_x_noise must be > 0 for estimator %d, "
                 "got %s, %s",
                 c->estimator, a, b);
        return refuse(CONTROLLER_P_est_x_res, text, message, size);
    }
    /* estimators.measurement_variance */
    double r = P(est_x_res) * P(est_x_res) / 12.0 + P(est_x_noise) * P(est_x_noise);
    if (!(r > 0.0)) { /* both so small that their squares underflow */
        format_repr(r, d, sizeof d);
        snprintf(text, sizeof text,
                 "the measurement variance est_x_res^2/12 + "
                 "est_x_noise^2 must be > 0 for estimator %d, got %s m^2",
                 c->estimator, d);
        return refuse(CONTROLLER_P_est_x_res, text, message, size);
    }
    double gain[3];
    int diverged = kalman_gain(P(Ts), P(est_jerk_psd), r, gain);
    if (diverged || !(gain[0] > 0.0 && gain[1] > 0.0 && gain[2] > 0.0)) {
        /* no fixed point in double precision, or the process noise underflows (Q = 0) */
        format_repr(P(Ts), a, sizeof a);
        format_repr(P(est_jerk_psd), b, sizeof b);
        format_repr(r, d, sizeof d);
        snprintf(text, sizeof text,
                 "the Kalman gain %s for Ts = %s s, est_jerk_psd = %s "
                 "m^2/s^5 and a measurement variance of %s m^2",
                 diverged ? "does not converge" : "vanishes", a, b, d);
        return refuse(CONTROLLER_P_est_jerk_psd, text, message, size);
    }
    c->kx = gain[0];
    c->kv = gain[1];
    c->ka = gain[2];
    c->half_ts2 = 0.5 * P(Ts) * P(Ts);
    return -1;
}

/* The law's part of SampledController.__init__ (SlidingModeController.__init__,
 * PidController.__init__): -1, or the index of the refused parameter. */
static int setup_law(ControllerConstants *c, char *message, size_t size) {
    char text[256], v[32], lo[32], hi[32];
    if (c->algorithm == CONTROLLER_ALGORITHM_PID) {
        c->d_den = P(Tf) + P(Ts);
        return -1;
    }
    for (int i = 0; i < 4; i++) {
        double x0 = c->p[CONTROLLER_P_phi1_0 + i];
        double low = c->p[CONTROLLER_P_phi1_min + i], high = c->p[CONTROLLER_P_phi1_max + i];
        if (!(low <= x0 && x0 <= high)) {
            format_repr(x0, v, sizeof v);
            format_repr(low, lo, sizeof lo);
            format_repr(high, hi, sizeof hi);
            snprintf(text, sizeof text,
                     "initial estimate %s outside [phi%d_min, phi%d_max] = "
                     "[%s, %s]",
                     v, i + 1, i + 1, lo, hi);
            return refuse(CONTROLLER_P_phi1_0 + i, text, message, size);
        }
    }
    return -1;
}

int controller_has_law(int algorithm) {
    return algorithm == CONTROLLER_ALGORITHM_ASMC || algorithm == CONTROLLER_ALGORITHM_SMC ||
           algorithm == CONTROLLER_ALGORITHM_PID;
}

int controller_has_estimator(int estimator) {
    return estimator == CONTROLLER_ESTIMATOR_MEASURED ||
           estimator == CONTROLLER_ESTIMATOR_KALMAN ||
           estimator == CONTROLLER_ESTIMATOR_PRESSURES;
}

/* The refusal of parameter index naming a law or an estimator (what) the core lacks. */
static int not_implemented(int index, const char *what, int number, char *message,
                           size_t size) {
    char reason[160];
    snprintf(reason, sizeof reason,
             "%s %d is not implemented in the C core (controller_fmu/c/controller_core.c)",
             what, number);
    return refuse(index, reason, message, size);
}

int controller_setup(ControllerConstants *c, const double *params, char *message, size_t size) {
    char reason[400];
    memset(c, 0, sizeof *c);
    int bad = param_check(&TABLE, params, reason, sizeof reason);
    if (bad >= 0) return refuse(bad, reason, message, size);
    memcpy(c->p, params, sizeof c->p);
    c->algorithm = (int)P(algorithm);
    c->estimator = (int)P(estimator);
    if (!controller_has_law(c->algorithm)) {
        return not_implemented(CONTROLLER_P_algorithm, "law", c->algorithm, message, size);
    }
    if (!controller_has_estimator(c->estimator)) {
        return not_implemented(CONTROLLER_P_estimator, "estimator", c->estimator, message,
                               size);
    }
    c->dac_bits = (int)P(dac_bits);
    /* Actuator.__init__: 2 u_max / 2^N, 2^N - 1 (exact: N <= 32) */
    double codes = (double)(1ULL << c->dac_bits);
    c->lsb = c->dac_bits ? 2.0 * P(u_max) / codes : 0.0;
    c->top_code = codes - 1.0;
    bad = setup_estimator(c, message, size);
    if (bad >= 0) return bad;
    return setup_law(c, message, size);
}

/* FullStateEstimator.update, KalmanDifferentiator.update, PressureEstimator.update. */
static inline void estimate(const ControllerConstants *c, ControllerState *s,
                            const double *in) {
    double x_meas = in[CONTROLLER_IN_x_meas];
    if (c->estimator == CONTROLLER_ESTIMATOR_MEASURED) {
        s->x1 = x_meas;
        s->x2 = in[CONTROLLER_IN_v_meas];
        s->x3 = in[CONTROLLER_IN_a_meas];
        return;
    }
    if (s->kalman_started == 0.0) {
        s->kalman_x1 = x_meas;
        s->kalman_x2 = 0.0;
        s->kalman_x3 = 0.0;
        s->kalman_started = 1.0;
    } else {
        double T = P(Ts);
        double a = s->kalman_x3;
        double v = s->kalman_x2 + T * a;
        double x = s->kalman_x1 + T * s->kalman_x2 + c->half_ts2 * a;
        double innov = x_meas - x;
        s->kalman_x1 = x + c->kx * innov;
        s->kalman_x2 = v + c->kv * innov;
        s->kalman_x3 = a + c->ka * innov;
    }
    s->x1 = s->kalman_x1;
    s->x2 = s->kalman_x2;
    if (c->estimator == CONTROLLER_ESTIMATOR_KALMAN) {
        s->x3 = s->kalman_x3;
    } else { /* Eq. (1) with F_L = 0 and k = 0 (build_pressures) */
        s->x3 = (P(A1_nom) * in[CONTROLLER_IN_p1_meas] - P(A2_nom) * in[CONTROLLER_IN_p2_meas] -
                 0.0 * s->x1 - P(B_nom) * s->x2) /
                P(m_nom);
    }
}

/* ---- output stage (actuation.Actuator.apply) ------------------------------------------ */

static inline double actuate(const ControllerConstants *c, int *saturated, double u) {
    double u_max = P(u_max);
    if (u > u_max) {
        u = u_max;
        *saturated = 1;
    } else if (u < -u_max) {
        u = -u_max;
        *saturated = 1;
    } else {
        *saturated = 0;
    }
    if (c->dac_bits) {
        double code = ehss_floor((u + u_max) / c->lsb + 0.5);
        if (code > c->top_code) code = c->top_code;
        u = -u_max + code * c->lsb;
    }
    return u;
}

/* ---- laws (sliding_mode.py, pid.py) --------------------------------------------------- */

/* sliding_mode.switching_term: Eq. (28) with the signs of Eq. (18). */
static inline double switching_term(double s, double k_s, double eta, double sigma) {
    if (s > sigma) return -eta - k_s * s;
    if (s < -sigma) return eta - k_s * s;
    if (sigma > 0.0) return -eta * s / sigma;
    return 0.0;
}

static inline double project(double p, double lo, double hi) {
    return p < lo ? lo : (p > hi ? hi : p);
}

/* SlidingModeController.sample: the six steps of one sample. */
static inline void sliding_mode(const ControllerConstants *c, ControllerState *s,
                                int *saturated, const double *in, int adaptive) {
    double *phi = s->phi;
    double x1 = s->x1, x2 = s->x2, x3 = s->x3;
    double e1 = x1 - in[CONTROLLER_IN_x_ref];
    double e2 = x2 - in[CONTROLLER_IN_dx_ref];
    double e3 = x3 - in[CONTROLLER_IN_ddx_ref];
    double sv = P(c1) * e1 + P(c2) * e2 + e3;
    double w4 = in[CONTROLLER_IN_dddx_ref] - P(c1) * e2 - P(c2) * e3;
    double u_eq = phi[0] * x1 + phi[1] * x2 + phi[2] * x3 + phi[3] * w4;
    double u_sw = switching_term(sv, P(k_s), P(eta), P(sigma));
    double u = actuate(c, saturated, u_eq + u_sw);
    if (adaptive) {
        double ts_s = P(Ts) * sv;
        phi[0] = project(phi[0] - ts_s * P(gamma1) * x1, P(phi1_min), P(phi1_max));
        phi[1] = project(phi[1] - ts_s * P(gamma2) * x2, P(phi2_min), P(phi2_max));
        phi[2] = project(phi[2] - ts_s * P(gamma3) * x3, P(phi3_min), P(phi3_max));
        phi[3] = project(phi[3] - ts_s * P(gamma4) * w4, P(phi4_min), P(phi4_max));
    }
    s->e = e1;
    s->s = sv;
    s->u = u;
}

/* PidController.sample. */
static inline void pid(const ControllerConstants *c, ControllerState *s, int *saturated,
                       const double *in) {
    double err = in[CONTROLLER_IN_x_ref] - in[CONTROLLER_IN_x_meas];
    if (s->pid_started == 0.0) {
        s->e_prev = err;
        s->pid_started = 1.0;
    }
    double d = (P(Tf) * s->derivative + P(Kd) * (err - s->e_prev)) / c->d_den;
    double i = s->integral;
    double u_raw = P(Kp) * err + i + d + P(Kff) * in[CONTROLLER_IN_dx_ref];
    double u = actuate(c, saturated, u_raw);
    if (!(*saturated && err * u_raw > 0.0)) s->integral = i + P(Ki) * P(Ts) * err;
    s->derivative = d;
    s->e_prev = err;
    s->e = -err;
    s->u = u;
}

/* ---- the sampled controller (controller.SampledController) ---------------------------- */

void controller_outputs(const Controller *k, double *out) {
    const ControllerState *s = &k->st;
    out[CONTROLLER_OUT_u] = s->u;
    out[CONTROLLER_OUT_e] = s->e;
    out[CONTROLLER_OUT_s] = s->s;
    out[CONTROLLER_OUT_phi1_hat] = s->phi[0];
    out[CONTROLLER_OUT_phi2_hat] = s->phi[1];
    out[CONTROLLER_OUT_phi3_hat] = s->phi[2];
    out[CONTROLLER_OUT_phi4_hat] = s->phi[3];
    out[CONTROLLER_OUT_v_est] = s->x2;
    out[CONTROLLER_OUT_a_est] = s->x3;
}

void controller_start(Controller *k, const ControllerConstants *c, double *out) {
    memset(k, 0, sizeof *k);
    k->c = *c;
    for (int i = 0; i < 4; i++) k->st.phi[i] = c->p[CONTROLLER_P_phi1_0 + i];
    k->step_size = ehss_from_bits(0x7ff8000000000000ULL); /* NaN: equal to no step */
    controller_outputs(k, out);
}

/* sampling.samples_in_step: n with step_size = n Ts (within STEP_TOLERANCE Ts), or 0. */
static int64_t samples_in_step(double step_size, double Ts) {
    double ratio = step_size / Ts;
    if (!(ratio - ratio == 0.0) || ratio > 1e15) return 0;
    double n = ehss_round_half_even(ratio);
    double gap = step_size - n * Ts;
    if (n < 1.0 || (gap < 0.0 ? -gap : gap) > CONTROLLER_STEP_TOLERANCE * Ts) return 0;
    return (int64_t)n;
}

int controller_step(Controller *k, double step_size, const double *in, double *out,
                    char *message, size_t size) {
    const ControllerConstants *c = &k->c;
    char a[32], b[32];
    int64_t n = k->n_samples;
    if (step_size != k->step_size) {
        n = samples_in_step(step_size, P(Ts));
        if (n == 0) {
            format_repr(step_size, a, sizeof a);
            format_repr(P(Ts), b, sizeof b);
            snprintf(message, size,
                     "communication step %s s is not a whole multiple of the "
                     "controller sample time Ts = %s s",
                     a, b);
            return CONTROLLER_CONTROLLER_ERROR_STEP_SIZE;
        }
        k->step_size = step_size;
        k->n_samples = n;
    }
    double total = 0.0;
    for (int i = 0; i < CONTROLLER_N_INPUTS; i++) total += in[i];
    if (!(total - total == 0.0)) {
        for (int i = 0; i < CONTROLLER_N_INPUTS; i++) {
            if (!(in[i] - in[i] == 0.0)) {
                format_repr(in[i], a, sizeof a);
                snprintf(message, size, "input %s is not finite: %s", INPUT_NAMES[i], a);
                return CONTROLLER_CONTROLLER_ERROR_NON_FINITE_INPUT;
            }
        }
    }
    ControllerState s = k->st;
    int saturated = k->saturated;
    for (int64_t j = 0; j < n; j++) {
        estimate(c, &s, in);
        if (c->algorithm == CONTROLLER_ALGORITHM_PID) {
            pid(c, &s, &saturated, in);
        } else {
            sliding_mode(c, &s, &saturated, in, c->algorithm == CONTROLLER_ALGORITHM_ASMC);
        }
    }
    if (!(s.u - s.u == 0.0)) {
        format_repr(s.u, a, sizeof a);
        snprintf(message, size,
                 "internal error: the valve command is not finite (%s): an "
                 "overflow of finite inputs",
                 a);
        return CONTROLLER_CONTROLLER_ERROR_INTERNAL;
    }
    k->st = s;
    k->saturated = saturated;
    controller_outputs(k, out);
    return CONTROLLER_CONTROLLER_ERROR_NONE;
}
