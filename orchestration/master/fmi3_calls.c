/*
 * The per-step calls of an FMI 3.0 Co-Simulation FMU in the signatures of the master's step
 * loop (loop.h: set_real, do_step, get_real over a handle), so that the loop, in C or in
 * Python, steps FMI 2.0 and FMI 3.0 FMUs alike. The handle of an FMI 3.0 component is its
 * Fmi3Calls (orchestration/master/fmi3.py fills it once per instance): the fmi3Instance and
 * the FMU's fmi3SetFloat64, fmi3DoStep and fmi3GetFloat64.
 *
 * fmi3DoStep's flags: the master instantiates without event mode and early return, so
 * eventHandlingNeeded and earlyReturn must stay false; terminateSimulation true ends the
 * run. Either makes ehss_fmi3_do_step return fmi3Discard (2, a failure to the loop) with
 * the flags kept in the struct for the master's message. No allocation, no copy.
 */
#include "fmi3_calls.h"

int ehss_fmi3_set_real(void *c, const uint32_t *vr, size_t n, const double *v) {
    Fmi3Calls *f = (Fmi3Calls *)c;
    return f->set_float64(f->instance, vr, n, v, n);
}

int ehss_fmi3_get_real(void *c, const uint32_t *vr, size_t n, double *v) {
    Fmi3Calls *f = (Fmi3Calls *)c;
    return f->get_float64(f->instance, vr, n, v, n);
}

int ehss_fmi3_do_step(void *c, double t, double h, int no_set_prior) {
    Fmi3Calls *f = (Fmi3Calls *)c;
    bool event = false, terminate = false, early = false;
    int status = f->do_step(f->instance, t, h, no_set_prior != 0, &event, &terminate, &early,
                            &f->last_successful_time);
    f->event_handling_needed = event;
    f->terminate_simulation = terminate;
    f->early_return = early;
    if (status <= 1 && (event || terminate || early)) return 2;
    return status;
}
