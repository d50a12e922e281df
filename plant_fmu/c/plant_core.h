/*
 * The plant core: right-hand side, RK4 with its substep rule, parameter check and sensor
 * model of EhssPlant, transcribed from plant_fmu/physics.py, plant_fmu/sensors.py and the
 * table's accept rules (plant_fmu/variables.toml, checked by fmu_common/c/param_check.c),
 * operation for operation and in the same order, so that the results equal the Python
 * reference to the last bit (tests/test_plant_core.py). docs/plant.md, "Numerics, exactly",
 * specifies both.
 *
 * One core serves the native FMU (plant_fmu/c/model.c) and the pythonfmu FMU (through the
 * CPython extension plant_fmu/c/py_core.c). Standard C99 and libm only; no FMI, no Python.
 * Compile without fast-math and with -ffp-contract=off (no fused multiply-add).
 */
#ifndef EHSS_PLANT_CORE_H
#define EHSS_PLANT_CORE_H

#include <stddef.h>
#include <stdint.h>

#include "plant_variables.h"

/* RK4's stability bound used on the real axis, and the cap of the substep count
 * (physics.RK4_STABLE_HL, physics.MAX_SUBSTEPS). */
#define PLANT_RK4_STABLE_HL 2.0
#define PLANT_MAX_SUBSTEPS 10000

/* One parameter set: every parameter by its PLANT_P_* index (p; plant_core.c reads them as
 * P(name)) and the derived constants of physics.make_rhs and HydraulicPlant.__init__, SI. */
typedef struct {
    double p[PLANT_N_PARAMETERS];
    double m_inv, vc_inv, vst_inv, sq_lam, lam_inv, kq, xv_lim, w2, two_zw, kq_g, leak_sum, eps;
    double derived[PLANT_N_DERIVED]; /* plant_derived: x_margin, p_max bound the state */
    int spool_dynamic;
} PlantConstants;

/* random.Random(seed): the MT19937 state and the cached second Box-Muller value. */
typedef struct {
    uint32_t mt[624];
    int index;
    int has_gauss_next;
    double gauss_next;
} PlantRandom;

/* One plant: constants, state [x, v, p1, p2, xv, vxv] at time t with the last inputs,
 * the substep count cache, the sensors' generator and last measurements. Plain data: a
 * copy is a complete FMU state. */
typedef struct {
    PlantConstants c;
    double t, x, v, p1, p2, xv, vxv, u, F_ext;
    double h_cached;
    int n_cached;
    int last_substeps;
    PlantRandom rng;
    double x_meas, p1_meas, p2_meas;
} Plant;

/* The quantities the plant derives from params[PLANT_N_PARAMETERS] into
 * derived[PLANT_N_DERIVED], in the table's order (PLANT_D_* - PLANT_N_PARAMETERS):
 * h_stable, v_max, F_max, x_margin, F_hold, p_max (parameters.derived_quantities). */
void plant_derived(const double *params, double *derived);

/* The index of the first parameter of params[PLANT_N_PARAMETERS] the table's rules refuse,
 * with "parameter 'NAME': must be > 0, got 0.0" in message; -1 if all are accepted
 * (PlantParameters.validate). */
int plant_check(const double *params, char *message, size_t size);

/* A plant with the (accepted) parameters params at time t0: state x0, v0, p1_0, p2_0,
 * spool at rest, inputs 0, generator seeded, first measurement taken; the outputs
 * (PLANT_OUT_* order) written into out (HydraulicPlant.reset, SensorModel.sample). */
void plant_start(Plant *p, const double *params, double t0, double *out);

/* One step from t over h with u (V) and F_ext (N) held: RK4, then a new measurement; the
 * outputs at t + h into out. Returns 0, or the plant_error code with the reason in message
 * and the plant unchanged: PLANT_PLANT_ERROR_NON_FINITE for a NaN/inf input or result or a
 * step size that is not finite and > 0, PLANT_PLANT_ERROR_OUT_OF_RANGE for a result
 * outside the physical range (HydraulicPlant.advance, physics.range_problem). */
int plant_step(Plant *p, double t, double h, double u, double F_ext, double *out, char *message,
               size_t size);

/* The outputs at the current state and the last measurement, without a new one
 * (HydraulicPlant._refresh; after restoring a state). */
void plant_outputs(const Plant *p, double *out);

/* The locals (PLANT_L_* order) at the plant's state after a Co-Simulation step: the
 * pressure rates of the end-of-step evaluation and the spool's states (0 with the static
 * valve) and acceleration. */
void plant_locals(const Plant *p, double *locals);

/* ---- Model Exchange: the continuous-time model of HydraulicPlant.derivatives ---------- */
/* The state vector y = [x, v, p1, p2, spool_x, spool_v] (m, m/s, Pa, Pa, m, m/s) and
 * dy/dt = HydraulicPlant.derivatives, except that der(spool_x) = spool_v also with the
 * static valve (omega_v = 0): there the spool states are inert (der(spool_v) = 0, both start
 * at 0 and stay there) and the orifices see clip(Kv sat(u)). */

/* The plant at time t, state y and inputs u (V), F_ext (N): sets its fields, the outputs
 * (PLANT_OUT_* order), the locals (PLANT_L_*) and, if dy != NULL, dy/dt. Returns 0, or
 * PLANT_PLANT_ERROR_NON_FINITE with the reason for a NaN/inf input. */
int plant_me_evaluate(Plant *p, double t, const double *y, double u, double F_ext, double *out,
                      double *locals, double *dy, char *message, size_t size);

/* 1 with the reason if the parameters ask for what Model Exchange cannot give: the sensor
 * model (resolution and noise are sampled per Co-Simulation step), else 0. */
int plant_me_refused(const double *params, char *message, size_t size);

/* The event indicators (PLANT_Z_* order) at state y with the command u (V). */
void plant_event_indicators(const Plant *p, const double *y, double u, double *z);

/* The next time event after t (the spring switching on or off): 1 with *next, or 0. */
int plant_next_time_event(const Plant *p, double t, double *next);

/* The states' nominal magnitudes from the parameters: the stroke, v_max, ps - p0, the
 * spool stroke and stroke times max(omega_v, 1 rad/s). */
void plant_nominals(const double *params, double *nominal);

/* The checks of an accepted state y at t (finite, inside its physical range: the rules of
 * plant_step): 0, or the plant_error code with the reason. */
int plant_state_problem(const Plant *p, double t, const double *y, char *message, size_t size);

/* Exact partial derivatives by forward mode through the right-hand side at time t, state y
 * and inputs u, F_ext, along seed = (dy[0 .. 6), du, dF_ext): the tangents of dy/dt
 * (d_dy[6]), of the outputs (d_out, PLANT_OUT_* order) and of the locals (d_locals). At a
 * switch of the model (an end stop, the laminar transition, a saturation) the one-sided
 * derivative of the branch the model takes there. */
void plant_directional(const Plant *p, double t, const double *y, double u, double F_ext,
                       const double *seed, double *d_dy, double *d_out, double *d_locals);

#endif
