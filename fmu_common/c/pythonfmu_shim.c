/*
 * Status shim and fast exchange of the project's pythonfmu FMUs (EhssPlant,
 * EhssController): the FMU's linux64 binary, forwarding every FMI 2.0 Co-Simulation call
 * to pythonfmu's library (shipped beside it as <modelIdentifier>_pythonfmu.so, the file
 * name REAL_LIBRARY).
 *
 * 1. Status. pythonfmu turns any Python exception into fmi2Fatal and destroys the Python
 *    instance, so a Python slave cannot report fmi2Error. The slave therefore never
 *    raises; it logs the cause with fmi2Error status and
 *    - returns False from do_step, which pythonfmu reports as fmi2Discard: this shim maps
 *      fmi2Discard from fmi2DoStep to fmi2Error (the slaves never legitimately discard);
 *    - sets its Integer local error variable (plant_error, controller_error; value
 *      reference EHSS_ERROR_VR, given at compile time) in exit_initialization_mode: this
 *      shim reads it after a successful fmi2ExitInitializationMode and returns fmi2Error
 *      when it is non-zero.
 *
 * 2. Fast exchange. pythonfmu 0.7 costs several microseconds per FMI call whatever the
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
 *    deliver them by a cheap fmi2GetInteger of the error variable). Any other call, and a
 *    get or set with a value reference outside the table, goes to pythonfmu unchanged.
 *    The attachment ends before fmi2Reset and fmi2FreeInstance hand the call on, since
 *    pythonfmu then destroys the Python object that owns the table.
 *
 * Compiled and installed as the linux64 binary by fmu_common/build.py (_install_shim, part
 * of build_pythonfmu), which both plant_fmu/build.py and controller_fmu/build.py call.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef EHSS_ERROR_VR
#error "compile with -DEHSS_ERROR_VR=<value reference of the Integer error variable>"
#endif

/* File name of pythonfmu's library beside this one, e.g. -DREAL_LIBRARY='"X_pythonfmu.so"'. */
#ifndef REAL_LIBRARY
#error "compile with -DREAL_LIBRARY=\"<modelIdentifier>_pythonfmu.so\""
#endif

static void *real_lib = NULL;
static char load_error[8192] = "";

/* Bit a step callback ORs into its fmi2Status when the slave has queued log messages. */
#define EHSS_STEP_FLUSH_LOGS 0x100

/* doStep of an attached slave: returns an fmi2Status, possibly | EHSS_STEP_FLUSH_LOGS. */
typedef int ehss_step_fn(double t, double h, int no_set_prior);

/* What the host holds as fmi2Component: pythonfmu's component and the attachment. */
typedef struct {
    fmi2Component real;          /* pythonfmu's instance */
    double *values;              /* the slave's exchange table; NULL: not attached */
    const int32_t *slot_of_vr;   /* value reference -> index in values, -1: not there */
    uint32_t n_vr;               /* length of slot_of_vr */
    ehss_step_fn *step;          /* the slave's doStep */
} EhssInstance;

/* The instance being created (fmi2Instantiate) or re-created (fmi2Reset) by this thread. */
static __thread EhssInstance *attaching = NULL;

#define INNER(c) (((EhssInstance *)(c))->real)

#define REAL(name) static name##TYPE *real_##name = NULL;
REAL(fmi2GetTypesPlatform) REAL(fmi2GetVersion) REAL(fmi2SetDebugLogging)
REAL(fmi2Instantiate) REAL(fmi2FreeInstance) REAL(fmi2SetupExperiment)
REAL(fmi2EnterInitializationMode) REAL(fmi2ExitInitializationMode) REAL(fmi2Terminate)
REAL(fmi2Reset) REAL(fmi2GetReal) REAL(fmi2GetInteger) REAL(fmi2GetBoolean)
REAL(fmi2GetString) REAL(fmi2SetReal) REAL(fmi2SetInteger) REAL(fmi2SetBoolean)
REAL(fmi2SetString) REAL(fmi2GetFMUstate) REAL(fmi2SetFMUstate) REAL(fmi2FreeFMUstate)
REAL(fmi2SerializedFMUstateSize) REAL(fmi2SerializeFMUstate) REAL(fmi2DeSerializeFMUstate)
REAL(fmi2GetDirectionalDerivative) REAL(fmi2SetRealInputDerivatives)
REAL(fmi2GetRealOutputDerivatives) REAL(fmi2DoStep) REAL(fmi2CancelStep)
REAL(fmi2GetStatus) REAL(fmi2GetRealStatus) REAL(fmi2GetIntegerStatus)
REAL(fmi2GetBooleanStatus) REAL(fmi2GetStringStatus)
#undef REAL

