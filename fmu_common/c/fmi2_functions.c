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
#include "model.h"

typedef struct {
    Fmi2Common common; /* first: the instance is also an Fmi2Common */
    double *block[4];  /* the start of each kind's vector in values, by FmuKind */
    double *values;    /* inputs, outputs, parameters, locals: one block */
    int stale;         /* outputs or locals wait for the model (refresh, below) */
    int logging_on;
    fmi2Type type; /* the interface it was instantiated for */
    double time;   /* Model Exchange: the time of fmi2SetTime, s */
    ModelContext m;
} Instance; /* the getters' and setters' fields (the state, block) in one cache line */

#define CHECK_STATE(function) FMI2_CHECK_STATE(Instance, function)

/* A saved FMU state: the state bit, the clock, the time, the values and the model's data. */
typedef struct {
    size_t size;
    unsigned state;
    int stale;
    Fmi2Clock clock;
    double time;
} SnapshotHeader;

static size_t n_values(void) {
    return MODEL_INFO.n_inputs + MODEL_INFO.n_outputs + MODEL_INFO.n_parameters +
           MODEL_INFO.n_locals;
}

static size_t snapshot_size(void) {
    return sizeof(SnapshotHeader) + n_values() * sizeof(double) + MODEL_INFO.data_size;
}

/* A serialized FMU state is the snapshot and its checksum: FNV-1a (64 bits) of the FMU's
 * GUID and the snapshot, so that bytes this FMU did not serialize (altered, truncated,
 * another FMU's) are refused rather than restored as a state. */
static uint64_t snapshot_checksum(const unsigned char *blob) {
    uint64_t hash = fmi2_fnv1a(FMI2_FNV1A_START, MODEL_INFO.guid, strlen(MODEL_INFO.guid));
    return fmi2_fnv1a(hash, blob, snapshot_size());
}

static size_t serialized_size(void) { return snapshot_size() + sizeof(uint64_t); }

/* fmi2Error for a failing hook of the model: its reason logged, the error state. */
static fmi2Status model_failed(Instance *inst) {
    fmi2_log(&inst->common, fmi2Error, "%s: %s", MODEL_INFO.model_identifier, inst->m.message);
    inst->common.state = FMI2_ERROR;
    return fmi2Error;
}

static void set_defaults(Instance *inst) {
    memset(inst->values, 0, n_values() * sizeof(double));
    memcpy(inst->m.parameters, MODEL_INFO.parameter_starts,
           MODEL_INFO.n_parameters * sizeof(double));
    memset(inst->m.data, 0, MODEL_INFO.data_size);
    fmi2_clock_reset(&inst->common.clock);
    inst->m.start_time = 0.0;
    inst->time = 0.0;
    inst->stale = 0;
}

/* Brings what a getter reads up to date: Model Exchange evaluates the model at the time,
 * states and inputs set since the last evaluation; Co-Simulation computes the locals after
 * a step, when the first local is read (fmi2GetReal), so that steps whose locals nobody
 * reads cost nothing. Returns 0 after a failing evaluation (its reason in m.message). */
static int refresh(Instance *inst) {
    if (inst->type == fmi2ModelExchange) {
        if (MODEL_INFO.model_exchange->evaluate(&inst->m, inst->time, NULL)) return 0;
    } else {
        MODEL_INFO.refresh_locals(&inst->m);
    }
    inst->stale = 0;
    return 1;
}

/* Model Exchange in initialisation mode: the model started from the parameters set so far
 * (fmi2ExitInitializationMode starts it again), so that the states, derivatives and
 * event indicators can be read there. Returns 0 on a refusal (logged, the error state). */
static int me_provisional_start(Instance *inst) {
    if (inst->common.state != FMI2_INITIALIZATION_MODE) return 1;
    if (MODEL_INFO.start(&inst->m)) return 0;
    inst->time = inst->m.start_time;
    inst->stale = 1;
    return 1;
}

