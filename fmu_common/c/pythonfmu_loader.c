/*
 * Loading pythonfmu's library and libpython for the status shim, and the teardown
 * workarounds A and C (pythonfmu_loader.h says what each does and why).
 */
#define _GNU_SOURCE
#include "pythonfmu_loader.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* File name of pythonfmu's library beside this one, e.g. -DREAL_LIBRARY='"X_pythonfmu.so"'. */
#ifndef REAL_LIBRARY
#error "compile with -DREAL_LIBRARY=\"<modelIdentifier>_pythonfmu.so\""
#endif

/* Name of the build interpreter's shared libpython, e.g. "libpython3.11.so.1.0". */
#ifndef EHSS_LIBPYTHON
#error "compile with -DEHSS_LIBPYTHON=\"libpython3.X.so.1.0\""
#endif

#define PYTHONFMU_DEFINE(name) name##TYPE *real_##name = NULL;
PYTHONFMU_FUNCTIONS(PYTHONFMU_DEFINE)
#undef PYTHONFMU_DEFINE

static void *real_lib = NULL;
static char load_error[8192] = "";

/* The Python C API the loader calls (found in the process once libpython is loaded). */
typedef int py_is_initialized_fn(void);
typedef void py_initialize_ex_fn(int);
typedef void *py_eval_save_thread_fn(void);
static py_is_initialized_fn *py_is_initialized = NULL;
/* pythonfmu's extern "C" finalizePythonInterpreter (workaround C); NULL if absent. */
static void (*real_finalize_python)(void) = NULL;
/* Serialises fmi2Instantiate: Python's start and pythonfmu's global PyState. */
static pthread_mutex_t instantiate_lock = PTHREAD_MUTEX_INITIALIZER;
/* Under instantiate_lock: an interpreter runs that pythonfmu did not start. */
static int python_is_ours = 0;

const char *pythonfmu_load_error(void) { return real_lib != NULL ? NULL : load_error; }

static int resolve_all(void) {
#define RESOLVE(name)                                                                          \
    *(void **)(&real_##name) = dlsym(real_lib, #name); /* POSIX dlsym idiom */                 \
    if (real_##name == NULL) {                                                                 \
        snprintf(load_error, sizeof load_error, "missing symbol %s", #name);                   \
        return 0;                                                                              \
    }
    PYTHONFMU_FUNCTIONS(RESOLVE)
#undef RESOLVE
    return 1;
}

/* Workaround A, first half: a process without Python gets libpython (global symbols, so
 * that pythonfmu's library, which does not link it, resolves against it). Returns 0 with
 * the reason in load_error if none can be loaded. */
static int load_python(void) {
    *(void **)(&py_is_initialized) = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (py_is_initialized != NULL) return 1; /* a Python host, or a preloaded libpython */
    const char *names[6] = {getenv("EHSS_LIBPYTHON"), EHSS_LIBPYTHON,
                            "libpython3.13.so.1.0",   "libpython3.12.so.1.0",
                            "libpython3.11.so.1.0",   "libpython3.10.so.1.0"};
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
static int start_python(void) {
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

void pythonfmu_instantiate_begin(void) {
    pthread_mutex_lock(&instantiate_lock);
    python_is_ours = start_python();
}

void pythonfmu_instantiate_end(void) {
    if (real_finalize_python != NULL && python_is_ours) {
        real_finalize_python(); /* workaround C: pythonfmu's global PyState emptied */
    }
    pthread_mutex_unlock(&instantiate_lock);
}

__attribute__((constructor)) static void load_real_library(void) {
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

__attribute__((destructor)) static void unload_real_library(void) {
    if (real_lib != NULL) {
        dlclose(real_lib);
        real_lib = NULL;
    }
}
