/*
 * The FMI 2.0 Co-Simulation API of every native FMU of the project. It knows no model
 * variable: the model supplies MODEL_INFO (model.h). Each function first tests the
 * instance's state against its mask (fmi2_states.h); an illegal call is logged and returns
 * fmi2Error, as does any failing call, which also moves the instance to the error state
 * (then only getters, state functions, fmi2Reset and fmi2FreeInstance remain).
 * A setter's check per variable is one AND of the state with the variable's settable mask
 * (generated from the variable table); fmi2DoStep checks the step size, that the
 * communication point continues the last one and the stop time (fmi2_step_refused).
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_states.h"
#include "model.h"

typedef struct {
    ModelContext m;
    unsigned state;
    Fmi2Clock clock;
    fmi2CallbackFunctions cb;
    char *name;
    int logging_on;
    double *values; /* inputs, outputs, parameters: one block */
    double *block[3]; /* the start of each kind's vector in values, by FmuKind */
} Instance;

/* A saved FMU state: the state bit, the clock, the values and the model's data. */
typedef struct {
    size_t size;
    unsigned state;
    Fmi2Clock clock;
} SnapshotHeader;

static size_t n_values(void) {
    return MODEL_INFO.n_inputs + MODEL_INFO.n_outputs + MODEL_INFO.n_parameters;
}

static size_t snapshot_size(void) {
    return sizeof(SnapshotHeader) + n_values() * sizeof(double) + MODEL_INFO.data_size;
}

/* A serialized FMU state is the snapshot and its checksum: FNV-1a (64 bits) of the FMU's
 * GUID and the snapshot, so that bytes this FMU did not serialize (altered, truncated,
 * another FMU's) are refused rather than restored as a state. */
static uint64_t snapshot_checksum(const unsigned char *blob) {
    uint64_t hash = 14695981039346656037ULL;
    for (const char *g = MODEL_INFO.guid; *g; g++) {
        hash = (hash ^ (unsigned char)*g) * 1099511628211ULL;
    }
    for (size_t i = 0; i < snapshot_size(); i++) hash = (hash ^ blob[i]) * 1099511628211ULL;
    return hash;
}

static size_t serialized_size(void) { return snapshot_size() + sizeof(uint64_t); }

static void log_message(const Instance *c, fmi2Status status, const char *fmt, ...) {
    if (c == NULL || c->cb.logger == NULL) return;
    char buf[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status,
                 status == fmi2OK ? "logAll" : "logStatusError", "%s", buf);
}

/* fmi2Error: log the reason, move to the error state. */
static fmi2Status fail(Instance *c, const char *reason) {
    log_message(c, fmi2Error, "%s: %s", MODEL_INFO.model_identifier, reason);
    c->state = FMI2_ERROR;
    return fmi2Error;
}

/* fmi2Error for a call the API refuses (not the model): model, instance, call, reason. */
static fmi2Status refuse_call(Instance *c, const char *function, const char *reason) {
    log_message(c, fmi2Error, "%s '%s': %s: %s", MODEL_INFO.model_identifier, c->name,
                function, reason);
    c->state = FMI2_ERROR;
    return fmi2Error;
}

/* The call-sequence test every function opens with. */
static int refuse(Instance *c, const char *function) {
    log_message(c, fmi2Error, FMI2_ILLEGAL_CALL, MODEL_INFO.model_identifier, c->name,
                function, fmi2_state_name(c->state));
    if (c->state != FMI2_FATAL) c->state = FMI2_ERROR;
    return 0;
}

static inline int allowed(Instance *c, const char *function, unsigned mask) {
    if (c == NULL) return 0;
    return (c->state & mask) ? 1 : refuse(c, function);
}