double fmi2_last_successful_time(const Fmi2Common *c) {
    return MODEL_INFO.time(&((const Instance *)c)->m);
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
    free((char *)inst->m.resource_location);
    free(inst->values);
    free(inst->m.data);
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
    inst->values = (double *)calloc(n_values() ? n_values() : 1, sizeof(double));
    inst->m.data = calloc(MODEL_INFO.data_size ? MODEL_INFO.data_size : 1, 1);
    char *location = (char *)malloc(strlen(resources ? resources : "") + 1);
    inst->m.resource_location = location;
    if (inst->values == NULL || inst->m.data == NULL || location == NULL ||
        !fmi2_common_init(&inst->common, MODEL_INFO.model_identifier, name, cb)) {
        free_instance(inst);
        return NULL;
    }
    strcpy(location, resources ? resources : "");
    inst->logging_on = logging_on;
    inst->type = type;
    inst->m.model_exchange = type == fmi2ModelExchange;
    inst->m.inputs = inst->values;
    inst->m.outputs = inst->values + MODEL_INFO.n_inputs;
    inst->m.parameters = inst->m.outputs + MODEL_INFO.n_outputs;
    inst->m.locals = inst->m.parameters + MODEL_INFO.n_parameters;
    inst->block[FMU_INPUT] = inst->m.inputs;
    inst->block[FMU_OUTPUT] = inst->m.outputs;
    inst->block[FMU_PARAMETER] = inst->m.parameters;
    inst->block[FMU_LOCAL] = inst->m.locals;
    set_defaults(inst);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!fmi2_allowed((Fmi2Common *)inst, "fmi2FreeInstance", MASK_fmi2FreeInstance)) return;
    if (MODEL_INFO.release != NULL) MODEL_INFO.release(&inst->m);
    free_instance(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real t_start, fmi2Boolean stop_defined, fmi2Real t_stop) {
    (void)tol_defined;
    (void)tol;
    CHECK_STATE(fmi2SetupExperiment);
    fmi2_clock_setup(&inst->common.clock, t_start, stop_defined, t_stop);
    inst->m.start_time = t_start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_STATE(fmi2EnterInitializationMode);
    return fmi2_transition(&inst->common, fmi2OK, FMI2_INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_STATE(fmi2ExitInitializationMode);
    if (MODEL_INFO.start(&inst->m)) return model_failed(inst);
    if (inst->type == fmi2ModelExchange) {
        const ModelExchange *me = MODEL_INFO.model_exchange;
        if (me->start != NULL && me->start(&inst->m)) return model_failed(inst);
        inst->time = inst->m.start_time;
        if (me->evaluate(&inst->m, inst->time, NULL)) return model_failed(inst);
        inst->stale = 0;
        return fmi2_transition(&inst->common, fmi2OK, FMI2_EVENT_MODE);
    }
    inst->stale = MODEL_INFO.n_locals > 0;
    return fmi2_transition(&inst->common, fmi2OK, FMI2_STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_STATE(fmi2Terminate);
    return fmi2_transition(&inst->common, fmi2OK, FMI2_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK_STATE(fmi2Reset);
    set_defaults(inst);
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
    return inst->block[v->kind] + v->index;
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
    if (inst->stale && inst->type == fmi2ModelExchange && !refresh(inst)) {
        return model_failed(inst);
    }
    const FmuVariable *vars = MODEL_INFO.variables;
    const size_t n_vars = MODEL_INFO.n_variables;
    for (size_t i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= n_vars || vars[r].type != FMU_REAL) {
            no_slot(inst, r, FMU_REAL, "fmi2GetReal");
            return fmi2Error;
        }
        if (vars[r].kind == FMU_LOCAL && inst->stale) (void)refresh(inst); /* CS: cannot fail */
        value[i] = inst->block[vars[r].kind][vars[r].index];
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
        inst->block[vars[r].kind][vars[r].index] = value[i];
    }
    inst->stale |= (state & FMI2_ME_RUNNING) != 0; /* Model Exchange: evaluate again */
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

/* ---- FMU state: the state bit, clock, values and model data ---------------------------- */

static void save(const Instance *inst, unsigned char *blob) {
    SnapshotHeader header = {snapshot_size(), inst->common.state, inst->stale,
                             inst->common.clock, inst->time};
    memcpy(blob, &header, sizeof header);
    memcpy(blob + sizeof header, inst->values, n_values() * sizeof(double));
    memcpy(blob + sizeof header + n_values() * sizeof(double), inst->m.data,
           MODEL_INFO.data_size);
}

static int restore(Instance *inst, const unsigned char *blob) {
    SnapshotHeader header;
    memcpy(&header, blob, sizeof header);
    if (header.size != snapshot_size()) return 0;
    inst->common.state = header.state;
    inst->stale = header.stale;
    inst->common.clock = header.clock;
    inst->time = header.time;
    inst->m.start_time = header.clock.start_time;
    memcpy(inst->values, blob + sizeof header, n_values() * sizeof(double));
    memcpy(inst->m.data, blob + sizeof header + n_values() * sizeof(double),
           MODEL_INFO.data_size);
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_STATE(fmi2GetFMUstate);
    unsigned char *blob = *state ? (unsigned char *)*state : malloc(snapshot_size());
    if (blob == NULL) return fmi2_fail(&inst->common, "fmi2GetFMUstate", "out of memory");
    save(inst, blob);
    *state = blob;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK_STATE(fmi2SetFMUstate);
    if (state == NULL || !restore(inst, (const unsigned char *)state)) {
        return fmi2_fail(&inst->common, "fmi2SetFMUstate", "not a state of this FMU");
    }
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_STATE(fmi2FreeFMUstate);
    (void)inst;
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    CHECK_STATE(fmi2SerializedFMUstateSize);
    (void)inst;
    *size = serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    CHECK_STATE(fmi2SerializeFMUstate);
    if (state == NULL || size < serialized_size()) {
        return fmi2_fail(&inst->common, "fmi2SerializeFMUstate", "buffer too small");
    }
    uint64_t checksum = snapshot_checksum((const unsigned char *)state);
    memcpy(bytes, state, snapshot_size());
    memcpy(bytes + snapshot_size(), &checksum, sizeof checksum);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    CHECK_STATE(fmi2DeSerializeFMUstate);
    uint64_t checksum;
    if (bytes == NULL || state == NULL || size != serialized_size() ||
        (memcpy(&checksum, bytes + snapshot_size(), sizeof checksum),
         checksum != snapshot_checksum((const unsigned char *)bytes))) {
        return fmi2_fail(&inst->common, "fmi2DeSerializeFMUstate", "not a state of this FMU");
    }
    unsigned char *blob = *state ? (unsigned char *)*state : malloc(snapshot_size());
    if (blob == NULL) return fmi2_fail(&inst->common, "fmi2DeSerializeFMUstate", "no memory");
    memcpy(blob, bytes, snapshot_size());
    *state = blob;
    return fmi2OK;
}

/* ---- Co-Simulation --------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    CHECK_STATE(fmi2DoStep);
    if (!fmi2_step_allowed(&inst->common, t, h)) return fmi2Error;
    if (MODEL_INFO.step(&inst->m, t, h)) return model_failed(inst);
    inst->common.clock.next_point = t + h;
    inst->stale = MODEL_INFO.n_locals > 0;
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
    if (inst->type == fmi2ModelExchange && !me_provisional_start(inst)) {
        return model_failed(inst);
    }
    if (inst->common.state == FMI2_INITIALIZATION_MODE && inst->type == fmi2CoSimulation) {
        if (MODEL_INFO.start(&inst->m)) return model_failed(inst);
    }
    double t = inst->type == fmi2ModelExchange ? inst->time : MODEL_INFO.time(&inst->m);
    if (MODEL_INFO.directional(&inst->m, t, unknown, n_unknown, known, n_known, dv_known,
                               dv_unknown)) {
        return model_failed(inst);
    }
    return fmi2OK;
}

/* ---- Model Exchange ---------------------------------------------------------------------- */

/* fmi2Error for a vector of the wrong length (nx states or ni event indicators). */
static fmi2Status wrong_length(Instance *inst, const char *function, const char *what, size_t n,
                               size_t expected) {
    char reason[128];
    snprintf(reason, sizeof reason, "%s has %zu elements, the model has %zu", what, n,
             expected);
    return fmi2_fail(&inst->common, function, reason);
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
    int defined = MODEL_INFO.model_exchange->next_time_event(&inst->m, inst->time, &next);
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
    if (me->completed_step != NULL && me->completed_step(&inst->m, inst->time)) {
        *terminate_simulation = fmi2True;
        return model_failed(inst);
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK_ME(fmi2SetTime);
    if (!isfinite(time)) return fmi2_fail(&inst->common, "fmi2SetTime", "time must be finite");
    inst->time = time;
    inst->stale = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK_ME(fmi2SetContinuousStates);
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (nx != me->n_states || (nx && x == NULL)) {
        return wrong_length(inst, "fmi2SetContinuousStates", "x", nx, me->n_states);
    }
    me->set_states(&inst->m, x);
    inst->stale = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    CHECK_ME(fmi2GetDerivatives);
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (nx != me->n_states || (nx && dx == NULL)) {
        return wrong_length(inst, "fmi2GetDerivatives", "derivatives", nx, me->n_states);
    }
    if (!me_provisional_start(inst)) return model_failed(inst);
    if (me->evaluate(&inst->m, inst->time, dx)) return model_failed(inst);
    inst->stale = 0;
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t ni) {
    CHECK_ME(fmi2GetEventIndicators);
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (ni != me->n_event_indicators || (ni && z == NULL)) {
        return wrong_length(inst, "fmi2GetEventIndicators", "eventIndicators", ni,
                            me->n_event_indicators);
    }
    if (!me_provisional_start(inst)) return model_failed(inst);
    if (inst->stale && !refresh(inst)) return model_failed(inst);
    me->event_indicators(&inst->m, inst->time, z);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK_ME(fmi2GetContinuousStates);
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (nx != me->n_states || (nx && x == NULL)) {
        return wrong_length(inst, "fmi2GetContinuousStates", "x", nx, me->n_states);
    }
    if (!me_provisional_start(inst)) return model_failed(inst);
    me->get_states(&inst->m, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    CHECK_ME(fmi2GetNominalsOfContinuousStates);
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (nx != me->n_states || (nx && x_nominal == NULL)) {
        return wrong_length(inst, "fmi2GetNominalsOfContinuousStates", "x_nominal", nx,
                            me->n_states);
    }
    me->nominals(&inst->m, x_nominal);
    return fmi2OK;
}
