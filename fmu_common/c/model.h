/*
 * What a native FMU's model implements for the shared FMI 2.0 Co-Simulation API
 * (fmu_common/c/fmi2_functions.c, which names no model variable). The model (e.g.
 * plant_fmu/c/model.c) defines MODEL_INFO: its GUID, its variables by value reference
 * (generated from its variable table), the sizes of its vectors, its start values and two
 * hooks. The instance's values live in three vectors of doubles in table row order (inputs,
 * outputs, parameters; an Integer parameter holds its value as a double) plus the model's
 * own plain-data state, so that a copy of them is a complete FMU state.
 */
#ifndef EHSS_MODEL_H
#define EHSS_MODEL_H

#include <stddef.h>

#include "fmi2_states.h"

typedef enum { FMU_REAL, FMU_INTEGER } FmuType;
typedef enum { FMU_INPUT, FMU_OUTPUT, FMU_PARAMETER } FmuKind;

/* One variable of the FMU: its type, kind, index in the vector of that kind and the states
 * in which it may be set (a SETTABLE_* mask of fmi2_states.h). */
typedef struct {
    FmuType type;
    FmuKind kind;
    int index;
    unsigned settable;
} FmuVariable;

/* Expands a generated <PREFIX>_NATIVE_VARIABLES X(vr, type, kind, index, settable) row. */
#define FMU_VARIABLE(vr, type, kind, index, settable) [vr] = {type, kind, index, settable},

/* What the hooks see of an instance. */
typedef struct {
    double *inputs;
    double *outputs;
    double *parameters;
    void *data;        /* the model's own state, MODEL_INFO.data_size bytes of plain data */
    double start_time; /* from fmi2SetupExperiment, s */
    char message[512]; /* a hook's reason for failing */
    const char *resource_location; /* fmi2Instantiate's fmuResourceLocation URI, or "" */
    void *resource; /* what the model loaded for the instance's lifetime (a table), or
                     * NULL: not part of an FMU state, kept by fmi2Reset, handed to
                     * MODEL_INFO.release by fmi2FreeInstance */
} ModelContext;

typedef struct {
    const char *model_identifier;
    const char *guid;
    const FmuVariable *variables; /* indexed by value reference */
    size_t n_variables;
    size_t n_inputs, n_outputs, n_parameters;
    const double *parameter_starts; /* inputs start at 0 */
    size_t data_size;
    /* End of initialisation: check the parameters, start the model, set every output.
     * Returns 0, or 1 with the reason in m->message. */
    int (*start)(ModelContext *m);
    /* One communication step from t over h with the inputs held; sets every output.
     * Returns 0, or 1 with the reason in m->message (nothing changed). */
    int (*step)(ModelContext *m, double t, double h);
    /* The model time reached (fmi2GetRealStatus, fmi2LastSuccessfulTime). */
    double (*time)(const ModelContext *m);
    /* Frees m->resource (NULL: the model keeps none). */
    void (*release)(ModelContext *m);
} ModelInfo;

extern const ModelInfo MODEL_INFO;

#endif
