/*
 * The FMI 3.0 API of the native FMUs' FMI 3.0 twins, over the same model hooks as the FMI
 * 2.0 layer (model.h, fmi2_functions.c beside this file): it knows no model variable. Each
 * function first tests the instance's state against its mask (fmi3_states.h); an illegal
 * call is logged and returns fmi3Error, as does any failing call, which also moves the
 * instance to the error state (then only getters, the FMU-state functions, fmi3Reset and
 * fmi3FreeInstance remain). The FMU states and the checks of a Model Exchange vector are
 * the ones of the FMI 2.0 layer (fmu_layer.{h,c}).
 *
 * What the FMUs offer: Co-Simulation without event mode, early return or intermediate
 * update (fmi3InstantiateCoSimulation refuses eventModeUsed and earlyReturnAllowed with a
 * logged reason), Float64 and Int32 variables (a table's Real and Integer), FMU states
 * (get, set, serialize). fmi3DoStep checks the step size, that the communication point
 * continues the last one and the stop time of fmi3EnterInitializationMode, and returns
 * eventHandlingNeeded, terminateSimulation and earlyReturn false and lastSuccessfulTime the
 * model's time. A model with Model Exchange hooks (MODEL_INFO.model_exchange: the plant)
 * also offers Model Exchange (section 3): continuous states, their derivatives, event
 * indicators and time events from the same hooks as FMI 2.0's fmi2GetDerivatives and its
 * kin. Every other function of fmi3Functions.h exists (a host may resolve them all) and
 * refuses: with "illegal call sequence" where the state machine never allows it for such
 * an instance, else with "not provided" (the model description claims none of them), or
 * "no variable of this type" for a type the FMU has no variable of.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3_states.h"
#include "model_instance.h"

typedef struct {
    unsigned state; /* one FMI3_* bit */
    Fmi2Clock clock;
    ModelInstance mi;              /* the values, the model's context (model_instance.h) */
    fmi3LogMessageCallback logger; /* the host's, or NULL */
    fmi3InstanceEnvironment environment;
    char *name;
    int logging_on;
} Instance;

/* ---- logging, refusals, escalation ----------------------------------------------------- */

#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static void log_message(const Instance *inst, fmi3Status status, const char *fmt, ...) {
    if (inst == NULL || inst->logger == NULL) return;
    char buf[768];
    FMU_FORMAT(buf, fmt);
    inst->logger(inst->environment, status, status == fmi3OK ? "logAll" : "logStatusError",
                 buf);
}

/* fmi3Error for a call refused: "<model> '<instance>': <function>: <reason>" is logged
 * and the instance moves to the error state. */
static fmi3Status fail(Instance *inst, const char *function, const char *reason) {
    log_message(inst, fmi3Error, "%s '%s': %s: %s", MODEL_INFO.model_identifier, inst->name,
                function, reason);
    inst->state = FMI3_ERROR;
    return fmi3Error;
}

/* The call-sequence test every function opens with: 1 if the state is in mask, else the
 * refusal (logged, the error state unless fatal) and 0. A NULL instance is refused. */
static int allowed(Instance *inst, const char *function, unsigned mask) {
    if (inst == NULL) return 0;
    if (inst->state & mask) return 1;
    log_message(inst, fmi3Error, FMI3_ILLEGAL_CALL, MODEL_INFO.model_identifier, inst->name,
                function, fmi3_state_name(inst->state));
    if (inst->state != FMI3_FATAL) inst->state = FMI3_ERROR;
    return 0;
}

/* Opens a function: declares Instance *inst and returns fmi3Error when the state forbids
 * the call. */
