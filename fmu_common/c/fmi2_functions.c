/*
 * The FMI 2.0 API of every native FMU of the project: Co-Simulation, and Model Exchange
 * where the model supplies its hooks (MODEL_INFO.model_exchange). It knows no model
 * variable: the model supplies MODEL_INFO (model.h). Each function first tests the
 * instance's state against its mask (fmi2_states.h); an illegal call is logged and returns
 * fmi2Error, as does any failing call, which also moves the instance to the error state
 * (then only getters, state functions, fmi2Reset and fmi2FreeInstance remain).
 * A setter's check per variable is one AND of the state with the variable's settable mask
 * (generated from the variable table); fmi2DoStep checks the step size, that the
 * communication point continues the last one and the stop time (fmi2_step_allowed).
 * Logging, the refusals, the status getters and the functions the FMUs do not provide are
 * shared with the pythonfmu FMUs' status shim (fmi2_common.{h,c}).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_common.h"
#include "model_instance.h"

typedef struct {
    Fmi2Common common; /* first: the instance is also an Fmi2Common */
    ModelInstance mi;  /* the values, the model's context (model_instance.h) */
    int logging_on;
    fmi2Type type; /* the interface it was instantiated for */
} Instance;        /* the getters' and setters' fields (the state, block) in one cache line */

#define CHECK_STATE(function) FMI2_CHECK_STATE(Instance, function)

/* fmi2Error for a failing hook of the model: its reason logged, the error state. */
static fmi2Status model_failed(Instance *inst) {
    fmi2_log(&inst->common, fmi2Error, "%s: %s", MODEL_INFO.model_identifier,
             inst->mi.m.message);
    inst->common.state = FMI2_ERROR;
    return fmi2Error;
}

/* 1 while the instance is in initialisation mode (Model Exchange reads start the model). */
static int initializing(const Instance *inst) {
    return inst->common.state == FMI2_INITIALIZATION_MODE;
}

double fmi2_last_successful_time(const Fmi2Common *c) {
    return MODEL_INFO.time(&((const Instance *)c)->mi.m);
}

/* ---- common functions ------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    (void)n;
    (void)categories;
    CHECK_STATE(fmi2SetDebugLogging);
    inst->logging_on = on;
    return fmi2OK;
}

static void free_instance(Instance *inst) {
    fmi2_common_free(&inst->common);
    model_instance_free(&inst->mi);
    free(inst);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging_on) {
    (void)visible;
    if (cb == NULL) return NULL;
    int type_ok = type == fmi2CoSimulation ||
                  (type == fmi2ModelExchange && MODEL_INFO.model_exchange != NULL);
    if (!type_ok || guid == NULL || strcmp(guid, MODEL_INFO.guid) != 0) {
        fmi2_instantiate_refused(cb, name, MODEL_INFO.model_identifier, fmi2Error,
                                 !type_ok ? "only Co-Simulation is supported"
                                          : "GUID mismatch");
        return NULL;
    }
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    char *location = (char *)malloc(strlen(resources ? resources : "") + 1);
    if (location != NULL) strcpy(location, resources ? resources : "");
    if (!model_instance_init(&inst->mi, location, type == fmi2ModelExchange) ||
        !fmi2_common_init(&inst->common, MODEL_INFO.model_identifier, name, cb)) {
        free_instance(inst);
        return NULL;
    }
    inst->logging_on = logging_on;
    inst->type = type;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!fmi2_allowed((Fmi2Common *)inst, "fmi2FreeInstance", MASK_fmi2FreeInstance)) return;
    if (MODEL_INFO.release != NULL) MODEL_INFO.release(&inst->mi.m);
    free_instance(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real t_start, fmi2Boolean stop_defined, fmi2Real t_stop) {
    (void)tol_defined;
    (void)tol;
    CHECK_STATE(fmi2SetupExperiment);
    fmi2_clock_setup(&inst->common.clock, t_start, stop_defined, t_stop);
    inst->mi.m.start_time = t_start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_STATE(fmi2EnterInitializationMode);
    return fmi2_transition(&inst->common, fmi2OK, FMI2_INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_STATE(fmi2ExitInitializationMode);
    if (!model_instance_start(&inst->mi)) return model_failed(inst);
    return fmi2_transition(&inst->common, fmi2OK,
                           inst->type == fmi2ModelExchange ? FMI2_EVENT_MODE
                                                           : FMI2_STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_STATE(fmi2Terminate);
    return fmi2_transition(&inst->common, fmi2OK, FMI2_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK_STATE(fmi2Reset);
    model_instance_defaults(&inst->mi);
    fmi2_clock_reset(&inst->common.clock);
    return fmi2_transition(&inst->common, fmi2OK, FMI2_INSTANTIATED);
}

/* ---- getters and setters --------------------------------------------------------------- */

