/*
 * The part of the FMI 2.0 Co-Simulation API that the native FMUs' layer
 * (fmi2_functions.c) and the pythonfmu FMUs' status shim (pythonfmu_shim.c) share: logging,
 * refusals and escalation, and the FMI functions that do the same in both (fmi2_common.h
 * lists them). An fmi2Component of either layer starts with its Fmi2Common.
 */
#include "fmi2_common.h"
#include "fmu_layer.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int fmi2_common_init(Fmi2Common *c, const char *model_identifier, fmi2String name,
                     const fmi2CallbackFunctions *cb) {
    const char *text = name ? name : "";
    c->name = (char *)malloc(strlen(text) + 1);
    if (c->name == NULL) return 0;
    strcpy(c->name, text);
    c->model_identifier = model_identifier;
    c->logger = cb->logger;
    c->environment = cb->componentEnvironment;
    c->state = FMI2_INSTANTIATED;
    fmi2_clock_reset(&c->clock);
    return 1;
}

void fmi2_common_free(Fmi2Common *c) {
    free(c->name);
    c->name = NULL;
}

void fmi2_log(const Fmi2Common *c, fmi2Status status, const char *fmt, ...) {
    if (c == NULL || c->logger == NULL) return;
    char buf[768];
    FMU_FORMAT(buf, fmt);
    c->logger(c->environment, c->name, status, status == fmi2OK ? "logAll" : "logStatusError",
              "%s", buf);
}

void fmi2_instantiate_refused(const fmi2CallbackFunctions *cb, fmi2String name,
                              const char *model_identifier, fmi2Status status,
                              const char *reason) {
    if (cb == NULL || cb->logger == NULL) return;
    cb->logger(cb->componentEnvironment, name, status,
               status == fmi2Fatal ? "logStatusFatal" : "logStatusError",
               "%s: fmi2Instantiate: %s", model_identifier, reason);
}

fmi2Status fmi2_fail(Fmi2Common *c, const char *function, const char *reason) {
    fmi2_log(c, fmi2Error, "%s '%s': %s: %s", c->model_identifier, c->name, function, reason);
    c->state = FMI2_ERROR;
    return fmi2Error;
}

fmi2Status fmi2_escalate(Fmi2Common *c, fmi2Status status) {
    if (status == fmi2Error) {
        c->state = FMI2_ERROR;
    } else if (status > fmi2Error) {
        c->state = FMI2_FATAL;
    }
    return status;
}

fmi2Status fmi2_transition(Fmi2Common *c, fmi2Status status, unsigned next) {
    if (status <= fmi2Warning) c->state = next;
    return fmi2_escalate(c, status);
}

int fmi2_refuse_state(Fmi2Common *c, const char *function) {
    fmi2_log(c, fmi2Error, FMI2_ILLEGAL_CALL, c->model_identifier, c->name, function,
             fmi2_state_name(c->state));
    if (c->state != FMI2_FATAL) c->state = FMI2_ERROR;
    return 0;
}

fmi2Status fmi2_refuse_variable(Fmi2Common *c, const char *function, fmi2ValueReference vr,
                                const char *type_name) {
    char reason[96];
    snprintf(reason, sizeof reason, "no %s variable has value reference %u", type_name, vr);
    return fmi2_fail(c, function, reason);
}

fmi2Status fmi2_refuse_setting(Fmi2Common *c, const char *function, fmi2ValueReference vr,
                               const char *what) {
    char reason[192];
    snprintf(reason, sizeof reason, "variable %u (%s) cannot be set in state %s", vr, what,
             fmi2_state_name(c->state));
    return fmi2_fail(c, function, reason);
}

/* ---- Boolean and String variables: the FMUs have none, so refused unless empty -------- */

#define NO_VARIABLES_OF(function, value_type)                                                  \
    fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t n,              \
                        value_type value[]) {                                                  \
        (void)vr;                                                                              \
        (void)value;                                                                           \
        FMI2_CHECK_STATE(Fmi2Common, function);                                                \
        return n == 0 ? fmi2OK : fmi2_fail(inst, #function, "no variable of this type");       \
    }
NO_VARIABLES_OF(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES_OF(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES_OF(fmi2GetString, fmi2String)
NO_VARIABLES_OF(fmi2SetString, const fmi2String)

/* ---- not provided (the model descriptions do not claim them; fmi2GetDirectionalDerivative
 * is each layer's own: the native FMUs give it where their model does) ---------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    FMI2_CHECK_STATE(Fmi2Common, fmi2SetRealInputDerivatives);
    return fmi2_fail(inst, "fmi2SetRealInputDerivatives", "not provided");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    FMI2_CHECK_STATE(Fmi2Common, fmi2GetRealOutputDerivatives);
    return fmi2_fail(inst, "fmi2GetRealOutputDerivatives", "not provided");
}

/* ---- Co-Simulation: cancelling and the status getters ---------------------------------- */

fmi2Status fmi2CancelStep(fmi2Component c) {
    FMI2_CHECK_STATE(Fmi2Common, fmi2CancelStep); /* never allowed: no step runs on */
    (void)inst;
    return fmi2Error;
}

/* fmi2GetStatus, fmi2GetIntegerStatus and fmi2GetStringStatus: no status of theirs is
 * defined for a Co-Simulation FMU that never runs a step asynchronously. */
#define STATUS_DISCARDED(function, value_type)                                                 \
    fmi2Status function(fmi2Component c, const fmi2StatusKind s, value_type *value) {          \
        (void)s;                                                                               \
        (void)value;                                                                           \
        FMI2_CHECK_STATE(Fmi2Common, function);                                                \
        (void)inst;                                                                            \
        return fmi2Discard;                                                                    \
    }
STATUS_DISCARDED(fmi2GetStatus, fmi2Status)
STATUS_DISCARDED(fmi2GetIntegerStatus, fmi2Integer)
STATUS_DISCARDED(fmi2GetStringStatus, fmi2String)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    FMI2_CHECK_STATE(Fmi2Common, fmi2GetRealStatus);
    if (s != fmi2LastSuccessfulTime || value == NULL) return fmi2Discard;
    *value = fmi2_last_successful_time(inst);
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    FMI2_CHECK_STATE(Fmi2Common, fmi2GetBooleanStatus);
    (void)inst;
    if (s != fmi2Terminated || value == NULL) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}
