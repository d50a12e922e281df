/*
 * The FMI 3.0 functions of an FMU's binary in the project's C host (ehss_host.c), beside
 * fmi2_loader.h (whose library calls it uses): where FMI 3.0 puts the binary
 * (binaries/<platform tuple>/) and the functions the host calls, resolved once.
 */
#ifndef EHSS_FMI3_LOADER_H
#define EHSS_FMI3_LOADER_H

#include "fmi2_loader.h"
#include "fmi3FunctionTypes.h"

#if defined(_WIN32)
#define FMI3_PLATFORM "x86_64-windows"
#else
#define FMI3_PLATFORM "x86_64-linux"
#endif

/* The path of the binary of the FMI 3.0 FMU unpacked in dir for this platform:
 * dir/binaries/<platform tuple>/<model identifier><suffix>. */
static inline void fmi3_binary_path(char *out, size_t size, const char *dir,
                                    const char *model_identifier) {
    fmi_binary_path(out, size, dir, FMI3_PLATFORM, model_identifier);
}

/* The FMI 3.0 functions the host calls, resolved once per loaded binary (Fmi3Api,
 * fmi3_api_load; the list's form: FMI_API_STRUCT in fmi2_loader.h). */
#define FMI3_API(X)                                                                            \
    X(instantiate, fmi3InstantiateCoSimulation)                                                \
    X(free_instance, fmi3FreeInstance)                                                         \
    X(enter_initialization_mode, fmi3EnterInitializationMode)                                  \
    X(exit_initialization_mode, fmi3ExitInitializationMode)                                    \
    X(terminate, fmi3Terminate)                                                                \
    X(set_float64, fmi3SetFloat64)                                                             \
    X(get_float64, fmi3GetFloat64)                                                             \
    X(set_int32, fmi3SetInt32)                                                                 \
    X(do_step, fmi3DoStep)

FMI_API_STRUCT(Fmi3Api, FMI3_API)
FMI_API_LOADER(fmi3_api_load, Fmi3Api, FMI3_API)

#endif
