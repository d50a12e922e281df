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
 * 4. Teardown (pythonfmu 0.7, docs/interop.md, "pythonfmu's teardown"):
 *    A. The interpreter belongs to the shim and is never finalised. Where the host has no
 *       Python loaded (a C or C++ host), the shim loads libpython itself (EHSS_LIBPYTHON
 *       from the environment, else the build interpreter's, then the other 3.x versions),
 *       so no LD_PRELOAD is needed, and initialises it before pythonfmu's first instance:
 *       pythonfmu then never calls Py_Finalize, which it would do at process exit before
 *       a host's own late frees (a static or atexit owner then enters a dead interpreter).
 *    B. fmi2FreeInstance first lets pythonfmu deliver the slave's queued log messages:
 *       pythonfmu deletes its logger before the slave, whose destructor would deliver them
 *       through the deleted logger (instantiate + free with nothing between crashed).
 *    C. After each fmi2Instantiate the shim calls pythonfmu's finalizePythonInterpreter(),
 *       which only empties its global shared_ptr<PyState> here (the interpreter is not
 *       pythonfmu's, by A): at process exit pythonfmu destroys that shared_ptr twice (a
 *       C++ static destructor, then its ELF destructor), a double free that aborted hosts
 *       at exit now and then; empty, both are no-ops. The instances keep their own
 *       reference to the PyState.
 *    The entry module fmu_common/pythonfmu_entry.py (Python) removes pythonfmu's leak of
 *    about 35 kB per instance.
 *
 * Compiled into each pythonfmu FMU by fmu_common/build.py (_install_shim).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_states.h"
#include "shim_variables.h"

/* File name of pythonfmu's library beside this one, e.g. -DREAL_LIBRARY='"X_pythonfmu.so"'. */
#ifndef REAL_LIBRARY
#error "compile with -DREAL_LIBRARY=\"<modelIdentifier>_pythonfmu.so\""
#endif

/* Name of the build interpreter's shared libpython, e.g. "libpython3.11.so.1.0". */
#ifndef EHSS_LIBPYTHON
#error "compile with -DEHSS_LIBPYTHON=\"libpython3.X.so.1.0\""
#endif

static void *real_lib = NULL;
static char load_error[8192] = "";

/* The Python C API the shim calls (found in the process once libpython is loaded). */
typedef int py_is_initialized_fn(void);
typedef void py_initialize_ex_fn(int);
typedef void *py_eval_save_thread_fn(void);
static py_is_initialized_fn *py_is_initialized = NULL;
/* pythonfmu's extern "C" finalizePythonInterpreter (workaround C); NULL if absent. */
static void (*real_finalize_python)(void) = NULL;
/* Serialises fmi2Instantiate: Python's start and pythonfmu's global PyState. */
static pthread_mutex_t instantiate_lock = PTHREAD_MUTEX_INITIALIZER;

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
    fmi2Component real;          /* pythonfmu's instance */
    unsigned state;              /* one Fmi2State bit */
    Fmi2Clock clock;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    char *name;                  /* instance name */
    double *values;              /* the slave's exchange table; NULL: not attached */
    const int32_t *slot_of_vr;   /* value reference -> index in values, -1: not there */
    uint32_t n_vr;               /* length of slot_of_vr */
    ehss_step_fn *step;          /* the slave's doStep */
} EhssInstance;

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
    uint64_t size; /* of the whole serialization */
    uint64_t checksum; /* FNV-1a of the head (this field 0) and the bytes after it */
    unsigned state;
    Fmi2Clock clock;
} SerialHeader;
static const char SERIAL_MAGIC[8] = "EHSSSHM2";

/* FNV-1a, 64 bits, continued from hash over bytes[0 .. n). */
static uint64_t fnv1a(uint64_t hash, const void *bytes, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        hash ^= ((const unsigned char *)bytes)[i];
        hash *= 1099511628211ULL;
    }
    return hash;
}

/* The checksum of a serialization: its head with the checksum field 0, then the rest. */
static uint64_t serial_checksum(SerialHeader head, const fmi2Byte bytes[], size_t size)
{
    head.checksum = 0;
    return fnv1a(fnv1a(14695981039346656037ULL, &head, sizeof head), bytes + sizeof head,
                 size - sizeof head);
}