static int resolve_all(void)
{
#define RESOLVE(name)                                                         \
    *(void **)(&real_##name) = dlsym(real_lib, #name); /* POSIX dlsym idiom */ \
    if (real_##name == NULL) {                                                \
        snprintf(load_error, sizeof load_error, "missing symbol %s", #name);  \
        return 0;                                                             \
    }
    RESOLVE(fmi2GetTypesPlatform) RESOLVE(fmi2GetVersion) RESOLVE(fmi2SetDebugLogging)
    RESOLVE(fmi2Instantiate) RESOLVE(fmi2FreeInstance) RESOLVE(fmi2SetupExperiment)
    RESOLVE(fmi2EnterInitializationMode) RESOLVE(fmi2ExitInitializationMode)
    RESOLVE(fmi2Terminate) RESOLVE(fmi2Reset) RESOLVE(fmi2GetReal) RESOLVE(fmi2GetInteger)
    RESOLVE(fmi2GetBoolean) RESOLVE(fmi2GetString) RESOLVE(fmi2SetReal)
    RESOLVE(fmi2SetInteger) RESOLVE(fmi2SetBoolean) RESOLVE(fmi2SetString)
    RESOLVE(fmi2GetFMUstate) RESOLVE(fmi2SetFMUstate) RESOLVE(fmi2FreeFMUstate)
    RESOLVE(fmi2SerializedFMUstateSize) RESOLVE(fmi2SerializeFMUstate)
    RESOLVE(fmi2DeSerializeFMUstate) RESOLVE(fmi2GetDirectionalDerivative)
    RESOLVE(fmi2SetRealInputDerivatives) RESOLVE(fmi2GetRealOutputDerivatives)
    RESOLVE(fmi2DoStep) RESOLVE(fmi2CancelStep) RESOLVE(fmi2GetStatus)
    RESOLVE(fmi2GetRealStatus) RESOLVE(fmi2GetIntegerStatus) RESOLVE(fmi2GetBooleanStatus)
    RESOLVE(fmi2GetStringStatus)
#undef RESOLVE
    return 1;
}

__attribute__((constructor)) static void load_real_library(void)
{
    Dl_info info;
    char path[4096];
    if (dladdr((void *)&real_lib, &info) == 0 || info.dli_fname == NULL) {
        snprintf(load_error, sizeof load_error, "dladdr failed");
        return;
    }
    strncpy(path, info.dli_fname, sizeof path - 1);
    path[sizeof path - 1] = '\0';
    char *slash = strrchr(path, '/');
    size_t dir_len = slash ? (size_t)(slash - path + 1) : 0;
    if (dir_len + strlen(REAL_LIBRARY) + 1 > sizeof path) {
        snprintf(load_error, sizeof load_error, "path too long");
        return;
    }
    strcpy(path + dir_len, REAL_LIBRARY);
    real_lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (real_lib == NULL) {
        snprintf(load_error, sizeof load_error, "cannot load %s: %s", path, dlerror());
        return;
    }
    if (!resolve_all()) {
        dlclose(real_lib);
        real_lib = NULL;
    }
}

__attribute__((destructor)) static void unload_real_library(void)
{
    if (real_lib != NULL) {
        dlclose(real_lib);
        real_lib = NULL;
    }
}

const char *fmi2GetTypesPlatform(void)
{
    return real_lib ? real_fmi2GetTypesPlatform() : fmi2TypesPlatform;
}

const char *fmi2GetVersion(void) { return real_lib ? real_fmi2GetVersion() : fmi2Version; }

/* Called by the Python slave (ctypes) from its constructor, i.e. inside fmi2Instantiate
 * or fmi2Reset of this library. Returns 1 when attached, 0 when no instance of this
 * library is being created by the calling thread (the slave then stays on pythonfmu's
 * path). */
int ehss_shim_attach(double *values, const int32_t *slot_of_vr, uint32_t n_vr,
                     ehss_step_fn *step)
{
    EhssInstance *inst = attaching;
    if (inst == NULL || values == NULL || slot_of_vr == NULL || step == NULL) return 0;
    inst->values = values;
    inst->slot_of_vr = slot_of_vr;
    inst->n_vr = n_vr;
    inst->step = step;
    return 1;
}

static void detach(EhssInstance *inst)
{
    inst->values = NULL;
    inst->slot_of_vr = NULL;
    inst->n_vr = 0;
    inst->step = NULL;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    if (real_lib == NULL) {
        if (functions != NULL && functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal,
                              "logStatusFatal", load_error);
        }
        return NULL;
    }
    EhssInstance *inst = calloc(1, sizeof *inst);
    if (inst == NULL) {
        if (functions != NULL && functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal,
                              "logStatusFatal", "out of memory");
        }
        return NULL;
    }
    attaching = inst;
    inst->real = real_fmi2Instantiate(instanceName, fmuType, guid, resources, functions,
                                      visible, loggingOn);
    attaching = NULL;
    if (inst->real == NULL) {
        free(inst);
        return NULL;
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (c == NULL) return;
    EhssInstance *inst = c;
    detach(inst);
    real_fmi2FreeInstance(inst->real);
    free(inst);
}

fmi2Status fmi2Reset(fmi2Component c)
{
    EhssInstance *inst = c;
    detach(inst);
    attaching = inst;
    fmi2Status status = real_fmi2Reset(inst->real);
    attaching = NULL;
    return status;
}

/* All value references of vr[0..n) in the table? */
static int all_in_table(const EhssInstance *inst, const fmi2ValueReference vr[], size_t n)
{
    if (inst->values == NULL) return 0;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= inst->n_vr || inst->slot_of_vr[vr[i]] < 0) return 0;
    }
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    EhssInstance *inst = c;
    if (!all_in_table(inst, vr, n)) return real_fmi2GetReal(inst->real, vr, n, v);
    const double *values = inst->values;
    const int32_t *slot = inst->slot_of_vr;
    for (size_t i = 0; i < n; i++) v[i] = values[slot[vr[i]]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[])
{
    EhssInstance *inst = c;
    if (!all_in_table(inst, vr, n)) return real_fmi2SetReal(inst->real, vr, n, v);
    double *values = inst->values;
    const int32_t *slot = inst->slot_of_vr;
    for (size_t i = 0; i < n; i++) values[slot[vr[i]]] = v[i];
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    fmi2Status status = real_fmi2ExitInitializationMode(INNER(c));
    if (status == fmi2OK || status == fmi2Warning) {
        const fmi2ValueReference vr = EHSS_ERROR_VR;
        fmi2Integer error = 0;
        fmi2Status got = real_fmi2GetInteger(INNER(c), &vr, 1, &error);
        if (got != fmi2OK) return got;
        if (error != 0) return fmi2Error;
    }
    return status;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    EhssInstance *inst = c;
    if (inst->step != NULL) {
        int result = inst->step(t, h, noSetPrior);
        if (result & EHSS_STEP_FLUSH_LOGS) {  /* pythonfmu delivers the queue on any call */
            const fmi2ValueReference vr = EHSS_ERROR_VR;
            fmi2Integer error = 0;
            real_fmi2GetInteger(inst->real, &vr, 1, &error);
        }
        result &= ~EHSS_STEP_FLUSH_LOGS;
        return result == fmi2Discard ? fmi2Error : (fmi2Status)result;
    }
    fmi2Status status = real_fmi2DoStep(inst->real, t, h, noSetPrior);
    return status == fmi2Discard ? fmi2Error : status;
}

