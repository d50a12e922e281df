/*
 * Status shim, FMI 2.0 state machine and fast exchange of the project's pythonfmu FMUs
 * (EhssPlant, EhssController, the SSP's EhssSource): the FMU's linux64 binary, forwarding
 * the FMI 2.0 Co-Simulation calls to pythonfmu's library (shipped beside it as
 * <modelIdentifier>_pythonfmu.so, the file name REAL_LIBRARY). Its variables come from the
 * generated shim_variables.h (fmu_common/codegen.py: shim_header, from the variable table).
 *
 * 1. Call sequence. pythonfmu checks no call order, so this shim carries the FMI 2.0 state
 *    machine of fmu_common/c/fmi2_states.h, the one the native FMUs' API uses: every
 *    function first tests the instance's state against its mask, a setter each value
 *    reference against the variable's settable mask, fmi2DoStep its step size, that the
 *    communication point continues the last one, and the stop time. A refused call is
 *    logged through the host's logger (model, instance, call, state) and returns
 *    fmi2Error before Python is entered. Any fmi2Error moves the instance to the error
 *    state (only getters, FMU-state functions, fmi2Reset and fmi2FreeInstance remain); a
 *    saved FMU state carries the state and the clock with pythonfmu's own state, and its
 *    serialization a checksum: bytes that were not serialized by this FMU (altered,
 *    truncated, another FMU's) are fmi2Error before pythonfmu sees them.
 *
 * 2. Status. pythonfmu turns any Python exception into fmi2Fatal and destroys the Python
 *    instance, so a Python slave cannot report fmi2Error. The slave therefore never
 *    raises; it logs the cause with fmi2Error status and
 *    - returns False from do_step, which pythonfmu reports as fmi2Discard: this shim maps
 *      fmi2Discard from fmi2DoStep to fmi2Error (the slaves never legitimately discard);
 *    - sets its Integer local error variable (plant_error, controller_error; value
 *      reference SHIM_ERROR_VR) in exit_initialization_mode: this shim reads it after a
 *      successful fmi2ExitInitializationMode and returns fmi2Error when it is non-zero.
 *
 * 3. Fast exchange. pythonfmu 0.7 costs several microseconds per FMI call whatever the
 *    call does (it builds Python lists, calls the slave's methods by name and drains the
 *    log queue each time), three calls per FMU and 1 ms step. While the host is inside
 *    fmi2Instantiate (or fmi2Reset) here, the Python slave may call
 *    ehss_shim_attach(values, slot_of_vr, n_vr, step) through ctypes: `values` is the
 *    slave's own C array of its continuous Real inputs and outputs (the storage those
 *    variables live in), `slot_of_vr[vr]` the index of value reference vr in it (-1: not
 *    there) and `step` a callback doing the slave's doStep. From then on fmi2GetReal and
 *    fmi2SetReal of value references that are all in the table read and write it without
 *    entering Python, and fmi2DoStep calls `step` directly (returning an fmi2Status, plus
 *    EHSS_STEP_FLUSH_LOGS when log messages are queued: the shim then makes pythonfmu
 *    deliver them by an empty fmi2GetInteger). Any other call, and a get or set with a
 *    value reference outside the table, goes to pythonfmu as before. The attachment ends
 *    before fmi2Reset and fmi2FreeInstance hand the call on, since pythonfmu then destroys
 *    the Python object that owns the table.
 *
 * 4. Teardown. Loading pythonfmu's library and libpython, and the workarounds of
 *    pythonfmu 0.7's teardown, are pythonfmu_loader.{h,c}; workaround B (the slave's log
 *    messages delivered before pythonfmu frees its logger) is fmi2FreeInstance here.
 *
 * Logging, the refusals, the status getters and the functions the FMUs do not provide
 * are shared with the native FMUs' API (fmi2_common.{h,c}).
 *
 * Compiled into each pythonfmu FMU by fmu_common/build.py (_install_shim).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_common.h"
#include "fmu_layer.h"
#include "pythonfmu_loader.h"
#include "shim_variables.h"

/* Bit a step callback ORs into its fmi2Status when the slave has queued log messages. */
#define EHSS_STEP_FLUSH_LOGS 0x100