/* The instance being created (fmi2Instantiate) or re-created (fmi2Reset) by this thread. */
static __thread EhssInstance *attaching = NULL;

#define REAL(name) static name##TYPE *real_##name = NULL;
REAL(fmi2GetTypesPlatform) REAL(fmi2GetVersion) REAL(fmi2SetDebugLogging)
REAL(fmi2Instantiate) REAL(fmi2FreeInstance) REAL(fmi2SetupExperiment)
REAL(fmi2EnterInitializationMode) REAL(fmi2ExitInitializationMode) REAL(fmi2Terminate)
REAL(fmi2Reset) REAL(fmi2GetReal) REAL(fmi2GetInteger) REAL(fmi2SetReal)
REAL(fmi2SetInteger) REAL(fmi2GetFMUstate) REAL(fmi2SetFMUstate) REAL(fmi2FreeFMUstate)
REAL(fmi2SerializedFMUstateSize) REAL(fmi2SerializeFMUstate) REAL(fmi2DeSerializeFMUstate)
REAL(fmi2DoStep)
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
    RESOLVE(fmi2SetReal) RESOLVE(fmi2SetInteger) RESOLVE(fmi2GetFMUstate)
    RESOLVE(fmi2SetFMUstate) RESOLVE(fmi2FreeFMUstate) RESOLVE(fmi2SerializedFMUstateSize)
    RESOLVE(fmi2SerializeFMUstate) RESOLVE(fmi2DeSerializeFMUstate) RESOLVE(fmi2DoStep)
#undef RESOLVE
    return 1;
}

/* Workaround A, first half: a process without Python gets libpython (global symbols, so
 * that pythonfmu's library, which does not link it, resolves against it). Returns 0 with
 * the reason in load_error if none can be loaded. */
static int load_python(void)
{
    *(void **)(&py_is_initialized) = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (py_is_initialized != NULL) return 1; /* a Python host, or a preloaded libpython */
    const char *names[6] = {getenv("EHSS_LIBPYTHON"), EHSS_LIBPYTHON, "libpython3.13.so.1.0",
                            "libpython3.12.so.1.0", "libpython3.11.so.1.0",
                            "libpython3.10.so.1.0"};
    size_t used = (size_t)snprintf(load_error, sizeof load_error,
                                   "no shared libpython 3.10 to 3.13 could be loaded "
                                   "(set EHSS_LIBPYTHON to its path):");
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        if (names[i] == NULL || names[i][0] == '\0') continue;
        void *python = dlopen(names[i], RTLD_NOW | RTLD_GLOBAL);
        if (python != NULL) {
            *(void **)(&py_is_initialized) = dlsym(python, "Py_IsInitialized");
            if (py_is_initialized != NULL) return 1;
        }
        if (used < sizeof load_error) {
            used += (size_t)snprintf(load_error + used, sizeof load_error - used, " %s: %s;",
                                     names[i], python ? "no Py_IsInitialized" : dlerror());
        }
    }
    return 0;
}

/* Workaround A, second half (under instantiate_lock, before pythonfmu's first instance):
 * initialise the interpreter if no one has, and release the GIL (pythonfmu takes it per
 * call with PyGILState_Ensure). It is never finalised: the process exit ends it. Returns 1
 * when an interpreter runs that pythonfmu did not start (then workaround C is safe). */
static int start_python(void)
{
    if (py_is_initialized()) return 1; /* a Python host's, or one started earlier */
    py_initialize_ex_fn *initialize = NULL;
    py_eval_save_thread_fn *save_thread = NULL;
    *(void **)(&initialize) = dlsym(RTLD_DEFAULT, "Py_InitializeEx");
    *(void **)(&save_thread) = dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    if (initialize == NULL || save_thread == NULL) return 0; /* pythonfmu then starts it */
    initialize(0); /* 0: leave the host's signal handlers alone */
    (void)save_thread();
    return 1;
}