/* The refusals of slot and settable, out of the getters' and setters' loops. */
static double *no_slot(Instance *inst, fmi2ValueReference vr, FmuType type,
                       const char *function) {
    fmi2_refuse_variable(&inst->common, function, vr, type == FMU_REAL ? "Real" : "Integer");
    return NULL;
}

static double *not_settable(Instance *inst, fmi2ValueReference vr, const char *function) {
    fmi2_refuse_setting(&inst->common, function, vr,
                        MODEL_INFO.variables[vr].kind == FMU_OUTPUT
                            ? "an output"
                            : "a fixed parameter: only before initialisation ends");
    return NULL;
}

/* The storage of value reference vr if it is a variable of type type, else NULL (logged).
 * The getters and setters run once per step and variable: a table lookup and the kind's
 * block, no branch on the kind. */
static inline double *slot(Instance *inst, fmi2ValueReference vr, FmuType type,
                           const char *function) {
    if (vr >= MODEL_INFO.n_variables || MODEL_INFO.variables[vr].type != type) {
        return no_slot(inst, vr, type, function);
    }
    const FmuVariable *v = &MODEL_INFO.variables[vr];
    return inst->mi.block[v->kind] + v->index;
}

/* The storage of vr if it may be set now, else NULL (logged). */
static inline double *settable(Instance *inst, fmi2ValueReference vr, FmuType type,
                               const char *function) {
    double *value = slot(inst, vr, type, function);
    if (value == NULL) return NULL;
    return (inst->common.state & MODEL_INFO.variables[vr].settable)
               ? value
               : not_settable(inst, vr, function);
}

/* fmi2GetReal and fmi2SetReal keep their own loops (no call of slot per value): they run
 * for every component and step. */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    CHECK_STATE(fmi2GetReal);
    if (inst->mi.stale && inst->type == fmi2ModelExchange &&
        !model_instance_refresh(&inst->mi)) {
        return model_failed(inst);
    }
    size_t done = model_instance_get_reals(&inst->mi, vr, n, value);
    if (done < n) {
        no_slot(inst, vr[done], FMU_REAL, "fmi2GetReal");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    CHECK_STATE(fmi2SetReal);
    const FmuVariable *vars = MODEL_INFO.variables;
    const size_t n_vars = MODEL_INFO.n_variables;
    const unsigned state = inst->common.state;
    for (size_t i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= n_vars || vars[r].type != FMU_REAL || !(state & vars[r].settable)) {
            (void)settable(inst, r, FMU_REAL, "fmi2SetReal"); /* logs why: NULL here */
            return fmi2Error;
        }
        inst->mi.block[vars[r].kind][vars[r].index] = value[i];
    }
    inst->mi.stale |= (state & FMI2_ME_RUNNING) != 0; /* Model Exchange: evaluate again */
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    CHECK_STATE(fmi2GetInteger);
    for (size_t i = 0; i < n; i++) {
        const double *v = slot(inst, vr[i], FMU_INTEGER, "fmi2GetInteger");
        if (v == NULL) return fmi2Error;
        value[i] = (fmi2Integer)*v;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    CHECK_STATE(fmi2SetInteger);
    for (size_t i = 0; i < n; i++) {
        double *v = settable(inst, vr[i], FMU_INTEGER, "fmi2SetInteger");
        if (v == NULL) return fmi2Error;
        *v = (double)value[i];
    }
    return fmi2OK;
}