#define CHECK_STATE(function, mask)                                                            \
    Instance *inst = (Instance *)instance;                                                     \
    if (!allowed(inst, #function, mask)) return fmi3Error

static fmi3Status model_failed(Instance *inst) {
    log_message(inst, fmi3Error, "%s: %s", MODEL_INFO.model_identifier, inst->mi.m.message);
    inst->state = FMI3_ERROR;
    return fmi3Error;
}

/* 1 while the instance is in initialisation mode (Model Exchange reads start the model). */
static int initializing(const Instance *inst) {
    return inst->state == FMI3_INITIALIZATION_MODE;
}

/* ---- common functions ------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK_STATE(fmi3SetDebugLogging, MASK_fmi3SetDebugLogging);
    inst->logging_on = loggingOn;
    return fmi3OK;
}

static void free_instance(Instance *inst) {
    free(inst->name);
    model_instance_free(&inst->mi);
    free(inst);
}

/* The resource folder (FMI 3.0: a path ending in a separator, or NULL) as the file URI the
 * model hooks read (FMI 2.0's fmuResourceLocation): "file:" + path, a Windows drive path
 * behind a "/", every '%' escaped; "" for no folder. NULL when out of memory. */
static char *resource_uri(const char *path) {
    if (path == NULL || path[0] == '\0') {
        char *empty = (char *)malloc(1);
        if (empty != NULL) empty[0] = '\0';
        return empty;
    }
    size_t n = strlen(path);
    char *uri = (char *)malloc(6 + 3 * n + 1);
    if (uri == NULL) return NULL;
    char *out = uri;
    memcpy(out, "file:", 5);
    out += 5;
    if (path[0] != '/') *out++ = '/'; /* C:\dir\ -> file:/C:\dir\ */
    for (const char *p = path; *p; p++) {
        if (*p == '%') {
            memcpy(out, "%25", 3);
            out += 3;
        } else {
            *out++ = *p;
        }
    }
    *out = '\0';
    return uri;
}

static void instantiate_refused(fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
                                const char *function, const char *reason) {
    if (logger == NULL) return;
    char buf[256];
    snprintf(buf, sizeof buf, "%s: %s: %s", MODEL_INFO.model_identifier, function, reason);
    logger(env, fmi3Error, "logStatusError", buf);
}

/* A new instance in state Instantiated, for Model Exchange or Co-Simulation; NULL (logged)
 * when the token is not this FMU's, NULL when out of memory. */
static Instance *instantiate(const char *function, fmi3String instanceName,
                             fmi3String instantiationToken, fmi3String resourcePath,
                             fmi3Boolean loggingOn, int model_exchange,
                             fmi3InstanceEnvironment instanceEnvironment,
                             fmi3LogMessageCallback logMessage) {
    if (instantiationToken == NULL || strcmp(instantiationToken, MODEL_INFO.guid) != 0) {
        instantiate_refused(instanceEnvironment, logMessage, function,
                            "instantiationToken mismatch");
        return NULL;
    }
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    const char *text = instanceName ? instanceName : "";
    inst->name = (char *)malloc(strlen(text) + 1);
    if (!model_instance_init(&inst->mi, resource_uri(resourcePath), model_exchange) ||
        inst->name == NULL) {
        free_instance(inst);
        return NULL;
    }
    strcpy(inst->name, text);
    inst->logger = logMessage;
    inst->environment = instanceEnvironment;
    inst->logging_on = loggingOn;
    fmi2_clock_reset(&inst->clock);
    inst->state = FMI3_INSTANTIATED;
    return inst;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)visible;
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    const char *why = NULL;
    if (eventModeUsed) {
        why = "event mode is not supported (hasEventMode=\"false\"): eventModeUsed must be "
              "false";
    } else if (earlyReturnAllowed) {
        why = "early return is not supported (mightReturnEarlyFromDoStep=\"false\"): "
              "earlyReturnAllowed must be false";
    } else if (nRequiredIntermediateVariables != 0) {
        why = "intermediate update is not supported: no required intermediate variables";
    }
    if (why != NULL && instantiationToken != NULL &&
        strcmp(instantiationToken, MODEL_INFO.guid) == 0) {
        instantiate_refused(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation",
                            why);
        return NULL;
    }
    return instantiate("fmi3InstantiateCoSimulation", instanceName, instantiationToken,
                       resourcePath, loggingOn, 0, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)visible;
    if (MODEL_INFO.model_exchange == NULL) {
        instantiate_refused(instanceEnvironment, logMessage, "fmi3InstantiateModelExchange",
                            "only Co-Simulation is supported");
        return NULL;
    }
    return instantiate("fmi3InstantiateModelExchange", instanceName, instantiationToken,
                       resourcePath, loggingOn, 1, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    instantiate_refused(instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution",
                        "only Co-Simulation is supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, "fmi3FreeInstance", MASK_fmi3FreeInstance)) return;
    if (MODEL_INFO.release != NULL) MODEL_INFO.release(&inst->mi.m);
    free_instance(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    CHECK_STATE(fmi3EnterInitializationMode, MASK_fmi3EnterInitializationMode);
    inst->clock.start_time = startTime;
    inst->clock.stop_time = stopTime;
    inst->clock.stop_defined = stopTimeDefined ? 1 : 0;
    inst->clock.next_point = startTime;
    inst->mi.m.start_time = startTime;
    inst->state = FMI3_INITIALIZATION_MODE;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK_STATE(fmi3ExitInitializationMode, MASK_fmi3ExitInitializationMode);
    if (!model_instance_start(&inst->mi)) return model_failed(inst);
    /* Co-Simulation has no event mode: Step Mode at once */
    inst->state = inst->mi.m.model_exchange ? FMI3_EVENT_MODE : FMI3_STEP_MODE;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK_STATE(fmi3Terminate, MASK_fmi3Terminate);
    inst->state = FMI3_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK_STATE(fmi3Reset, MASK_fmi3Reset);
    model_instance_defaults(&inst->mi);
    fmi2_clock_reset(&inst->clock);
    inst->state = FMI3_INSTANTIATED;
    return fmi3OK;
}

/* ---- getters and setters: Float64 and Int32 -------------------------------------------- */

static fmi3Status no_variable(Instance *inst, const char *function, fmi3ValueReference vr,
                              FmuType type) {
    char reason[96];
    snprintf(reason, sizeof reason, "no %s variable has value reference %u",
             type == FMU_REAL ? "Float64" : "Int32", vr);
    return fail(inst, function, reason);
}

static fmi3Status not_settable(Instance *inst, const char *function, fmi3ValueReference vr) {
    char reason[192];
    snprintf(reason, sizeof reason, "variable %u (%s) cannot be set in state %s", vr,
             MODEL_INFO.variables[vr].kind == FMU_OUTPUT
                 ? "an output"
                 : "a fixed parameter: only before initialisation ends",
             fmi3_state_name(inst->state));
    return fail(inst, function, reason);
}

/* The value of the independent variable time [s]: the start time until initialisation
 * ends, then the model's time. */
static double time_now(const Instance *inst) {
    if (inst->state & (FMI3_INSTANTIATED | FMI3_INITIALIZATION_MODE))
        return inst->mi.m.start_time;
    return inst->mi.m.model_exchange ? inst->mi.time : MODEL_INFO.time(&inst->mi.m);
}

/* The Float64 variables of FMI 3.0 beyond the table's rows: time, and the event indicators
 * of a Model Exchange model (at the host's states in a Model Exchange instance, at the last
 * step's in a Co-Simulation one). 1 with *value, else 0 (no such variable). */
static int beyond_table(const Instance *inst, fmi3ValueReference vr, double *value) {
    if (vr == FMI3_TIME_VALUE_REFERENCE) {
        *value = time_now(inst);
        return 1;
    }
    const ModelExchange *me = MODEL_INFO.model_exchange;
    size_t k = FMI3_EVENT_INDICATOR_VR - vr;
    if (me == NULL || vr > FMI3_EVENT_INDICATOR_VR || k >= me->n_event_indicators ||
        me->n_event_indicators > FMI3_MAX_EVENT_INDICATORS) {
        return 0;
    }
    double z[FMI3_MAX_EVENT_INDICATORS];
    me->event_indicators(&inst->mi.m, time_now(inst), z);
    *value = z[k];
    return 1;
}

/* Every variable is a scalar: nValues must equal nValueReferences. */
static int scalar_counts(Instance *inst, const char *function, size_t n_vr, size_t n_values) {
    if (n_vr == n_values) return 1;
    char reason[128];
    snprintf(reason, sizeof reason,
             "nValues = %zu must equal nValueReferences = %zu (every variable is a scalar)",
             n_values, n_vr);
    fail(inst, function, reason);
    return 0;
}

/* The storage of vr if it is a variable of type type, else NULL. */
static inline double *slot(Instance *inst, fmi3ValueReference vr, FmuType type) {
    if (vr >= MODEL_INFO.n_variables || MODEL_INFO.variables[vr].type != type) return NULL;
    const FmuVariable *v = &MODEL_INFO.variables[vr];
    return inst->mi.block[v->kind] + v->index;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    CHECK_STATE(fmi3GetFloat64, MASK_fmi3GetValues);
    if (!scalar_counts(inst, "fmi3GetFloat64", nValueReferences, nValues)) return fmi3Error;
    if (inst->mi.stale && inst->mi.m.model_exchange && !model_instance_refresh(&inst->mi)) {
        return model_failed(inst);
    }
    size_t i = 0; /* the table's values, and time and the event indicators between them */
    while ((i += model_instance_get_reals(&inst->mi, valueReferences + i, nValueReferences - i,
                                          values + i)) < nValueReferences) {
        if (!beyond_table(inst, valueReferences[i], &values[i])) {
            return no_variable(inst, "fmi3GetFloat64", valueReferences[i], FMU_REAL);
        }
        i++;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    CHECK_STATE(fmi3SetFloat64, MASK_fmi3SetValues);
    if (!scalar_counts(inst, "fmi3SetFloat64", nValueReferences, nValues)) return fmi3Error;
    const FmuVariable *vars = MODEL_INFO.variables;
    const size_t n_vars = MODEL_INFO.n_variables;
    const unsigned state = inst->state;
    for (size_t i = 0; i < nValueReferences; i++) {
        fmi3ValueReference r = valueReferences[i];
        if (r >= n_vars || vars[r].type != FMU_REAL) {
            double ignored;
            if (r == FMI3_TIME_VALUE_REFERENCE) {
                return fail(inst, "fmi3SetFloat64",
                            "time, the independent variable, cannot "
                            "be set");
            }
            if (beyond_table(inst, r, &ignored)) {
                return fail(inst, "fmi3SetFloat64", "an event indicator cannot be set");
            }
            return no_variable(inst, "fmi3SetFloat64", r, FMU_REAL);
        }
        if (!(state & vars[r].settable)) return not_settable(inst, "fmi3SetFloat64", r);
        inst->mi.block[vars[r].kind][vars[r].index] = values[i];
    }
    inst->mi.stale |= (state & FMI3_ME_RUNNING) != 0; /* Model Exchange: evaluate again */
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    CHECK_STATE(fmi3GetInt32, MASK_fmi3GetValues);
    if (!scalar_counts(inst, "fmi3GetInt32", nValueReferences, nValues)) return fmi3Error;
    for (size_t i = 0; i < nValueReferences; i++) {
        const double *v = slot(inst, valueReferences[i], FMU_INTEGER);
        if (v == NULL)
            return no_variable(inst, "fmi3GetInt32", valueReferences[i], FMU_INTEGER);
        values[i] = (fmi3Int32)*v;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    CHECK_STATE(fmi3SetInt32, MASK_fmi3SetValues);
    if (!scalar_counts(inst, "fmi3SetInt32", nValueReferences, nValues)) return fmi3Error;
    for (size_t i = 0; i < nValueReferences; i++) {
        fmi3ValueReference r = valueReferences[i];
        double *v = slot(inst, r, FMU_INTEGER);
        if (v == NULL) return no_variable(inst, "fmi3SetInt32", r, FMU_INTEGER);
        if (!(inst->state & MODEL_INFO.variables[r].settable)) {
            return not_settable(inst, "fmi3SetInt32", r);
        }
        *v = (double)values[i];
    }
    return fmi3OK;
}

/* ---- FMU state: the state bit, clock, time, values and model data (fmu_layer.h) ------- */

/* fmi3OK, or fmi3Error with the reason of a failing FMU-state call logged. */
static fmi3Status state_status(Instance *inst, const char *function, const char *why) {
    return why == NULL ? fmi3OK : fail(inst, function, why);
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK_STATE(fmi3GetFMUState, MASK_fmi3FMUState);
    return state_status(
        inst, "fmi3GetFMUState",
        model_instance_get_state(&inst->mi, inst->state, inst->clock, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK_STATE(fmi3SetFMUState, MASK_fmi3FMUState);
    return state_status(
        inst, "fmi3SetFMUState",
        model_instance_set_state(&inst->mi, FMUState, &inst->state, &inst->clock));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK_STATE(fmi3FreeFMUState, MASK_fmi3FMUState);
    (void)inst;
    fmu_state_free(FMUState);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    (void)FMUState;
    CHECK_STATE(fmi3SerializedFMUStateSize, MASK_fmi3FMUState);
    if (size == NULL) return fail(inst, "fmi3SerializedFMUStateSize", "size must not be NULL");
    *size = model_instance_serialized_size(&inst->mi);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    CHECK_STATE(fmi3SerializeFMUState, MASK_fmi3FMUState);
    return state_status(inst, "fmi3SerializeFMUState",
                        model_instance_serialize(&inst->mi, FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    CHECK_STATE(fmi3DeserializeFMUState, MASK_fmi3FMUState);
    return state_status(inst, "fmi3DeserializeFMUState",
                        model_instance_deserialize(&inst->mi, serializedState, size, FMUState));
}

/* ---- Co-Simulation --------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_STATE(fmi3DoStep, MASK_fmi3DoStep);
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL ||
        lastSuccessfulTime == NULL) {
        return fail(inst, "fmi3DoStep",
                    "eventHandlingNeeded, terminateSimulation, earlyReturn and "
                    "lastSuccessfulTime must not be NULL");
    }
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    char why[256], a[32], b[32];
    Fmi2Clock open = inst->clock; /* the stop time is checked below, in FMI 3.0's words */
    open.stop_defined = 0;
    if (fmi2_step_refused(&open, t, h, why, sizeof why)) {
        *lastSuccessfulTime = MODEL_INFO.time(&inst->mi.m);
        return fail(inst, "fmi3DoStep", why);
    }
    if (inst->clock.stop_defined &&
        t + h > inst->clock.stop_time + fmi2_time_tolerance(inst->clock.next_point, h)) {
        fmi2_format_time(t + h, a, sizeof a);
        fmi2_format_time(inst->clock.stop_time, b, sizeof b);
        snprintf(why, sizeof why,
                 "the step to %s s ends after the stop time %s s of "
                 "fmi3EnterInitializationMode",
                 a, b);
        *lastSuccessfulTime = MODEL_INFO.time(&inst->mi.m);
        return fail(inst, "fmi3DoStep", why);
    }
    if (MODEL_INFO.step(&inst->mi.m, t, h)) {
        *lastSuccessfulTime = MODEL_INFO.time(&inst->mi.m);
        return model_failed(inst);
    }
    inst->clock.next_point = t + h;
    inst->mi.stale = MODEL_INFO.n_locals > 0;
    *lastSuccessfulTime = MODEL_INFO.time(&inst->mi.m);
    return fmi3OK;
}

/* ---- Model Exchange (the hooks of model.h, as fmi2_functions.c drives them) ------------ */

/* Opens a Model Exchange function: declares Instance *inst, tests the state and that the
 * instance was instantiated for Model Exchange. */
#define CHECK_ME(function, mask)                                                               \
    CHECK_STATE(function, mask);                                                               \
    if (!inst->mi.m.model_exchange)                                                            \
    return fail(inst, #function, "the instance is a Co-Simulation instance")

/* 1 if a vector (what: its name, n elements at v) fits the model's expected, else fmi3Error
 * with the reason logged and 0. */
static int fits(Instance *inst, const char *function, const char *what, const void *v, size_t n,
                size_t expected) {
    char why[128];
    if (!fmu_vector_refused(what, v, n, expected, why, sizeof why)) return 1;
    fail(inst, function, why);
    return 0;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    CHECK_ME(fmi3EnterEventMode, MASK_fmi3EnterEventMode);
    inst->state = FMI3_EVENT_MODE;
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance,
                                    fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    CHECK_ME(fmi3UpdateDiscreteStates, MASK_fmi3UpdateDiscreteStates);
    if (discreteStatesNeedUpdate == NULL || terminateSimulation == NULL ||
        nominalsOfContinuousStatesChanged == NULL || valuesOfContinuousStatesChanged == NULL ||
        nextEventTimeDefined == NULL || nextEventTime == NULL) {
        return fail(inst, "fmi3UpdateDiscreteStates", "NULL argument");
    }
    double next = 0.0;
    int defined = MODEL_INFO.model_exchange->next_time_event(&inst->mi.m, inst->mi.time, &next);
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = defined ? fmi3True : fmi3False;
    *nextEventTime = defined ? next : 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    CHECK_ME(fmi3EnterContinuousTimeMode, MASK_fmi3EnterContinuousTimeMode);
    inst->state = FMI3_CONTINUOUS_TIME_MODE;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_ME(fmi3CompletedIntegratorStep, MASK_fmi3CompletedIntegratorStep);
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        return fail(inst, "fmi3CompletedIntegratorStep", "NULL argument");
    }
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (me->completed_step != NULL && me->completed_step(&inst->mi.m, inst->mi.time)) {
        *terminateSimulation = fmi3True;
        return model_failed(inst);
    }
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    CHECK_ME(fmi3SetTime, MASK_fmi3SetTime);
    if (!isfinite(time)) return fail(inst, "fmi3SetTime", "time must be finite");
    inst->mi.time = time;
    inst->mi.stale = 1;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK_ME(fmi3SetContinuousStates, MASK_fmi3SetContinuousStates);
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (!fits(inst, "fmi3SetContinuousStates", "continuousStates", continuousStates,
              nContinuousStates, me->n_states))
        return fmi3Error;
    me->set_states(&inst->mi.m, continuousStates);
    inst->mi.stale = 1;
    return fmi3OK;
}

/* The four vector reads of Model Exchange: the call sequence, the interface and the
 * vector's length (what: its name), then the model (model_instance_read). */
static fmi3Status me_read(fmi3Instance instance, const char *function, const char *what,
                          MeVector read, double *v, size_t n) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, function, MASK_fmi3GetModelValues)) return fmi3Error;
    if (!inst->mi.m.model_exchange) {
        return fail(inst, function, "the instance is a Co-Simulation instance");
    }
    if (!fits(inst, function, what, v, n, model_instance_length(read))) return fmi3Error;
    return model_instance_read(&inst->mi, read, initializing(inst), v) ? fmi3OK
                                                                       : model_failed(inst);
}

/* The four reads, each the FMI 3.0 function of its name over me_read. */
#define ME_READ(function, what, read)                                                          \
    fmi3Status function(fmi3Instance instance, fmi3Float64 values[], size_t n) {               \
        return me_read(instance, #function, what, read, values, n);                            \
    }
ME_READ(fmi3GetContinuousStateDerivatives, "derivatives", ME_DERIVATIVES)
ME_READ(fmi3GetEventIndicators, "eventIndicators", ME_EVENT_INDICATORS)
ME_READ(fmi3GetContinuousStates, "continuousStates", ME_STATES)
ME_READ(fmi3GetNominalsOfContinuousStates, "nominals", ME_NOMINALS)

/* fmi3GetNumberOfEventIndicators and fmi3GetNumberOfContinuousStates: the model's count
 * (which is 0 for a Co-Simulation instance, whose host integrates no state). */
static fmi3Status count_of(fmi3Instance instance, const char *function, size_t *n,
                           int event_indicators) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, function, MASK_fmi3GetNumberOf)) return fmi3Error;
    if (n == NULL) return fail(inst, function, "NULL argument");
    const ModelExchange *me = inst->mi.m.model_exchange ? MODEL_INFO.model_exchange : NULL;
    *n = me == NULL ? 0 : event_indicators ? me->n_event_indicators : me->n_states;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    return count_of(instance, "fmi3GetNumberOfEventIndicators", nEventIndicators, 1);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    return count_of(instance, "fmi3GetNumberOfContinuousStates", nContinuousStates, 0);
}

/* ---- what the FMUs do not provide ------------------------------------------------------ */

/* The refusal of a function: illegal in the current state (its mask), else reason. */
static fmi3Status refuse(fmi3Instance instance, const char *function, unsigned mask,
                         const char *reason) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, function, mask)) return fmi3Error;
    return fail(inst, function, reason);
}

/* The getters and setters of the types the FMUs have no variable of: refused unless no
 * value is asked for. */
static fmi3Status no_type(fmi3Instance instance, const char *function, unsigned mask,
                          size_t n) {
    Instance *inst = (Instance *)instance;
    if (!allowed(inst, function, mask)) return fmi3Error;
    return n == 0 ? fmi3OK : fail(inst, function, "no variable of this type");
}

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif

#define NO_GETTER(name, T)                                                                     \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,          \
                    T values[], size_t nValues) {                                              \
        return no_type(instance, #name, MASK_fmi3GetValues, nvr);                              \
    }
#define NO_SETTER(name, T)                                                                     \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,          \
                    const T values[], size_t nValues) {                                        \
        return no_type(instance, #name, MASK_fmi3SetValues, nvr);                              \
    }
NO_GETTER(fmi3GetFloat32, fmi3Float32)
NO_GETTER(fmi3GetInt8, fmi3Int8)
NO_GETTER(fmi3GetUInt8, fmi3UInt8)
NO_GETTER(fmi3GetInt16, fmi3Int16)
NO_GETTER(fmi3GetUInt16, fmi3UInt16)
NO_GETTER(fmi3GetUInt32, fmi3UInt32)
NO_GETTER(fmi3GetInt64, fmi3Int64)
NO_GETTER(fmi3GetUInt64, fmi3UInt64)
NO_GETTER(fmi3GetBoolean, fmi3Boolean)
NO_GETTER(fmi3GetString, fmi3String)
NO_SETTER(fmi3SetFloat32, fmi3Float32)
NO_SETTER(fmi3SetInt8, fmi3Int8)
NO_SETTER(fmi3SetUInt8, fmi3UInt8)
NO_SETTER(fmi3SetInt16, fmi3Int16)
NO_SETTER(fmi3SetUInt16, fmi3UInt16)
NO_SETTER(fmi3SetUInt32, fmi3UInt32)
NO_SETTER(fmi3SetInt64, fmi3Int64)
NO_SETTER(fmi3SetUInt64, fmi3UInt64)
NO_SETTER(fmi3SetBoolean, fmi3Boolean)
NO_SETTER(fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    return no_type(instance, "fmi3GetBinary", MASK_fmi3GetValues, nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    return no_type(instance, "fmi3SetBinary", MASK_fmi3SetValues, nvr);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    return refuse(instance, "fmi3GetClock", MASK_fmi3GetClock, "no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    return refuse(instance, "fmi3SetClock", MASK_fmi3SetClock, "no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr,
                                               size_t *nDependencies) {
    return refuse(instance, "fmi3GetNumberOfVariableDependencies",
                  MASK_fmi3VariableDependencies, "not provided");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    return refuse(instance, "fmi3GetVariableDependencies", MASK_fmi3VariableDependencies,
                  "not provided");
}

/* Directional and adjoint derivatives: not provided (the same signature). */
#define NO_DERIVATIVE(name)                                                                    \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference u[], size_t nu,            \
                    const fmi3ValueReference k[], size_t nk, const fmi3Float64 seed[],         \
                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {            \
        return refuse(instance, #name, MASK_fmi3GetDirectionalDerivative, "not provided");     \
    }
NO_DERIVATIVE(fmi3GetDirectionalDerivative)
NO_DERIVATIVE(fmi3GetAdjointDerivative)

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return refuse(instance, "fmi3EnterConfigurationMode", MASK_fmi3EnterConfigurationMode,
                  "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return refuse(instance, "fmi3ExitConfigurationMode", MASK_fmi3ExitConfigurationMode, "");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    return refuse(instance, "fmi3GetIntervalDecimal", MASK_fmi3Intervals, "");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    return refuse(instance, "fmi3GetIntervalFraction", MASK_fmi3Intervals, "");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
    return refuse(instance, "fmi3GetShiftDecimal", MASK_fmi3Intervals, "");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    return refuse(instance, "fmi3GetShiftFraction", MASK_fmi3Intervals, "");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[]) {
    return refuse(instance, "fmi3SetIntervalDecimal", MASK_fmi3Intervals, "");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    return refuse(instance, "fmi3SetIntervalFraction", MASK_fmi3Intervals, "");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    return refuse(instance, "fmi3SetShiftDecimal", MASK_fmi3Intervals, "");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    return refuse(instance, "fmi3SetShiftFraction", MASK_fmi3Intervals, "");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return refuse(instance, "fmi3EvaluateDiscreteStates", MASK_fmi3EvaluateDiscreteStates, "");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return refuse(instance, "fmi3EnterStepMode", MASK_fmi3EnterStepMode, "");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    return refuse(instance, "fmi3GetOutputDerivatives", MASK_fmi3GetOutputDerivatives,
                  "not provided");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    return refuse(instance, "fmi3ActivateModelPartition", MASK_fmi3ActivateModelPartition, "");
}

#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
