/*
 * pythonfmu's library under the status shim (pythonfmu_shim.c), and the interpreter under
 * pythonfmu: loading them and the teardown workarounds of pythonfmu 0.7 (docs/interop.md,
 * "pythonfmu's teardown"). pythonfmu's library is shipped beside the shim as
 * <modelIdentifier>_pythonfmu.so (the file name REAL_LIBRARY); the shim's library
 * constructor loads it, and libpython first where the host has none.
 *
 * A. The interpreter belongs to the shim and is never finalised. Where the host has no
 *    Python loaded (a C or C++ host), the loader loads libpython itself (EHSS_LIBPYTHON
 *    from the environment, else the build interpreter's, then the other 3.x versions), so
 *    no LD_PRELOAD is needed, and initialises it before pythonfmu's first instance
 *    (pythonfmu_instantiate_begin): pythonfmu then never calls Py_Finalize, which it would
 *    do at process exit before a host's own late frees (a static or atexit owner then
 *    enters a dead interpreter).
 * B. fmi2FreeInstance first lets pythonfmu deliver the slave's queued log messages (in the
 *    shim): pythonfmu deletes its logger before the slave, whose destructor would deliver
 *    them through the deleted logger (instantiate + free with nothing between crashed).
 * C. After each fmi2Instantiate (pythonfmu_instantiate_end) the loader calls pythonfmu's
 *    finalizePythonInterpreter(), which only empties its global shared_ptr<PyState> here
 *    (the interpreter is not pythonfmu's, by A): at process exit pythonfmu destroys that
 *    shared_ptr twice (a C++ static destructor, then its ELF destructor), a double free
 *    that aborted hosts at exit now and then; empty, both are no-ops. The instances keep
 *    their own reference to the PyState.
 * The entry module fmu_common/pythonfmu_entry.py (Python) removes pythonfmu's leak of
 * about 35 kB per instance.
 */
#ifndef EHSS_PYTHONFMU_LOADER_H
#define EHSS_PYTHONFMU_LOADER_H

#include "fmi2Functions.h"
#include "fmi2_common.h"

/* The FMI functions of pythonfmu's library the shim forwards to. */
#define PYTHONFMU_FUNCTIONS(X)                                                                 \
    X(fmi2GetTypesPlatform)                                                                    \
    X(fmi2GetVersion)                                                                          \
    X(fmi2SetDebugLogging)                                                                     \
    X(fmi2Instantiate)                                                                         \
    X(fmi2FreeInstance)                                                                        \
    X(fmi2SetupExperiment)                                                                     \
    X(fmi2EnterInitializationMode)                                                             \
    X(fmi2ExitInitializationMode)                                                              \
    X(fmi2Terminate)                                                                           \
    X(fmi2Reset)                                                                               \
    X(fmi2GetReal)                                                                             \
    X(fmi2GetInteger)                                                                          \
    X(fmi2SetReal)                                                                             \
    X(fmi2SetInteger)                                                                          \
    X(fmi2GetFMUstate)                                                                         \
    X(fmi2SetFMUstate)                                                                         \
    X(fmi2FreeFMUstate)                                                                        \
    X(fmi2SerializedFMUstateSize)                                                              \
    X(fmi2SerializeFMUstate)                                                                   \
    X(fmi2DeSerializeFMUstate)                                                                 \
    X(fmi2DoStep)

/* real_<function>: pythonfmu's function, resolved once when its library loads. */
#define PYTHONFMU_DECLARE(name) extern FMI2_INTERNAL name##TYPE *real_##name;
PYTHONFMU_FUNCTIONS(PYTHONFMU_DECLARE)
#undef PYTHONFMU_DECLARE

/* NULL when pythonfmu's library and every function of it are loaded, else why not. */
FMI2_INTERNAL const char *pythonfmu_load_error(void);

/* Around each call of real_fmi2Instantiate: begin serialises instantiation and starts the
 * interpreter if no one has (workaround A); end applies workaround C and lets the next
 * instantiation in. */
FMI2_INTERNAL void pythonfmu_instantiate_begin(void);
FMI2_INTERNAL void pythonfmu_instantiate_end(void);

#endif