__attribute__((constructor)) static void load_real_library(void)
{
    if (!load_python()) return;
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
    real_lib = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (real_lib == NULL) {
        snprintf(load_error, sizeof load_error, "cannot load %s: %s", path, dlerror());
        return;
    }
    *(void **)(&real_finalize_python) = dlsym(real_lib, "finalizePythonInterpreter");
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

/* ---- logging, the call-sequence test, escalation ---------------------------------------- */

static void shim_log(const EhssInstance *inst, fmi2Status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void shim_log(const EhssInstance *inst, fmi2Status status, const char *fmt, ...)
{
    if (inst == NULL || inst->logger == NULL) return;
    char buf[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    inst->logger(inst->environment, inst->name, status,
                 status == fmi2OK ? "logAll" : "logStatusError", "%s", buf);
}

/* fmi2Error with a logged reason; the instance moves to the error state. */
static fmi2Status fail(EhssInstance *inst, const char *function, const char *reason)
{
    shim_log(inst, fmi2Error, "%s '%s': %s: %s", SHIM_MODEL_IDENTIFIER, inst->name, function,
             reason);
    inst->state = FMI2_ERROR;
    return fmi2Error;
}

/* The test every function opens with: the instance's state against the function's mask. */
static int allowed(EhssInstance *inst, const char *function, unsigned mask)
{
    if (inst == NULL) return 0;
    if (inst->state & mask) return 1;
    shim_log(inst, fmi2Error, FMI2_ILLEGAL_CALL, SHIM_MODEL_IDENTIFIER, inst->name, function,
             fmi2_state_name(inst->state));
    if (inst->state != FMI2_FATAL) inst->state = FMI2_ERROR;
    return 0;
}

#define CHECK_STATE(function)                                          \
    EhssInstance *inst = (EhssInstance *)c;                            \
    if (!allowed(inst, #function, MASK_##function)) return fmi2Error

/* A status of pythonfmu's: fmi2Error moves the instance to the error state, fmi2Fatal to
 * the fatal one (pythonfmu has then destroyed its Python object). */
static fmi2Status escalate(EhssInstance *inst, fmi2Status status)
{
    if (status == fmi2Error) inst->state = FMI2_ERROR;
    else if (status > fmi2Error) inst->state = FMI2_FATAL;
    return status;
}

/* The status of a forwarded call that moves the instance: on fmi2OK or fmi2Warning into
 * the state `next`, else escalated as escalate() does. */
static fmi2Status transition(EhssInstance *inst, fmi2Status status, unsigned next)
{
    if (status <= fmi2Warning) inst->state = next;
    return escalate(inst, status);
}

/* Are vr[0 .. n) variables of this type (and, setting, settable now)? Else fmi2Error. */
static int variables_ok(EhssInstance *inst, const fmi2ValueReference vr[], size_t n,
                        ShimType type, int setting, const char *function)
{
    for (size_t i = 0; i < n; i++) {
        char reason[160];
        if (vr[i] >= SHIM_N_VARIABLES || VARIABLES[vr[i]].type != type) {
            snprintf(reason, sizeof reason, "no %s variable has value reference %u",
                     type == SHIM_REAL ? "Real" : "Integer", vr[i]);
            fail(inst, function, reason);
            return 0;
        }
        if (setting && !(VARIABLES[vr[i]].settable & inst->state)) {
            snprintf(reason, sizeof reason, "variable %u (%s) cannot be set in state %s", vr[i],
                     VARIABLES[vr[i]].name, fmi2_state_name(inst->state));
            fail(inst, function, reason);
            return 0;
        }
    }
    return 1;
}

/* ---- instances ---------------------------------------------------------------------------- */

/* Make pythonfmu deliver the slave's queued log messages: it drains the queue on any call. */
static void flush_logs(EhssInstance *inst)
{
    const fmi2ValueReference none = 0;
    fmi2Integer unused = 0;
    (void)real_fmi2GetInteger(inst->real, &none, 0, &unused);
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

static void instantiate_failed(const fmi2CallbackFunctions *functions, fmi2String name,
                               const char *reason)
{
    if (functions != NULL && functions->logger != NULL) {
        functions->logger(functions->componentEnvironment, name, fmi2Fatal, "logStatusFatal",
                          "%s: fmi2Instantiate: %s", SHIM_MODEL_IDENTIFIER, reason);
    }
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    if (real_lib == NULL) {
        instantiate_failed(functions, instanceName, load_error);
        return NULL;
    }
    if (functions == NULL || functions->logger == NULL) return NULL;
    EhssInstance *inst = calloc(1, sizeof *inst);
    const char *name = instanceName ? instanceName : "";
    char *name_copy = malloc(strlen(name) + 1);
    if (inst == NULL || name_copy == NULL) {
        free(inst);
        free(name_copy);
        instantiate_failed(functions, instanceName, "out of memory");
        return NULL;
    }
    strcpy(name_copy, name);
    inst->name = name_copy;
    inst->logger = functions->logger;
    inst->environment = functions->componentEnvironment;
    pthread_mutex_lock(&instantiate_lock);
    int python_is_ours = start_python();
    attaching = inst;
    inst->real = real_fmi2Instantiate(instanceName, fmuType, guid, resources, functions,
                                      visible, loggingOn);
    attaching = NULL;
    if (real_finalize_python != NULL && python_is_ours) {
        real_finalize_python(); /* workaround C: pythonfmu's global PyState emptied */
    }
    pthread_mutex_unlock(&instantiate_lock);
    if (inst->real == NULL) {
        free(inst->name);
        free(inst);
        return NULL;
    }
    inst->state = FMI2_INSTANTIATED;
    fmi2_clock_reset(&inst->clock);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    EhssInstance *inst = (EhssInstance *)c;
    if (inst == NULL || !allowed(inst, "fmi2FreeInstance", MASK_fmi2FreeInstance)) return;
    detach(inst);
    flush_logs(inst); /* workaround B: while pythonfmu's logger is alive */
    real_fmi2FreeInstance(inst->real);
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[])
{
    CHECK_STATE(fmi2SetDebugLogging);
    return escalate(inst, real_fmi2SetDebugLogging(inst->real, on, n, categories));
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop)
{
    CHECK_STATE(fmi2SetupExperiment);
    fmi2Status status = real_fmi2SetupExperiment(inst->real, tolDefined, tol, start,
                                                 stopDefined, stop);
    if (status <= fmi2Warning) {
        inst->clock.start_time = start;
        inst->clock.stop_time = stop;
        inst->clock.stop_defined = stopDefined != fmi2False;
        inst->clock.next_point = start;
    }
    return escalate(inst, status);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK_STATE(fmi2EnterInitializationMode);
    return transition(inst, real_fmi2EnterInitializationMode(inst->real),
                      FMI2_INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK_STATE(fmi2ExitInitializationMode);
    fmi2Status status = real_fmi2ExitInitializationMode(inst->real);
    if (status <= fmi2Warning && SHIM_ERROR_VR >= 0) {
        const fmi2ValueReference vr = (fmi2ValueReference)SHIM_ERROR_VR;
        fmi2Integer error = 0;
        fmi2Status got = real_fmi2GetInteger(inst->real, &vr, 1, &error);
        if (got != fmi2OK) return escalate(inst, got);
        if (error != 0) return escalate(inst, fmi2Error); /* the slave logged why */
    }
    if (status <= fmi2Warning) inst->clock.next_point = inst->clock.start_time;
    return transition(inst, status, FMI2_STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK_STATE(fmi2Terminate);
    return transition(inst, real_fmi2Terminate(inst->real), FMI2_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK_STATE(fmi2Reset);
    detach(inst);
    attaching = inst;
    fmi2Status status = real_fmi2Reset(inst->real);
    attaching = NULL;
    if (status <= fmi2Warning) fmi2_clock_reset(&inst->clock);
    return transition(inst, status, FMI2_INSTANTIATED);
}

/* ---- getters and setters ------------------------------------------------------------------ */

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
    CHECK_STATE(fmi2GetReal);
    if (all_in_table(inst, vr, n)) {
        const double *values = inst->values;
        const int32_t *slot = inst->slot_of_vr;
        for (size_t i = 0; i < n; i++) v[i] = values[slot[vr[i]]];
        return fmi2OK;
    }
    if (!variables_ok(inst, vr, n, SHIM_REAL, 0, "fmi2GetReal")) return fmi2Error;
    return escalate(inst, real_fmi2GetReal(inst->real, vr, n, v));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[])
{
    CHECK_STATE(fmi2SetReal);
    if (all_in_table(inst, vr, n)) {
        const unsigned state = inst->state;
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
    return escalate(inst, real_fmi2SetReal(inst->real, vr, n, v));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer v[])
{
    CHECK_STATE(fmi2GetInteger);
    if (!variables_ok(inst, vr, n, SHIM_INTEGER, 0, "fmi2GetInteger")) return fmi2Error;
    return escalate(inst, real_fmi2GetInteger(inst->real, vr, n, v));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer v[])
{
    CHECK_STATE(fmi2SetInteger);
    if (!variables_ok(inst, vr, n, SHIM_INTEGER, 1, "fmi2SetInteger")) return fmi2Error;
    return escalate(inst, real_fmi2SetInteger(inst->real, vr, n, v));
}

/* The FMUs have no Boolean and no String variable: refused unless empty. */
#define NO_VARIABLES_OF(function, value_type)                                         \
    fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t n,     \
                        value_type value[])                                           \
    {                                                                                 \
        (void)vr;                                                                     \
        (void)value;                                                                  \
        CHECK_STATE(function);                                                        \
        return n == 0 ? fmi2OK : fail(inst, #function, "no variable of this type");   \
    }
NO_VARIABLES_OF(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES_OF(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES_OF(fmi2GetString, fmi2String)
NO_VARIABLES_OF(fmi2SetString, const fmi2String)

/* ---- FMU state: pythonfmu's, the FMI state and the clock ---------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    CHECK_STATE(fmi2GetFMUstate);
    if (s == NULL) return fail(inst, "fmi2GetFMUstate", "no place for the state (NULL)");
    ShimSnapshot *snap = *s;
    int fresh = snap == NULL;
    if (fresh && (snap = calloc(1, sizeof *snap)) == NULL) {
        return fail(inst, "fmi2GetFMUstate", "out of memory");
    }
    if (snap->real != NULL) { /* updating a state: pythonfmu always makes a new one */
        real_fmi2FreeFMUstate(inst->real, &snap->real);
        snap->real = NULL;
    }
    fmi2Status status = real_fmi2GetFMUstate(inst->real, &snap->real);
    if (status > fmi2Warning) {
        if (fresh) free(snap);
        return escalate(inst, status);
    }
    snap->state = inst->state;
    snap->clock = inst->clock;
    *s = snap;
    return status;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{
    CHECK_STATE(fmi2SetFMUstate);
    const ShimSnapshot *snap = s;
    if (snap == NULL || snap->real == NULL) {
        return fail(inst, "fmi2SetFMUstate", "not a state of this FMU");
    }
    fmi2Status status = real_fmi2SetFMUstate(inst->real, snap->real);
    if (status > fmi2Warning) return escalate(inst, status);
    inst->state = snap->state;
    inst->clock = snap->clock;
    return status;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    CHECK_STATE(fmi2FreeFMUstate);
    if (s == NULL || *s == NULL) return fmi2OK;
    ShimSnapshot *snap = *s;
    fmi2Status status = fmi2OK;
    if (snap->real != NULL) status = real_fmi2FreeFMUstate(inst->real, &snap->real);
    free(snap);
    *s = NULL;
    return escalate(inst, status);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size)
{
    CHECK_STATE(fmi2SerializedFMUstateSize);
    const ShimSnapshot *snap = s;
    if (snap == NULL || size == NULL) {
        return fail(inst, "fmi2SerializedFMUstateSize", "not a state of this FMU");
    }
    size_t real_size = 0;
    fmi2Status status = real_fmi2SerializedFMUstateSize(inst->real, snap->real, &real_size);
    if (status > fmi2Warning) return escalate(inst, status);
    *size = sizeof(SerialHeader) + real_size;
    return status;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[],
                                 size_t size)
{
    CHECK_STATE(fmi2SerializeFMUstate);
    const ShimSnapshot *snap = s;
    if (snap == NULL || bytes == NULL || size < sizeof(SerialHeader)) {
        return fail(inst, "fmi2SerializeFMUstate", "buffer too small or no state");
    }
    SerialHeader head;
    memset(&head, 0, sizeof head);
    memcpy(head.magic, SERIAL_MAGIC, sizeof head.magic);
    head.size = size;
    head.state = snap->state;
    head.clock = snap->clock;
    fmi2Status status = real_fmi2SerializeFMUstate(inst->real, snap->real,
                                                   bytes + sizeof head, size - sizeof head);
    if (status > fmi2Warning) return escalate(inst, status);
    head.checksum = serial_checksum(head, bytes, size);
    memcpy(bytes, &head, sizeof head);
    return status;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *s)
{
    CHECK_STATE(fmi2DeSerializeFMUstate);
    SerialHeader head;
    if (s == NULL || bytes == NULL || size < sizeof head
        || (memcpy(&head, bytes, sizeof head), memcmp(head.magic, SERIAL_MAGIC, 8) != 0)
        || head.size != size || head.checksum != serial_checksum(head, bytes, size)) {
        return fail(inst, "fmi2DeSerializeFMUstate", "not a serialized state of this FMU");
    }
    ShimSnapshot *snap = *s;
    int fresh = snap == NULL;
    if (fresh && (snap = calloc(1, sizeof *snap)) == NULL) {
        return fail(inst, "fmi2DeSerializeFMUstate", "out of memory");
    }
    if (snap->real != NULL) {
        real_fmi2FreeFMUstate(inst->real, &snap->real);
        snap->real = NULL;
    }
    fmi2Status status = real_fmi2DeSerializeFMUstate(inst->real, bytes + sizeof head,
                                                     size - sizeof head, &snap->real);
    if (status > fmi2Warning) {
        if (fresh) free(snap);
        return escalate(inst, status);
    }
    snap->state = head.state;
    snap->clock = head.clock;
    *s = snap;
    return status;
}

/* ---- not provided (the model description does not claim them) ---------------------------- */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    CHECK_STATE(fmi2GetDirectionalDerivative);
    return fail(inst, "fmi2GetDirectionalDerivative", "not provided");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real v[])
{
    (void)vr; (void)n; (void)order; (void)v;
    CHECK_STATE(fmi2SetRealInputDerivatives);
    return fail(inst, "fmi2SetRealInputDerivatives", "not provided");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real v[])
{
    (void)vr; (void)n; (void)order; (void)v;
    CHECK_STATE(fmi2GetRealOutputDerivatives);
    return fail(inst, "fmi2GetRealOutputDerivatives", "not provided");
}

/* ---- Co-Simulation ------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    CHECK_STATE(fmi2DoStep);
    char why[256];
    if (fmi2_step_refused(&inst->clock, t, h, why, sizeof why)) {
        return fail(inst, "fmi2DoStep", why);
    }
    fmi2Status status;
    if (inst->step != NULL) {
        int result = inst->step(t, h, noSetPrior);
        if (result & EHSS_STEP_FLUSH_LOGS) flush_logs(inst);
        status = (fmi2Status)(result & ~EHSS_STEP_FLUSH_LOGS);
    } else {
        status = real_fmi2DoStep(inst->real, t, h, noSetPrior);
    }
    if (status == fmi2Discard) status = fmi2Error; /* the slave logged why */
    if (status <= fmi2Warning) inst->clock.next_point = t + h;
    return escalate(inst, status);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK_STATE(fmi2CancelStep); /* never allowed: no step is ever in progress */
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v)
{
    (void)k;
    (void)v;
    CHECK_STATE(fmi2GetStatus);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    CHECK_STATE(fmi2GetRealStatus);
    if (k != fmi2LastSuccessfulTime || v == NULL) return fmi2Discard;
    *v = inst->clock.next_point;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v)
{
    (void)k;
    (void)v;
    CHECK_STATE(fmi2GetIntegerStatus);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{
    CHECK_STATE(fmi2GetBooleanStatus);
    if (k != fmi2Terminated || v == NULL) return fmi2Discard;
    *v = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v)
{
    (void)k;
    (void)v;
    CHECK_STATE(fmi2GetStringStatus);
    return fmi2Discard;
}
