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

/* An API table of a host: a list X(field, function) of the FMI functions it calls. From
 * one list, FMI_API_STRUCT declares the struct of function pointers (function##TYPE, as the
 * standard's headers name each function's type) and FMI_API_LOADER the function that
 * resolves them all in a loaded binary. Used for FMI 2.0 here and FMI 3.0 in
 * fmi3_loader.h. */
#define FMI_API_FIELD(field, function) function##TYPE *field;
#define FMI_API_STRUCT(name, list)                                                             \
    typedef struct {                                                                           \
        list(FMI_API_FIELD)                                                                    \
    } name;

/* In a loader of api's functions from lib: resolves function into api->field, or returns
 * its name when lib does not have it. (memcpy: ISO C has no cast between object and
 * function pointers.) */
#define FMI_RESOLVE(field, function)                                                           \
    do {                                                                                       \
        void *symbol_ = fmi2_library_symbol(lib, #function);                                   \
        if (symbol_ == NULL) return #function;                                                 \
        memcpy(&api->field, &symbol_, sizeof symbol_);                                         \
    } while (0);

/* static const char *load(Fmi2Library lib, Api *api): resolves every function of the list
 * in lib; returns NULL, or the name of the first function lib does not have. */
#define FMI_API_LOADER(load, Api, list)                                                        \
    static inline const char *load(Fmi2Library lib, Api *api) { list(FMI_RESOLVE) return NULL; }

/* The FMI 2.0 functions the hosts call, resolved once per loaded binary (Fmi2Api,
 * fmi2_api_load). */
#define FMI2_API(X)                                                                            \
    X(instantiate, fmi2Instantiate)                                                            \
    X(free_instance, fmi2FreeInstance)                                                         \
    X(setup_experiment, fmi2SetupExperiment)                                                   \
    X(enter_initialization_mode, fmi2EnterInitializationMode)                                  \
    X(exit_initialization_mode, fmi2ExitInitializationMode)                                    \
    X(terminate, fmi2Terminate)                                                                \
    X(set_real, fmi2SetReal)                                                                   \
    X(get_real, fmi2GetReal)                                                                   \
    X(set_integer, fmi2SetInteger)                                                             \
    X(do_step, fmi2DoStep)

FMI_API_STRUCT(Fmi2Api, FMI2_API)
FMI_API_LOADER(fmi2_api_load, Fmi2Api, FMI2_API)

#endif