#define CHECK_STATE(function)                                      \
    if (!allowed((Instance *)c, #function, MASK_##function)) return fmi2Error

static void set_defaults(Instance *c) {
    memset(c->values, 0, n_values() * sizeof(double));
    memcpy(c->m.parameters, MODEL_INFO.parameter_starts,
           MODEL_INFO.n_parameters * sizeof(double));
    memset(c->m.data, 0, MODEL_INFO.data_size);
    fmi2_clock_reset(&c->clock);
    c->m.start_time = 0.0;
}

/* ---- common functions ------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    (void)n;
    (void)categories;
    CHECK_STATE(fmi2SetDebugLogging);
    ((Instance *)c)->logging_on = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging_on) {
    (void)visible;
    if (cb == NULL) return NULL;
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, MODEL_INFO.guid) != 0) {
        if (cb->logger) {
            cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                       type != fmi2CoSimulation ? "%s: only Co-Simulation is supported"
                                                : "%s: GUID mismatch",
                       MODEL_INFO.model_identifier);
        }
        return NULL;
    }
    Instance *c = (Instance *)calloc(1, sizeof(Instance));
    if (c == NULL) return NULL;
    c->values = (double *)calloc(n_values() ? n_values() : 1, sizeof(double));
    c->m.data = calloc(MODEL_INFO.data_size ? MODEL_INFO.data_size : 1, 1);
    c->name = (char *)malloc(strlen(name ? name : "") + 1);
    char *location = (char *)malloc(strlen(resources ? resources : "") + 1);
    if (c->values == NULL || c->m.data == NULL || c->name == NULL || location == NULL) {
        free(c->values);
        free(c->m.data);
        free(c->name);
        free(location);
        free(c);
        return NULL;
    }
    strcpy(c->name, name ? name : "");
    strcpy(location, resources ? resources : "");
    c->m.resource_location = location;
    c->cb = *cb;
    c->logging_on = logging_on;
    c->m.inputs = c->values;
    c->m.outputs = c->values + MODEL_INFO.n_inputs;
    c->m.parameters = c->m.outputs + MODEL_INFO.n_outputs;
    c->block[FMU_INPUT] = c->m.inputs;
    c->block[FMU_OUTPUT] = c->m.outputs;
    c->block[FMU_PARAMETER] = c->m.parameters;
    set_defaults(c);
    c->state = FMI2_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL || !allowed(inst, "fmi2FreeInstance", MASK_fmi2FreeInstance)) return;
    if (MODEL_INFO.release != NULL) MODEL_INFO.release(&inst->m);
    free((char *)inst->m.resource_location);
    free(inst->values);
    free(inst->m.data);
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real t_start, fmi2Boolean stop_defined, fmi2Real t_stop) {
    (void)tol_defined;
    (void)tol;
    CHECK_STATE(fmi2SetupExperiment);
    Instance *inst = (Instance *)c;
    inst->clock.start_time = t_start;
    inst->clock.stop_time = t_stop;
    inst->clock.stop_defined = stop_defined != fmi2False;
    inst->clock.next_point = t_start;
    inst->m.start_time = t_start;
    return fmi2OK;
}

/* A call that only moves the instance from a state of mask to the state next. */
static fmi2Status transition(fmi2Component c, const char *function, unsigned mask,
                             unsigned next) {
    if (!allowed((Instance *)c, function, mask)) return fmi2Error;
    ((Instance *)c)->state = next;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return transition(c, "fmi2EnterInitializationMode", MASK_fmi2EnterInitializationMode,
                      FMI2_INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_STATE(fmi2ExitInitializationMode);
    Instance *inst = (Instance *)c;
    if (MODEL_INFO.start(&inst->m)) return fail(inst, inst->m.message);
    inst->state = FMI2_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    return transition(c, "fmi2Terminate", MASK_fmi2Terminate, FMI2_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK_STATE(fmi2Reset);
    Instance *inst = (Instance *)c;
    set_defaults(inst);
    inst->state = FMI2_INSTANTIATED;
    return fmi2OK;
}

/* ---- getters and setters --------------------------------------------------------------- */

/* The refusals of slot and settable, out of the getters' and setters' loops. */
static double *no_slot(Instance *c, fmi2ValueReference vr, FmuType type,
                       const char *function) {
    char detail[96];
    snprintf(detail, sizeof detail, "no %s variable has value reference %u",
             type == FMU_REAL ? "Real" : "Integer", vr);
    refuse_call(c, function, detail);
    return NULL;
}

static double *not_settable(Instance *c, fmi2ValueReference vr, const char *function) {
    char detail[160];
    snprintf(detail, sizeof detail, "variable %u cannot be set in state %s (%s)", vr,
             fmi2_state_name(c->state),
             MODEL_INFO.variables[vr].kind == FMU_OUTPUT
                 ? "an output" : "a fixed parameter: only before initialisation ends");
    refuse_call(c, function, detail);
    return NULL;
}

/* The storage of value reference vr if it is a variable of type type, else NULL (logged).
 * The getters and setters run once per step and variable: a table lookup and the kind's
 * block, no branch on the kind. */
static inline double *slot(Instance *c, fmi2ValueReference vr, FmuType type,
                           const char *function) {
    if (vr >= MODEL_INFO.n_variables || MODEL_INFO.variables[vr].type != type) {
        return no_slot(c, vr, type, function);
    }
    const FmuVariable *v = &MODEL_INFO.variables[vr];
    return c->block[v->kind] + v->index;
}

/* The storage of vr if it may be set now, else NULL (logged). */
static inline double *settable(Instance *c, fmi2ValueReference vr, FmuType type,
                               const char *function) {
    double *value = slot(c, vr, type, function);
    if (value == NULL) return NULL;
    return (c->state & MODEL_INFO.variables[vr].settable) ? value
                                                          : not_settable(c, vr, function);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    CHECK_STATE(fmi2GetReal);
    Instance *inst = (Instance *)c;
    const FmuVariable *vars = MODEL_INFO.variables;
    const size_t n_vars = MODEL_INFO.n_variables;
    for (size_t i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= n_vars || vars[r].type != FMU_REAL) {
            no_slot(inst, r, FMU_REAL, "fmi2GetReal");
            return fmi2Error;
        }
        value[i] = inst->block[vars[r].kind][vars[r].index];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    CHECK_STATE(fmi2SetReal);
    Instance *inst = (Instance *)c;
    const FmuVariable *vars = MODEL_INFO.variables;
    const size_t n_vars = MODEL_INFO.n_variables;
    const unsigned state = inst->state;
    for (size_t i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= n_vars || vars[r].type != FMU_REAL || !(state & vars[r].settable)) {
            (void)settable(inst, r, FMU_REAL, "fmi2SetReal"); /* logs why: NULL here */
            return fmi2Error;
        }
        inst->block[vars[r].kind][vars[r].index] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    CHECK_STATE(fmi2GetInteger);
    for (size_t i = 0; i < n; i++) {
        const double *v = slot((Instance *)c, vr[i], FMU_INTEGER, "fmi2GetInteger");
        if (v == NULL) return fmi2Error;
        value[i] = (fmi2Integer)*v;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    CHECK_STATE(fmi2SetInteger);
    for (size_t i = 0; i < n; i++) {
        double *v = settable((Instance *)c, vr[i], FMU_INTEGER, "fmi2SetInteger");
        if (v == NULL) return fmi2Error;
        *v = (double)value[i];
    }
    return fmi2OK;
}

/* The FMUs have no Boolean and no String variable. */
static fmi2Status no_such_type(fmi2Component c, size_t n, const char *function) {
    if (n == 0) return fmi2OK;
    return refuse_call((Instance *)c, function, "no variable of this type");
}

/* fmi2Get/SetBoolean and fmi2Get/SetString: refused unless empty. */
#define NO_VARIABLES_OF(function, value_type)                                            \
    fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t n,        \
                        value_type value[]) {                                            \
        (void)vr;                                                                        \
        (void)value;                                                                     \
        CHECK_STATE(function);                                                           \
        return no_such_type(c, n, #function);                                            \
    }
NO_VARIABLES_OF(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES_OF(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES_OF(fmi2GetString, fmi2String)
NO_VARIABLES_OF(fmi2SetString, const fmi2String)

/* ---- FMU state: the state bit, clock, values and model data ---------------------------- */

static void save(const Instance *c, unsigned char *blob) {
    SnapshotHeader header = {snapshot_size(), c->state, c->clock};
    memcpy(blob, &header, sizeof header);
    memcpy(blob + sizeof header, c->values, n_values() * sizeof(double));
    memcpy(blob + sizeof header + n_values() * sizeof(double), c->m.data,
           MODEL_INFO.data_size);
}

static int restore(Instance *c, const unsigned char *blob) {
    SnapshotHeader header;
    memcpy(&header, blob, sizeof header);
    if (header.size != snapshot_size()) return 0;
    c->state = header.state;
    c->clock = header.clock;
    c->m.start_time = header.clock.start_time;
    memcpy(c->values, blob + sizeof header, n_values() * sizeof(double));
    memcpy(c->m.data, blob + sizeof header + n_values() * sizeof(double),
           MODEL_INFO.data_size);
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_STATE(fmi2GetFMUstate);
    unsigned char *blob = *state ? (unsigned char *)*state : malloc(snapshot_size());
    if (blob == NULL) return refuse_call((Instance *)c, "fmi2GetFMUstate", "out of memory");
    save((Instance *)c, blob);
    *state = blob;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK_STATE(fmi2SetFMUstate);
    if (state == NULL || !restore((Instance *)c, (const unsigned char *)state)) {
        return refuse_call((Instance *)c, "fmi2SetFMUstate", "not a state of this FMU");
    }
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK_STATE(fmi2FreeFMUstate);
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    CHECK_STATE(fmi2SerializedFMUstateSize);
    *size = serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    CHECK_STATE(fmi2SerializeFMUstate);
    if (state == NULL || size < serialized_size()) {
        return refuse_call((Instance *)c, "fmi2SerializeFMUstate", "buffer too small");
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
    if (bytes == NULL || state == NULL || size != serialized_size()
        || (memcpy(&checksum, bytes + snapshot_size(), sizeof checksum),
            checksum != snapshot_checksum((const unsigned char *)bytes))) {
        return refuse_call((Instance *)c, "fmi2DeSerializeFMUstate", "not a state of this FMU");
    }
    unsigned char *blob = *state ? (unsigned char *)*state : malloc(snapshot_size());
    if (blob == NULL) return refuse_call((Instance *)c, "fmi2DeSerializeFMUstate", "no memory");
    memcpy(blob, bytes, snapshot_size());
    *state = blob;
    return fmi2OK;
}

/* ---- not provided (the model description does not claim them) ------------------------- */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    CHECK_STATE(fmi2GetDirectionalDerivative);
    return refuse_call((Instance *)c, "fmi2GetDirectionalDerivative", "not provided");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    CHECK_STATE(fmi2SetRealInputDerivatives);
    return refuse_call((Instance *)c, "fmi2SetRealInputDerivatives", "not provided");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    CHECK_STATE(fmi2GetRealOutputDerivatives);
    return refuse_call((Instance *)c, "fmi2GetRealOutputDerivatives", "not provided");
}

/* ---- Co-Simulation --------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    (void)no_prior;
    CHECK_STATE(fmi2DoStep);
    Instance *inst = (Instance *)c;
    char why[256];
    if (fmi2_step_refused(&inst->clock, t, h, why, sizeof why)) {
        return refuse_call(inst, "fmi2DoStep", why);
    }
    if (MODEL_INFO.step(&inst->m, t, h)) return fail(inst, inst->m.message);
    inst->clock.next_point = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK_STATE(fmi2CancelStep);
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    CHECK_STATE(fmi2GetStatus);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_STATE(fmi2GetRealStatus);
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = MODEL_INFO.time(&((Instance *)c)->m);
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                fmi2Integer *value) {
    (void)s;
    (void)value;
    CHECK_STATE(fmi2GetIntegerStatus);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                fmi2Boolean *value) {
    CHECK_STATE(fmi2GetBooleanStatus);
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                               fmi2String *value) {
    (void)s;
    (void)value;
    CHECK_STATE(fmi2GetStringStatus);
    return fmi2Discard;
}