/* doStep of an attached slave: returns an fmi2Status, possibly | EHSS_STEP_FLUSH_LOGS. */
typedef int ehss_step_fn(double t, double h, int no_set_prior);

/* What the shim knows of each variable (shim_variables.h): by value reference, its name,
 * type and the states in which it may be set. */
typedef enum { SHIM_REAL, SHIM_INTEGER } ShimType;
typedef struct {
    const char *name;
    ShimType type;
    unsigned settable;
} ShimVariable;
#define SHIM_VARIABLE(vr, name, type, settable) [vr] = {name, type, settable},
static const ShimVariable VARIABLES[SHIM_N_VARIABLES] = {SHIM_VARIABLES(SHIM_VARIABLE)};

/* What the host holds as fmi2Component: pythonfmu's component, the FMI state and clock,
 * the host's logger and the attachment. */
typedef struct {
    Fmi2Common common;         /* first: the instance is also an Fmi2Common */
    fmi2Component real;        /* pythonfmu's instance */
    double *values;            /* the slave's exchange table; NULL: not attached */
    const int32_t *slot_of_vr; /* value reference -> index in values, -1: not there */
    uint32_t n_vr;             /* length of slot_of_vr */
    ehss_step_fn *step;        /* the slave's doStep */
} EhssInstance;

#define CHECK_STATE(function) FMI2_CHECK_STATE(EhssInstance, function)

/* A saved FMU state: pythonfmu's (a Python object) with the FMI state and the clock. */
typedef struct {
    fmi2FMUstate real;
    unsigned state;
    Fmi2Clock clock;
} ShimSnapshot;

/* The head of a serialized FMU state, before pythonfmu's bytes. The checksum of those
 * bytes keeps altered or foreign bytes from pythonfmu, which answers a state it cannot
 * decode with fmi2Fatal and destroys its Python object: such bytes are fmi2Error here. */
typedef struct {
    char magic[8];
    uint64_t size;     /* of the whole serialization */
    uint64_t checksum; /* FNV-1a of the head (this field 0) and the bytes after it */
    unsigned state;
    Fmi2Clock clock;
} SerialHeader;
static const char SERIAL_MAGIC[8] = "EHSSSHM2";

/* The checksum of a serialization: its head with the checksum field 0, then the rest. */
static uint64_t serial_checksum(SerialHeader head, const fmi2Byte bytes[], size_t size) {
    head.checksum = 0;
    return fmu_fnv1a(fmu_fnv1a(FMU_FNV1A_START, &head, sizeof head), bytes + sizeof head,
                     size - sizeof head);
}

/* The instance being created (fmi2Instantiate) or re-created (fmi2Reset) by this thread. */
static __thread EhssInstance *attaching = NULL;

/* Are vr[0 .. n) variables of this type (and, setting, settable now)? Else fmi2Error. */
static int variables_ok(EhssInstance *inst, const fmi2ValueReference vr[], size_t n,
                        ShimType type, int setting, const char *function) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= SHIM_N_VARIABLES || VARIABLES[vr[i]].type != type) {
            fmi2_refuse_variable(&inst->common, function, vr[i],
                                 type == SHIM_REAL ? "Real" : "Integer");
            return 0;
        }
        if (setting && !(VARIABLES[vr[i]].settable & inst->common.state)) {
            fmi2_refuse_setting(&inst->common, function, vr[i], VARIABLES[vr[i]].name);
            return 0;
        }
    }
    return 1;
}

/* ---- instances ----------------------------------------------------------------------------
 */

/* Make pythonfmu deliver the slave's queued log messages: it drains the queue on any call. */
static void flush_logs(EhssInstance *inst) {
    const fmi2ValueReference none = 0;
    fmi2Integer unused = 0;
    (void)real_fmi2GetInteger(inst->real, &none, 0, &unused);
}

double fmi2_last_successful_time(const Fmi2Common *c) { return c->clock.next_point; }

const char *fmi2GetTypesPlatform(void) {
    return pythonfmu_load_error() == NULL ? real_fmi2GetTypesPlatform() : fmi2TypesPlatform;
}

const char *fmi2GetVersion(void) {
    return pythonfmu_load_error() == NULL ? real_fmi2GetVersion() : fmi2Version;
}

