/*
 * The co-simulation step loop in C (native_loop.py beside it compiles and loads it): the
 * same calls, in the same order, as the Python loop of algorithm.py (_PythonLoop), without
 * a Python-level call per FMI function. Per step and component: copy the
 * connections cell to cell within the record row, fmi2SetReal of the input block of row
 * k, fmi2DoStep(t_k, h, noSetPrior = fmi2True), fmi2GetReal into the output block of
 * row k + 1. Gauss-Seidel does this component by component; Jacobi sets every component
 * first, then steps all, then gets all.
 *
 * A status worse than fmi2Warning stops the loop: the step, component and call are
 * written to *failure and the number of steps completed is returned. Its types and entry:
 * loop.h.
 */
#if !defined(_WIN32) && !defined(_POSIX_C_SOURCE)
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#endif
#include "loop.h"

/* A monotonic clock [ns] for the profiled runs: clock_gettime, QueryPerformanceCounter on
 * win64 (the C host's build). */
#if defined(_WIN32)
#include <windows.h>
static inline int64_t now_ns(void) {
    LARGE_INTEGER count, frequency;
    QueryPerformanceCounter(&count);
    QueryPerformanceFrequency(&frequency);
    return (int64_t)((double)count.QuadPart * (1e9 / (double)frequency.QuadPart));
}
#else
#include <time.h>
static inline int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}
#endif

#define FAIL(comp_index, call_id, st)                                                          \
    do {                                                                                       \
        failure->k = k;                                                                        \
        failure->component = (int32_t)(comp_index);                                            \
        failure->call = (call_id);                                                             \
        failure->status = (st);                                                                \
        return k - k_start;                                                                    \
    } while (0)

/* Timed call: `expr` assigned to status, its duration added to profile->field. */
#define CALL(field, expr)                                                                      \
    do {                                                                                       \
        if (profile != NULL) {                                                                 \
            int64_t t0_ = now_ns();                                                            \
            status = (expr);                                                                   \
            profile->field += now_ns() - t0_;                                                  \
        } else {                                                                               \
            status = (expr);                                                                   \
        }                                                                                      \
    } while (0)

static inline void copy_links(const EhssComponent *c, double *row) {
    for (int64_t i = 0; i < c->n_links; i++) row[c->links[2 * i]] = row[c->links[2 * i + 1]];
}

/* The connections into c, then fmi2SetReal of its input block of row (if it has inputs). */
static inline int set_inputs(const EhssComponent *c, double *row, EhssProfile *profile) {
    int status = 0;
    copy_links(c, row);
    if (c->n_in > 0)
        CALL(other_ns, c->set_real(c->handle, c->in_vrs, c->n_in, row + c->in_col));
    return status;
}

static inline int do_step(const EhssComponent *c, double t, double step, EhssProfile *profile) {
    int status;
    CALL(do_step_ns, c->do_step(c->handle, t, step, 1));
    return status;
}

/* fmi2GetReal of c's outputs into its output block of row_next. */
static inline int get_outputs(const EhssComponent *c, double *row_next, EhssProfile *profile) {
    int status;
    CALL(other_ns, c->get_real(c->handle, c->out_vrs, c->n_out, row_next + c->out_col));
    return status;
}

/* Steps k_start .. k_end - 1 (times[k] = t_k); returns how many completed. */
int64_t ehss_run_steps(const EhssComponent *comps, int32_t n_comps, double *record,
                       int64_t n_cols, const double *times, int64_t k_start, int64_t k_end,
                       double step, int32_t jacobi, EhssFailure *failure,
                       EhssProfile *profile) {
    int status;
    for (int64_t k = k_start; k < k_end; k++) {
        double t = times[k];
        double *row = record + k * n_cols;
        double *row_next = row + n_cols;
        if (jacobi) {
            for (int32_t j = 0; j < n_comps; j++)
                if ((status = set_inputs(&comps[j], row, profile)) > 1) FAIL(j, 0, status);
            for (int32_t j = 0; j < n_comps; j++)
                if ((status = do_step(&comps[j], t, step, profile)) > 1) FAIL(j, 1, status);
            for (int32_t j = 0; j < n_comps; j++)
                if ((status = get_outputs(&comps[j], row_next, profile)) > 1)
                    FAIL(j, 2, status);
        } else {
            for (int32_t j = 0; j < n_comps; j++) {
                if ((status = set_inputs(&comps[j], row, profile)) > 1) FAIL(j, 0, status);
                if ((status = do_step(&comps[j], t, step, profile)) > 1) FAIL(j, 1, status);
                if ((status = get_outputs(&comps[j], row_next, profile)) > 1)
                    FAIL(j, 2, status);
            }
        }
    }
    return k_end - k_start;
}

/* No-op FMI functions, for measuring the loop's own cost (benchmarks/bench_master.py). */
int ehss_noop_set_real(void *c, const uint32_t *vr, size_t n, const double *v) {
    (void)c;
    (void)vr;
    (void)n;
    (void)v;
    return 0;
}

int ehss_noop_get_real(void *c, const uint32_t *vr, size_t n, double *v) {
    (void)c;
    (void)vr;
    (void)n;
    (void)v;
    return 0;
}

int ehss_noop_do_step(void *c, double t, double h, int no_set_prior) {
    (void)c;
    (void)t;
    (void)h;
    (void)no_set_prior;
    return 0;
}