/* Plain pass-through of everything else. */
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[])
{ return real_fmi2SetDebugLogging(INNER(c), on, n, categories); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop)
{ return real_fmi2SetupExperiment(INNER(c), tolDefined, tol, start, stopDefined, stop); }
fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{ return real_fmi2EnterInitializationMode(INNER(c)); }
fmi2Status fmi2Terminate(fmi2Component c) { return real_fmi2Terminate(INNER(c)); }
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer v[])
{ return real_fmi2GetInteger(INNER(c), vr, n, v); }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean v[])
{ return real_fmi2GetBoolean(INNER(c), vr, n, v); }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2String v[])
{ return real_fmi2GetString(INNER(c), vr, n, v); }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer v[])
{ return real_fmi2SetInteger(INNER(c), vr, n, v); }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean v[])
{ return real_fmi2SetBoolean(INNER(c), vr, n, v); }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2String v[])
{ return real_fmi2SetString(INNER(c), vr, n, v); }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return real_fmi2GetFMUstate(INNER(c), s); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return real_fmi2SetFMUstate(INNER(c), s); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{ return real_fmi2FreeFMUstate(INNER(c), s); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size)
{ return real_fmi2SerializedFMUstateSize(INNER(c), s, size); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size)
{ return real_fmi2SerializeFMUstate(INNER(c), s, b, size); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size,
                                   fmi2FMUstate *s)
{ return real_fmi2DeSerializeFMUstate(INNER(c), b, size, s); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[])
{ return real_fmi2GetDirectionalDerivative(INNER(c), u, nu, z, nz, du, dz); }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real v[])
{ return real_fmi2SetRealInputDerivatives(INNER(c), vr, n, order, v); }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real v[])
{ return real_fmi2GetRealOutputDerivatives(INNER(c), vr, n, order, v); }
fmi2Status fmi2CancelStep(fmi2Component c) { return real_fmi2CancelStep(INNER(c)); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v)
{ return real_fmi2GetStatus(INNER(c), k, v); }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{ return real_fmi2GetRealStatus(INNER(c), k, v); }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v)
{ return real_fmi2GetIntegerStatus(INNER(c), k, v); }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{ return real_fmi2GetBooleanStatus(INNER(c), k, v); }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v)
{ return real_fmi2GetStringStatus(INNER(c), k, v); }