/* ---- FMU state: the state bit, clock, time, values and model data (fmu_layer.h) ------- */

/* fmi2OK, or fmi2Error with the reason of a failing FMU-state call logged. */
static fmi2Status state_status(Instance *inst, const char *function, const char *why) {
    return why == NULL ? fmi2OK : fmi2_fail(&inst->common, function, why);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_STATE(fmi2GetFMUstate);
    return state_status(
        inst, "fmi2GetFMUstate",
        model_instance_get_state(&inst->mi, inst->common.state, inst->common.clock, state));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK_STATE(fmi2SetFMUstate);
    return state_status(
        inst, "fmi2SetFMUstate",
        model_instance_set_state(&inst->mi, state, &inst->common.state, &inst->common.clock));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_STATE(fmi2FreeFMUstate);
    (void)inst;
    fmu_state_free(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    CHECK_STATE(fmi2SerializedFMUstateSize);
    if (size == NULL)
        return fmi2_fail(&inst->common, "fmi2SerializedFMUstateSize", "NULL size");
    *size = model_instance_serialized_size(&inst->mi);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    CHECK_STATE(fmi2SerializeFMUstate);
    return state_status(
        inst, "fmi2SerializeFMUstate",
        model_instance_serialize(&inst->mi, state, (unsigned char *)bytes, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    CHECK_STATE(fmi2DeSerializeFMUstate);
    return state_status(
        inst, "fmi2DeSerializeFMUstate",
        model_instance_deserialize(&inst->mi, (const unsigned char *)bytes, size, state));
}

/* ---- Co-Simulation --------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    CHECK_STATE(fmi2DoStep);
    if (!fmi2_step_allowed(&inst->common, t, h)) return fmi2Error;
    if (MODEL_INFO.step(&inst->mi.m, t, h)) return model_failed(inst);
    inst->common.clock.next_point = t + h;
    inst->mi.stale = MODEL_INFO.n_locals > 0;
    return fmi2OK;
}

/* ---- directional derivatives (both interfaces) ------------------------------------------ */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[],
                                        size_t n_unknown, const fmi2ValueReference known[],
                                        size_t n_known, const fmi2Real dv_known[],
                                        fmi2Real dv_unknown[]) {
    CHECK_STATE(fmi2GetDirectionalDerivative);
    if (MODEL_INFO.directional == NULL) {
        return fmi2_fail(&inst->common, "fmi2GetDirectionalDerivative", "not provided");
    }
    if ((n_unknown && (unknown == NULL || dv_unknown == NULL)) ||
        (n_known && (known == NULL || dv_known == NULL))) {
        return fmi2_fail(&inst->common, "fmi2GetDirectionalDerivative", "NULL argument");
    }
    if (inst->type == fmi2ModelExchange &&
        !model_instance_provisional_start(&inst->mi, initializing(inst))) {
        return model_failed(inst);
    }
    if (inst->common.state == FMI2_INITIALIZATION_MODE && inst->type == fmi2CoSimulation) {
        if (MODEL_INFO.start(&inst->mi.m)) return model_failed(inst);
    }
    double t = inst->type == fmi2ModelExchange ? inst->mi.time : MODEL_INFO.time(&inst->mi.m);
    if (MODEL_INFO.directional(&inst->mi.m, t, unknown, n_unknown, known, n_known, dv_known,
                               dv_unknown)) {
        return model_failed(inst);
    }
    return fmi2OK;
}

/* ---- Model Exchange ---------------------------------------------------------------------- */

/* 1 if a state-sized vector (nx elements; what: its name) fits the model, else fmi2Error
 * with the reason logged (fmu_vector_refused) and 0. */
static int fits(Instance *inst, const char *function, const char *what, const void *v, size_t n,
                size_t expected) {
    char why[128];
    if (!fmu_vector_refused(what, v, n, expected, why, sizeof why)) return 1;
    fmi2_fail(&inst->common, function, why);
    return 0;
}

/* Opens a Model Exchange function: the instance must have been instantiated for it. */
#define CHECK_ME(function)                                                                     \
    CHECK_STATE(function);                                                                     \
    if (inst->type != fmi2ModelExchange)                                                       \
    return fmi2_fail(&inst->common, #function, "the instance is a Co-Simulation instance")

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK_ME(fmi2EnterEventMode);
    return fmi2_transition(&inst->common, fmi2OK, FMI2_EVENT_MODE);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    CHECK_ME(fmi2NewDiscreteStates);
    if (info == NULL)
        return fmi2_fail(&inst->common, "fmi2NewDiscreteStates", "NULL eventInfo");
    double next = 0.0;
    int defined = MODEL_INFO.model_exchange->next_time_event(&inst->mi.m, inst->mi.time, &next);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    info->nextEventTime = defined ? next : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK_ME(fmi2EnterContinuousTimeMode);
    return fmi2_transition(&inst->common, fmi2OK, FMI2_CONTINUOUS_TIME_MODE);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_prior,
                                       fmi2Boolean *enter_event_mode,
                                       fmi2Boolean *terminate_simulation) {
    (void)no_prior;
    CHECK_ME(fmi2CompletedIntegratorStep);
    if (enter_event_mode == NULL || terminate_simulation == NULL) {
        return fmi2_fail(&inst->common, "fmi2CompletedIntegratorStep", "NULL argument");
    }
    *enter_event_mode = fmi2False;
    *terminate_simulation = fmi2False;
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (me->completed_step != NULL && me->completed_step(&inst->mi.m, inst->mi.time)) {
        *terminate_simulation = fmi2True;
        return model_failed(inst);
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK_ME(fmi2SetTime);
    if (!isfinite(time)) return fmi2_fail(&inst->common, "fmi2SetTime", "time must be finite");
    inst->mi.time = time;
    inst->mi.stale = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK_ME(fmi2SetContinuousStates);
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (!fits(inst, "fmi2SetContinuousStates", "x", x, nx, me->n_states)) return fmi2Error;
    me->set_states(&inst->mi.m, x);
    inst->mi.stale = 1;
    return fmi2OK;
}

/* The four vector reads of Model Exchange: the call sequence (mask), the interface and
 * the vector's length (what: its name), then the model (model_instance_read). */
static fmi2Status me_read(fmi2Component c, const char *function, unsigned mask,
                          const char *what, MeVector read, double *v, size_t n) {
    Instance *inst = (Instance *)c;
    if (!fmi2_allowed((Fmi2Common *)inst, function, mask)) return fmi2Error;
    if (inst->type != fmi2ModelExchange) {
        return fmi2_fail(&inst->common, function, "the instance is a Co-Simulation instance");
    }
    if (!fits(inst, function, what, v, n, model_instance_length(read))) return fmi2Error;
    return model_instance_read(&inst->mi, read, initializing(inst), v) ? fmi2OK
                                                                       : model_failed(inst);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    return me_read(c, "fmi2GetDerivatives", MASK_fmi2GetDerivatives, "derivatives",
                   ME_DERIVATIVES, dx, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t ni) {
    return me_read(c, "fmi2GetEventIndicators", MASK_fmi2GetEventIndicators, "eventIndicators",
                   ME_EVENT_INDICATORS, z, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    return me_read(c, "fmi2GetContinuousStates", MASK_fmi2GetContinuousStates, "x", ME_STATES,
                   x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    return me_read(c, "fmi2GetNominalsOfContinuousStates",
                   MASK_fmi2GetNominalsOfContinuousStates, "x_nominal", ME_NOMINALS, x_nominal,
                   nx);
}
