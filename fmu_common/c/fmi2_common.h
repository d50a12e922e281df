/*
 * What the two FMI 2.0 Co-Simulation layers of the project share: the native FMUs' API
 * (fmu_common/c/fmi2_functions.c, over a model's hooks) and the pythonfmu FMUs' status
 * shim (fmu_common/c/pythonfmu_shim.c, over pythonfmu's library). One copy of
 *
 * - the part of an instance both keep (Fmi2Common: the FMI state bit, the clock, the host's
 *   logger and the instance name), the first member of each layer's instance struct, so
 *   that an fmi2Component of either layer is also an Fmi2Common;
 * - logging through the host's logger, fmi2Error with a logged reason (fmi2_fail) and the
 *   escalation of a status to the error or fatal state;
 * - the call-sequence test every function opens with (fmi2_allowed, FMI2_CHECK_STATE: the
 *   state against the function's mask of fmi2_states.h) and the argument test of
 *   fmi2DoStep (fmi2_step_allowed);
 * - the refusals of a value reference (no such variable, not settable now);
 * - the FMI functions that do the same in both (fmi2_common.c): the five status getters,
 *   fmi2CancelStep, the Boolean and String getters and setters (the FMUs have no such
 *   variable) and the two functions the model descriptions do not claim
 *   (fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives).
 *
 * The tests on the hot path (fmi2_allowed, fmi2_step_allowed) are inline here; only their
 * refusals are calls into fmi2_common.c.
 */
#ifndef EHSS_FMI2_COMMON_H
#define EHSS_FMI2_COMMON_H

#include <stddef.h>
#include <stdint.h>

#include "fmi2Functions.h"
#include "fmi2_states.h"

/* Not exported from the FMU's library (the FMI functions are, by fmi2Functions.h). */
#if defined(__GNUC__) && !defined(_WIN32)
#define FMI2_INTERNAL __attribute__((visibility("hidden")))
#else
#define FMI2_INTERNAL
#endif

#if defined(__GNUC__)
#define FMI2_PRINTF(fmt_index, first_arg) __attribute__((format(printf, fmt_index, first_arg)))
#else
#define FMI2_PRINTF(fmt_index, first_arg)
#endif

/* What every instance of either layer holds first. */
typedef struct {
    unsigned state; /* one Fmi2State bit */
    Fmi2Clock clock;
    fmi2CallbackLogger logger; /* the host's, or NULL */
    fmi2ComponentEnvironment environment;
    char *name;                   /* the instance name (a copy) */
    const char *model_identifier; /* of the FMU, for the log lines */
} Fmi2Common;

/* A fresh instance: in state Instantiated, the clock reset, the host's logger and a copy of
 * the name. Returns 0 when out of memory (nothing to free then). */
FMI2_INTERNAL int fmi2_common_init(Fmi2Common *c, const char *model_identifier, fmi2String name,
                                   const fmi2CallbackFunctions *cb);

/* Frees what fmi2_common_init allocated. */
FMI2_INTERNAL void fmi2_common_free(Fmi2Common *c);

/* A message through the host's logger (category logAll for fmi2OK, else logStatusError). */
FMI2_INTERNAL void fmi2_log(const Fmi2Common *c, fmi2Status status, const char *fmt, ...)
    FMI2_PRINTF(3, 4);

/* The log line of a refused fmi2Instantiate (no instance exists yet to log through). */
FMI2_INTERNAL void fmi2_instantiate_refused(const fmi2CallbackFunctions *cb, fmi2String name,
                                            const char *model_identifier, fmi2Status status,
                                            const char *reason);

/* fmi2Error for a call refused: "<model> '<instance>': <function>: <reason>" is logged
 * and the instance moves to the error state. */
FMI2_INTERNAL fmi2Status fmi2_fail(Fmi2Common *c, const char *function, const char *reason);

/* A status from below (the model or pythonfmu): fmi2Error moves the instance to the error
 * state, fmi2Fatal to the fatal one. */
FMI2_INTERNAL fmi2Status fmi2_escalate(Fmi2Common *c, fmi2Status status);

/* The status of a call that moves the instance: on fmi2OK or fmi2Warning into the state
 * next, else escalated as fmi2_escalate does. */
FMI2_INTERNAL fmi2Status fmi2_transition(Fmi2Common *c, fmi2Status status, unsigned next);

/* The refusal of a call the state forbids (FMI2_ILLEGAL_CALL logged, the instance moved to
 * the error state unless it is fatal); returns 0. */
FMI2_INTERNAL int fmi2_refuse_state(Fmi2Common *c, const char *function);

/* fmi2Error: no variable of type type_name ("Real", "Integer") has value reference vr. */
FMI2_INTERNAL fmi2Status fmi2_refuse_variable(Fmi2Common *c, const char *function,
                                              fmi2ValueReference vr, const char *type_name);

/* fmi2Error: the variable vr (what: its name or kind) cannot be set in the current state. */
FMI2_INTERNAL fmi2Status fmi2_refuse_setting(Fmi2Common *c, const char *function,
                                             fmi2ValueReference vr, const char *what);

/* The time fmi2GetRealStatus(fmi2LastSuccessfulTime) reports: defined by each layer. */
FMI2_INTERNAL double fmi2_last_successful_time(const Fmi2Common *c);

/* The call-sequence test every function opens with: 1 if the instance's state is in mask,
 * else the refusal (logged) and 0. A NULL instance is refused without a log line. */
static inline int fmi2_allowed(Fmi2Common *c, const char *function, unsigned mask) {
    if (c == NULL) return 0;
    return (c->state & mask) ? 1 : fmi2_refuse_state(c, function);
}

/* Opens an FMI function of a layer whose instance type is Type (Fmi2Common first): declares
 * Type *inst = c and returns fmi2Error when the state forbids the call. */
#define FMI2_CHECK_STATE(Type, function)                                                       \
    Type *inst = (Type *)c;                                                                    \
    if (!fmi2_allowed((Fmi2Common *)inst, #function, MASK_##function)) return fmi2Error

/* The arguments of fmi2DoStep(t, h) against the clock (fmi2_step_refused): 1 if the step
 * may be taken, else fmi2_fail with the reason and 0. */
static inline int fmi2_step_allowed(Fmi2Common *c, double t, double h) {
    char why[256];
    if (!fmi2_step_refused(&c->clock, t, h, why, sizeof why)) return 1;
    fmi2_fail(c, "fmi2DoStep", why);
    return 0;
}

/* fmi2SetupExperiment's times into the clock. */
static inline void fmi2_clock_setup(Fmi2Clock *clock, double start, fmi2Boolean stop_defined,
                                    double stop) {
    clock->start_time = start;
    clock->stop_time = stop;
    clock->stop_defined = stop_defined != fmi2False;
    clock->next_point = start;
}

#endif
