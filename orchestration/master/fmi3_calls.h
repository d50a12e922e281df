/*
 * The per-step calls of an FMI 3.0 Co-Simulation FMU in the step loop's FMI 2.0 signatures
 * (loop.h), over a handle that is the component's Fmi3Calls (fmi3_calls.c). Two users, as
 * of loop.c: the master (orchestration/master/fmi3.py compiles fmi3_calls.c and fills the
 * struct through ctypes) and the project's C host (orchestration/apps/ssp/chost, compiled
 * with it).
 */
#ifndef EHSS_FMI3_CALLS_H
#define EHSS_FMI3_CALLS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef int (*fmi3_set_float64_fn)(void *instance, const uint32_t *vr, size_t n_vr,
                                   const double *values, size_t n_values);
typedef int (*fmi3_get_float64_fn)(void *instance, const uint32_t *vr, size_t n_vr,
                                   double *values, size_t n_values);
typedef int (*fmi3_do_step_fn)(void *instance, double t, double h, bool no_set_prior,
                               bool *event_handling_needed, bool *terminate_simulation,
                               bool *early_return, double *last_successful_time);

typedef struct {
    void *instance;
    fmi3_set_float64_fn set_float64;
    fmi3_do_step_fn do_step;
    fmi3_get_float64_fn get_float64;
    double last_successful_time;
    int32_t event_handling_needed;
    int32_t terminate_simulation;
    int32_t early_return;
} Fmi3Calls;

/* fmi3SetFloat64, fmi3GetFloat64 (nValues = nValueReferences: scalars) and fmi3DoStep of
 * the Fmi3Calls c, in the signatures of ehss_set_real_fn, ehss_get_real_fn and
 * ehss_do_step_fn. */
int ehss_fmi3_set_real(void *c, const uint32_t *vr, size_t n, const double *v);
int ehss_fmi3_get_real(void *c, const uint32_t *vr, size_t n, double *v);
int ehss_fmi3_do_step(void *c, double t, double h, int no_set_prior);

#endif
