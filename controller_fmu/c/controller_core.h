/*
 * The controller core: estimators, control laws (ASMC, SMC, PID), D/A output stage,
 * sampling and parameter check of EhssController, transcribed from the Python law modules
 * (controller_fmu/controller.py, estimators.py, sliding_mode.py, pid.py, actuation.py,
 * sampling.py) operation for operation and in the same order, so that the results equal
 * the Python reference to the last bit (tests/test_controller_core.py). The variables
 * (parameter vector, input and output order, codes) come from the generated
 * controller_variables.h (controller_fmu/variables.toml).
 *
 * One core serves the native FMU (controller_fmu/c/model.c) and the pythonfmu FMU (through
 * the CPython extension controller_fmu/c/py_core.c). Standard C99 only, no libm function:
 * every operation is +, -, *, / or a comparison, plus the exact floor of ehss_math.h, so
 * the results are the same bits on every IEEE-754 platform. Compile without fast-math and
 * with -ffp-contract=off (no fused multiply-add).
 */
#ifndef EHSS_CONTROLLER_CORE_H
#define EHSS_CONTROLLER_CORE_H

#include <stddef.h>
#include <stdint.h>

#include "controller_variables.h"

/* sampling.STEP_TOLERANCE: relative tolerance (of Ts) of a whole multiple of Ts. */
#define CONTROLLER_STEP_TOLERANCE 1e-6
/* estimators.steady_state_kalman_gain: iteration cap and convergence tolerance. */
#define CONTROLLER_KALMAN_MAX_ITER 200000
#define CONTROLLER_KALMAN_RTOL 1e-13

/* One parameter set: every parameter by its CONTROLLER_P_* index and the constants derived
 * at construction (Actuator, KalmanDifferentiator, PidController), SI units. */
typedef struct {
    double p[CONTROLLER_N_PARAMETERS];
    int algorithm, estimator, dac_bits;
    double lsb, top_code;        /* Actuator: D/A step [V] and highest code */
    double kx, kv, ka, half_ts2; /* KalmanDifferentiator: gain (K_x, K_v [1/s], K_a
                                  * [1/s^2]) and 0.5 Ts^2 [s^2] */
    double d_den;                /* PidController: Tf + Ts [s] */
} ControllerConstants;

/* The state that evolves between samples, in the order of the Python objects'
 * get_state (SampledController.get_state: estimator, law, outputs). */
typedef struct {
    /* estimator: KalmanDifferentiator (started, x1, x2, x3), then the estimates x1, x2,
     * x3 the law reads (FullStateEstimator's, KalmanDifferentiator's or
     * PressureEstimator's) */
    double kalman_started, kalman_x1, kalman_x2, kalman_x3;
    double x1, x2, x3;
    /* SlidingModeController: phi1..phi4 (PidController: the estimates it reports) */
    double phi[4];
    /* PidController: integral [V], derivative [V], e_prev [m], started (0 or 1) */
    double integral, derivative, e_prev, pid_started;
    /* the law's outputs e [m], s [m/s^2], u [V] */
    double e, s, u;
} ControllerState;

/* One controller: constants, state, the samples of the last valid communication step
 * (SampledController._samples_for) and the D/A's saturation flag. Plain data: a copy is a
 * complete FMU state. */
typedef struct {
    ControllerConstants c;
    ControllerState st;
    double step_size; /* NaN: none yet */
    int64_t n_samples;
    int saturated; /* Actuator.saturated: the last apply clipped its argument */
} Controller;

/* 1 when the core implements the law (the algorithm code) or the estimator, else 0: a law
 * or estimator registered in the table (controller_fmu/variables.toml) runs in the Python
 * reference until it is added here too (docs/controller.md, "Adding a control law"). */
int controller_has_law(int algorithm);
int controller_has_estimator(int estimator);

/* The index of the first parameter of params[CONTROLLER_N_PARAMETERS] refused, with the
 * message ("parameter 'NAME': must be > 0, got 0.0") in message; -1 if every value is
 * accepted. Checks, in SampledController's order: the table's rules
 * (ControllerConfig.validate), a law and estimator this core implements, the estimator's
 * (build_kalman, steady_state_kalman_gain), the law's (SlidingModeController: phi*_0 within the
 * bounds; PidController: Tf >= 0). A Kalman iteration that does not converge is refused too
 * (RuntimeError in Python). Fills *c with the derived constants when every value is accepted.
 */
int controller_setup(ControllerConstants *c, const double *params, char *message, size_t size);

/* A controller with the accepted constants c: state as after SampledController.__init__
 * (estimates at phi*_0, filters not started), outputs (CONTROLLER_OUT_* order) into out. */
void controller_start(Controller *k, const ControllerConstants *c, double *out);

/* One communication step of step_size [s] with the inputs in[CONTROLLER_N_INPUTS] held:
 * n = step_size / Ts samples of estimator, then law (SampledController.exchange); outputs
 * into out. Returns CONTROLLER_CONTROLLER_ERROR_NONE, or the error code with the reason
 * in message and nothing changed: STEP_SIZE (not a whole multiple of Ts), NON_FINITE_INPUT
 * (NaN/inf input) or INTERNAL (a non-finite command from finite inputs, an overflow). */
int controller_step(Controller *k, double step_size, const double *in, double *out,
                    char *message, size_t size);

/* The outputs of the current state (SampledController after reset or set_state). */
void controller_outputs(const Controller *k, double *out);

#endif
