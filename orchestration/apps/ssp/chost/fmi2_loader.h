/*
 * Loading an FMU's binary in a C host, and its FMI 2.0 functions: the one loader of the
 * project's C host (ehss_host.c beside this header) and of the C test host
 * (tests/support/fmi_host.c). dlopen on linux64, LoadLibrary on win64 (MinGW-w64).
 */
#ifndef EHSS_FMI2_LOADER_H
#define EHSS_FMI2_LOADER_H

#include <stdio.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#if defined(_WIN32)
#include <windows.h>
#define FMI2_PLATFORM "win64"
#define FMI2_LIBRARY_SUFFIX ".dll"
#define FMI2_SEPARATOR "\\"
typedef HMODULE Fmi2Library;
static inline Fmi2Library fmi2_library_open(const char *path) { return LoadLibraryA(path); }
static inline void *fmi2_library_symbol(Fmi2Library lib, const char *name) {
    FARPROC proc = GetProcAddress(lib, name);
    void *symbol;
    memcpy(&symbol, &proc, sizeof symbol);
    return symbol;
}
static inline void fmi2_library_close(Fmi2Library lib) { FreeLibrary(lib); }
/* Why the last fmi2_library_open failed: the system error code and its text (126: the
 * library or a DLL it imports was not found). */
static inline void fmi2_library_error(char *text, size_t size) {
    DWORD code = GetLastError();
    int n = snprintf(text, size, "error %lu: ", (unsigned long)code);
    if (n < 0 || (size_t)n >= size) return;
    if (FormatMessageA(FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, NULL, code,
                       0, text + n, (DWORD)(size - (size_t)n), NULL) == 0)
        snprintf(text + n, size - (size_t)n, "no message");
    for (char *end = text + strlen(text); end > text && (end[-1] == '\n' || end[-1] == '\r');)
        *--end = '\0';
}
#else
#include <dlfcn.h>
#define FMI2_PLATFORM "linux64"
#define FMI2_LIBRARY_SUFFIX ".so"
#define FMI2_SEPARATOR "/"
typedef void *Fmi2Library;
static inline Fmi2Library fmi2_library_open(const char *path) {
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
}
static inline void *fmi2_library_symbol(Fmi2Library lib, const char *name) {
    return dlsym(lib, name);
}
static inline void fmi2_library_close(Fmi2Library lib) { dlclose(lib); }
/* Why the last fmi2_library_open failed: the dynamic loader's message. */
static inline void fmi2_library_error(char *text, size_t size) {
    const char *reason = dlerror();
    snprintf(text, size, "%s", reason ? reason : "no message");
}
#endif

/* The path of the binary of the FMU unpacked in dir for the binaries' folder platform:
 * dir/binaries/<platform>/<model identifier><suffix>. */
static inline void fmi_binary_path(char *out, size_t size, const char *dir,
                                   const char *platform, const char *model_identifier) {
    snprintf(out, size,
             "%s" FMI2_SEPARATOR "binaries" FMI2_SEPARATOR "%s" FMI2_SEPARATOR
             "%s" FMI2_LIBRARY_SUFFIX,
             dir, platform, model_identifier);
}

/* The path of an FMI 2.0 FMU's binary for this platform (FMI2_PLATFORM). */
static inline void fmi2_binary_path(char *out, size_t size, const char *dir,
                                    const char *model_identifier) {
    fmi_binary_path(out, size, dir, FMI2_PLATFORM, model_identifier);
}

/* The FMI functions the hosts call, resolved once per loaded binary. */
typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization_mode;
    fmi2ExitInitializationModeTYPE *exit_initialization_mode;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2DoStepTYPE *do_step;
} Fmi2Api;

/* In a loader of api's functions from lib: resolves function into api->field, or returns
 * its name when lib does not have it. (memcpy: ISO C has no cast between object and
 * function pointers.) Used by fmi2_api_load and fmi3_api_load (fmi3_loader.h). */
#define FMI_RESOLVE(field, function)                                                           \
    do {                                                                                       \
        void *symbol_ = fmi2_library_symbol(lib, #function);                                   \
        if (symbol_ == NULL) return #function;                                                 \
        memcpy(&api->field, &symbol_, sizeof symbol_);                                         \
    } while (0)

/* Resolves every function of api in lib; returns NULL, or the name of the first function
 * lib does not have. */
static inline const char *fmi2_api_load(Fmi2Library lib, Fmi2Api *api) {
    FMI_RESOLVE(instantiate, fmi2Instantiate);
    FMI_RESOLVE(free_instance, fmi2FreeInstance);
    FMI_RESOLVE(setup_experiment, fmi2SetupExperiment);
    FMI_RESOLVE(enter_initialization_mode, fmi2EnterInitializationMode);
    FMI_RESOLVE(exit_initialization_mode, fmi2ExitInitializationMode);
    FMI_RESOLVE(terminate, fmi2Terminate);
    FMI_RESOLVE(set_real, fmi2SetReal);
    FMI_RESOLVE(get_real, fmi2GetReal);
    FMI_RESOLVE(set_integer, fmi2SetInteger);
    FMI_RESOLVE(do_step, fmi2DoStep);
    return NULL;
}

#endif