/* Called by the Python slave (ctypes) from its constructor, i.e. inside fmi2Instantiate
 * or fmi2Reset of this library. Returns 1 when attached, 0 when no instance of this
 * library is being created by the calling thread (the slave then stays on pythonfmu's
 * path). */
int ehss_shim_attach(double *values, const int32_t *slot_of_vr, uint32_t n_vr,
                     ehss_step_fn *step) {
    EhssInstance *inst = attaching;
    if (inst == NULL || values == NULL || slot_of_vr == NULL || step == NULL) return 0;
    inst->values = values;
    inst->slot_of_vr = slot_of_vr;
    inst->n_vr = n_vr;
    inst->step = step;
    return 1;
}

static void detach(EhssInstance *inst) {
    inst->values = NULL;
    inst->slot_of_vr = NULL;
    inst->n_vr = 0;
    inst->step = NULL;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    const char *load_error = pythonfmu_load_error();
    if (load_error != NULL) {
        fmi2_instantiate_refused(functions, instanceName, SHIM_MODEL_IDENTIFIER, fmi2Fatal,
                                 load_error);
        return NULL;
    }
    if (functions == NULL || functions->logger == NULL) return NULL;
    EhssInstance *inst = calloc(1, sizeof *inst);
    if (inst == NULL ||
        !fmi2_common_init(&inst->common, SHIM_MODEL_IDENTIFIER, instanceName, functions)) {
        free(inst);
        fmi2_instantiate_refused(functions, instanceName, SHIM_MODEL_IDENTIFIER, fmi2Fatal,
                                 "out of memory");
        return NULL;
    }
    pythonfmu_instantiate_begin();
    attaching = inst;
    inst->real = real_fmi2Instantiate(instanceName, fmuType, guid, resources, functions,
                                      visible, loggingOn);
    attaching = NULL;
    pythonfmu_instantiate_end();
    if (inst->real == NULL) {
        fmi2_common_free(&inst->common);
        free(inst);
        return NULL;
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    EhssInstance *inst = (EhssInstance *)c;
    if (!fmi2_allowed((Fmi2Common *)inst, "fmi2FreeInstance", MASK_fmi2FreeInstance)) return;
    detach(inst);
    flush_logs(inst); /* workaround B: while pythonfmu's logger is alive */
    real_fmi2FreeInstance(inst->real);
    fmi2_common_free(&inst->common);
    free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    CHECK_STATE(fmi2SetDebugLogging);
    return fmi2_escalate(&inst->common,
                         real_fmi2SetDebugLogging(inst->real, on, n, categories));
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
    CHECK_STATE(fmi2SetupExperiment);
    fmi2Status status =
        real_fmi2SetupExperiment(inst->real, tolDefined, tol, start, stopDefined, stop);
    if (status <= fmi2Warning) fmi2_clock_setup(&inst->common.clock, start, stopDefined, stop);
    return fmi2_escalate(&inst->common, status);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_STATE(fmi2EnterInitializationMode);
    return fmi2_transition(&inst->common, real_fmi2EnterInitializationMode(inst->real),
                           FMI2_INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_STATE(fmi2ExitInitializationMode);
    fmi2Status status = real_fmi2ExitInitializationMode(inst->real);
    if (status <= fmi2Warning && SHIM_ERROR_VR >= 0) {
        const fmi2ValueReference vr = (fmi2ValueReference)SHIM_ERROR_VR;
        fmi2Integer error = 0;
        fmi2Status got = real_fmi2GetInteger(inst->real, &vr, 1, &error);
        if (got != fmi2OK) return fmi2_escalate(&inst->common, got);
        if (error != 0)
            return fmi2_escalate(&inst->common, fmi2Error); /* the slave logged why */
    }
    if (status <= fmi2Warning) inst->common.clock.next_point = inst->common.clock.start_time;
    return fmi2_transition(&inst->common, status, FMI2_STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_STATE(fmi2Terminate);
    return fmi2_transition(&inst->common, real_fmi2Terminate(inst->real), FMI2_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK_STATE(fmi2Reset);
    detach(inst);
    attaching = inst;
    fmi2Status status = real_fmi2Reset(inst->real);
    attaching = NULL;
    if (status <= fmi2Warning) fmi2_clock_reset(&inst->common.clock);
    return fmi2_transition(&inst->common, status, FMI2_INSTANTIATED);
}

/* ---- getters and setters ------------------------------------------------------------------
 */

/* All value references of vr[0..n) in the table? */
static int all_in_table(const EhssInstance *inst, const fmi2ValueReference vr[], size_t n) {
    if (inst->values == NULL) return 0;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= inst->n_vr || inst->slot_of_vr[vr[i]] < 0) return 0;
    }
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    CHECK_STATE(fmi2GetReal);
    if (all_in_table(inst, vr, n)) {
        const double *values = inst->values;
        const int32_t *slot = inst->slot_of_vr;
        for (size_t i = 0; i < n; i++) v[i] = values[slot[vr[i]]];
        return fmi2OK;
    }
    if (!variables_ok(inst, vr, n, SHIM_REAL, 0, "fmi2GetReal")) return fmi2Error;
    return fmi2_escalate(&inst->common, real_fmi2GetReal(inst->real, vr, n, v));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    CHECK_STATE(fmi2SetReal);
    if (all_in_table(inst, vr, n)) {
        const unsigned state = inst->common.state;
        for (size_t i = 0; i < n; i++) {
            if (!(VARIABLES[vr[i]].settable & state)) {
                variables_ok(inst, vr, n, SHIM_REAL, 1, "fmi2SetReal"); /* logs the reason */
                return fmi2Error;
            }
        }
        double *values = inst->values;
        const int32_t *slot = inst->slot_of_vr;
        for (size_t i = 0; i < n; i++) values[slot[vr[i]]] = v[i];
        return fmi2OK;
    }
    if (!variables_ok(inst, vr, n, SHIM_REAL, 1, "fmi2SetReal")) return fmi2Error;
    return fmi2_escalate(&inst->common, real_fmi2SetReal(inst->real, vr, n, v));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer v[]) {
    CHECK_STATE(fmi2GetInteger);
    if (!variables_ok(inst, vr, n, SHIM_INTEGER, 0, "fmi2GetInteger")) return fmi2Error;
    return fmi2_escalate(&inst->common, real_fmi2GetInteger(inst->real, vr, n, v));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer v[]) {
    CHECK_STATE(fmi2SetInteger);
    if (!variables_ok(inst, vr, n, SHIM_INTEGER, 1, "fmi2SetInteger")) return fmi2Error;
    return fmi2_escalate(&inst->common, real_fmi2SetInteger(inst->real, vr, n, v));
}

/* ---- FMU state: pythonfmu's, the FMI state and the clock ----------------------------------
 */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    CHECK_STATE(fmi2GetFMUstate);
    if (s == NULL)
        return fmi2_fail(&inst->common, "fmi2GetFMUstate", "no place for the state (NULL)");
    ShimSnapshot *snap = *s;
    int fresh = snap == NULL;
    if (fresh && (snap = calloc(1, sizeof *snap)) == NULL) {
        return fmi2_fail(&inst->common, "fmi2GetFMUstate", "out of memory");
    }
    if (snap->real != NULL) { /* updating a state: pythonfmu always makes a new one */
        real_fmi2FreeFMUstate(inst->real, &snap->real);
        snap->real = NULL;
    }
    fmi2Status status = real_fmi2GetFMUstate(inst->real, &snap->real);
    if (status > fmi2Warning) {
        if (fresh) free(snap);
        return fmi2_escalate(&inst->common, status);
    }
    snap->state = inst->common.state;
    snap->clock = inst->common.clock;
    *s = snap;
    return status;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    CHECK_STATE(fmi2SetFMUstate);
    const ShimSnapshot *snap = s;
    if (snap == NULL || snap->real == NULL) {
        return fmi2_fail(&inst->common, "fmi2SetFMUstate", "not a state of this FMU");
    }
    fmi2Status status = real_fmi2SetFMUstate(inst->real, snap->real);
    if (status > fmi2Warning) return fmi2_escalate(&inst->common, status);
    inst->common.state = snap->state;
    inst->common.clock = snap->clock;
    return status;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    CHECK_STATE(fmi2FreeFMUstate);
    if (s == NULL || *s == NULL) return fmi2OK;
    ShimSnapshot *snap = *s;
    fmi2Status status = fmi2OK;
    if (snap->real != NULL) status = real_fmi2FreeFMUstate(inst->real, &snap->real);
    free(snap);
    *s = NULL;
    return fmi2_escalate(&inst->common, status);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    CHECK_STATE(fmi2SerializedFMUstateSize);
    const ShimSnapshot *snap = s;
    if (snap == NULL || size == NULL) {
        return fmi2_fail(&inst->common, "fmi2SerializedFMUstateSize",
                         "not a state of this FMU");
    }
    size_t real_size = 0;
    fmi2Status status = real_fmi2SerializedFMUstateSize(inst->real, snap->real, &real_size);
    if (status > fmi2Warning) return fmi2_escalate(&inst->common, status);
    *size = sizeof(SerialHeader) + real_size;
    return status;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[],
                                 size_t size) {
    CHECK_STATE(fmi2SerializeFMUstate);
    const ShimSnapshot *snap = s;
    if (snap == NULL || bytes == NULL || size < sizeof(SerialHeader)) {
        return fmi2_fail(&inst->common, "fmi2SerializeFMUstate",
                         "buffer too small or no state");
    }
    SerialHeader head;
    memset(&head, 0, sizeof head);
    memcpy(head.magic, SERIAL_MAGIC, sizeof head.magic);
    head.size = size;
    head.state = snap->state;
    head.clock = snap->clock;
    fmi2Status status = real_fmi2SerializeFMUstate(inst->real, snap->real, bytes + sizeof head,
                                                   size - sizeof head);
    if (status > fmi2Warning) return fmi2_escalate(&inst->common, status);
    head.checksum = serial_checksum(head, bytes, size);
    memcpy(bytes, &head, sizeof head);
    return status;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *s) {
    CHECK_STATE(fmi2DeSerializeFMUstate);
    SerialHeader head;
    if (s == NULL || bytes == NULL || size < sizeof head ||
        (memcpy(&head, bytes, sizeof head), memcmp(head.magic, SERIAL_MAGIC, 8) != 0) ||
        head.size != size || head.checksum != serial_checksum(head, bytes, size)) {
        return fmi2_fail(&inst->common, "fmi2DeSerializeFMUstate",
                         "not a serialized state of this FMU");
    }
    ShimSnapshot *snap = *s;
    int fresh = snap == NULL;
    if (fresh && (snap = calloc(1, sizeof *snap)) == NULL) {
        return fmi2_fail(&inst->common, "fmi2DeSerializeFMUstate", "out of memory");
    }
    if (snap->real != NULL) {
        real_fmi2FreeFMUstate(inst->real, &snap->real);
        snap->real = NULL;
    }
    fmi2Status status = real_fmi2DeSerializeFMUstate(inst->real, bytes + sizeof head,
                                                     size - sizeof head, &snap->real);
    if (status > fmi2Warning) {
        if (fresh) free(snap);
        return fmi2_escalate(&inst->common, status);
    }
    snap->state = head.state;
    snap->clock = head.clock;
    *s = snap;
    return status;
}

/* ---- Co-Simulation -------------------------------------------------------------------------
 */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    CHECK_STATE(fmi2DoStep);
    if (!fmi2_step_allowed(&inst->common, t, h)) return fmi2Error;
    fmi2Status status;
    if (inst->step != NULL) {
        int result = inst->step(t, h, noSetPrior);
        if (result & EHSS_STEP_FLUSH_LOGS) flush_logs(inst);
        status = (fmi2Status)(result & ~EHSS_STEP_FLUSH_LOGS);
    } else {
        status = real_fmi2DoStep(inst->real, t, h, noSetPrior);
    }
    if (status == fmi2Discard) status = fmi2Error; /* the slave logged why */
    if (status <= fmi2Warning) inst->common.clock.next_point = t + h;
    return fmi2_escalate(&inst->common, status);
}

/* Not provided by the pythonfmu FMUs (their model descriptions do not claim it). */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) {
    (void)u;
    (void)nu;
    (void)z;
    (void)nz;
    (void)du;
    (void)dz;
    FMI2_CHECK_STATE(Fmi2Common, fmi2GetDirectionalDerivative);
    return fmi2_fail(inst, "fmi2GetDirectionalDerivative", "not provided");
}
