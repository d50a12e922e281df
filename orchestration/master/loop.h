/*
 * The co-simulation step loop in C (loop.c): its types and its one entry, ehss_run_steps.
 * Two callers: the master (native_loop.py loads loop.c as a library and fills these
 * structs through ctypes) and the project's C host (orchestration/apps/ssp/chost, compiled
 * with loop.c). The FMI functions are called through the FMI 2.0 signatures written with
 * fixed-size types (fmi2Status and fmi2Boolean are int, fmi2ValueReference is a 32-bit
 * unsigned int on every platform the FMUs support).
 */
#ifndef EHSS_LOOP_H
#define EHSS_LOOP_H

#include <stddef.h>
#include <stdint.h>

typedef int (*ehss_set_real_fn)(void *c, const uint32_t *vr, size_t n, const double *v);
typedef int (*ehss_get_real_fn)(void *c, const uint32_t *vr, size_t n, double *v);
typedef int (*ehss_do_step_fn)(void *c, double t, double h, int no_set_prior);

/* One component's per-step work (fmi.ComponentStep, resolved to C types). */
typedef struct {
    void *handle;
    ehss_set_real_fn set_real;
    ehss_do_step_fn do_step;
    ehss_get_real_fn get_real;
    const uint32_t *in_vrs;
    size_t n_in;
    int64_t in_col;
    const uint32_t *out_vrs;
    size_t n_out;
    int64_t out_col;
    const int64_t *links; /* n_links pairs (input cell, source cell): a source cell of
                           * n_cols or more is in the next row (a source that has already
                           * stepped, Gauss-Seidel) */
    int64_t n_links;
} EhssComponent;

/* Where the loop stopped: step index k, component index, call (0 fmi2SetReal,
 * 1 fmi2DoStep, 2 fmi2GetReal) and the status returned. */
typedef struct {
    int64_t k;
    int32_t component;
    int32_t call;
    int32_t status;
} EhssFailure;

/* Nanoseconds spent inside fmi2DoStep and inside the other FMI calls. */
typedef struct {
    int64_t do_step_ns;
    int64_t other_ns;
} EhssProfile;

/* Steps k_start .. k_end - 1 of comps[0 .. n_comps) over record (rows of n_cols doubles,
 * row k at record + k n_cols; row k + 1 must exist) with times[k] = t_k and the step
 * size step [s], Gauss-Seidel or (jacobi != 0) Jacobi. Returns how many steps completed:
 * fewer when a call returned a status worse than fmi2Warning (then *failure says where).
 * profile: NULL, or the time inside the FMI calls is added to it. */
int64_t ehss_run_steps(const EhssComponent *comps, int32_t n_comps, double *record,
                       int64_t n_cols, const double *times, int64_t k_start, int64_t k_end,
                       double step, int32_t jacobi, EhssFailure *failure, EhssProfile *profile);

#endif
