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

/* The FMI 3.0 functions the host calls, resolved once per loaded binary. */
typedef struct {
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3FreeInstanceTYPE *free_instance;
    fmi3EnterInitializationModeTYPE *enter_initialization_mode;
    fmi3ExitInitializationModeTYPE *exit_initialization_mode;
    fmi3TerminateTYPE *terminate;
    fmi3SetFloat64TYPE *set_float64;
    fmi3GetFloat64TYPE *get_float64;
    fmi3SetInt32TYPE *set_int32;
    fmi3DoStepTYPE *do_step;
} Fmi3Api;

/* Resolves every function of api in lib; returns NULL, or the name of the first function
 * lib does not have. */
static inline const char *fmi3_api_load(Fmi2Library lib, Fmi3Api *api) {
    FMI_RESOLVE(instantiate, fmi3InstantiateCoSimulation);
    FMI_RESOLVE(free_instance, fmi3FreeInstance);
    FMI_RESOLVE(enter_initialization_mode, fmi3EnterInitializationMode);
    FMI_RESOLVE(exit_initialization_mode, fmi3ExitInitializationMode);
    FMI_RESOLVE(terminate, fmi3Terminate);
    FMI_RESOLVE(set_float64, fmi3SetFloat64);
    FMI_RESOLVE(get_float64, fmi3GetFloat64);
    FMI_RESOLVE(set_int32, fmi3SetInt32);
    FMI_RESOLVE(do_step, fmi3DoStep);
    return NULL;
}

#endif
