/*
 * What a native FMU's model implements for the shared FMI 2.0 API
 * (fmu_common/c/fmi2_functions.c, which names no model variable). The model (e.g.
 * plant_fmu/c/model.c) defines MODEL_INFO: its GUID, its variables by value reference
 * (generated from its variable table), the sizes of its vectors, its start values and the
 * hooks of Co-Simulation. The instance's values live in four vectors of doubles in table
 * row order (inputs, outputs, parameters, locals; an Integer parameter holds its value as a
 * double) plus the model's own plain-data state, so that a copy of them is a complete FMU
 * state.
 *
 * A model that also offers Model Exchange points MODEL_INFO.model_exchange at its
 * ModelExchange hooks (continuous states, derivatives, event indicators, time events);
 * MODEL_INFO.directional, when set, gives exact partial derivatives to
 * fmi2GetDirectionalDerivative in either interface. Both are interface-neutral (states and
 * value references, no FMI type or state), so that another API layer (FMI 3.0) can drive
 * them too.
 */
#ifndef EHSS_MODEL_H
#define EHSS_MODEL_H

#include <stddef.h>

#include "fmi2_states.h"

typedef enum { FMU_REAL, FMU_INTEGER } FmuType;
typedef enum { FMU_INPUT, FMU_OUTPUT, FMU_PARAMETER, FMU_LOCAL } FmuKind;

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
    double *locals;     /* the native variants' locals (MODEL_INFO.n_locals, may be 0) */
    void *data;         /* the model's own state, MODEL_INFO.data_size bytes of plain data */
    double start_time;  /* from fmi2SetupExperiment, s */
    int model_exchange; /* 1: a Model Exchange instance (the host integrates the states) */
    char message[512];  /* a hook's reason for failing */
    const char *resource_location; /* fmi2Instantiate's fmuResourceLocation URI, or "" */
    void *resource; /* what the model loaded for the instance's lifetime (a table), or
                     * NULL: not part of an FMU state, kept by fmi2Reset, handed to
                     * MODEL_INFO.release by fmi2FreeInstance */
} ModelContext;

/* The Model Exchange hooks (FMI 2.0 chapter 3). The continuous-time model is
 * dx/dt = f(t, x, inputs); the model keeps x (and the time of its last evaluation) in its
 * data. Each hook that can fail returns 0, or 1 with the reason in m->message. */
typedef struct {
    size_t n_states;
    size_t n_event_indicators;
    /* After MODEL_INFO.start of an ME instance: refuse what Model Exchange cannot do
     * (e.g. a setting only Co-Simulation's steps give a meaning); NULL: nothing. */
    int (*start)(ModelContext *m);
    void (*get_states)(const ModelContext *m, double *x);
    void (*set_states)(ModelContext *m, const double *x);
    /* The states' nominal magnitudes (the host's absolute tolerances scale with them). */
    void (*nominals)(const ModelContext *m, double *x_nominal);
    /* Evaluate the model at time t with its states and m->inputs: every output and local
     * and, if dx != NULL, the state derivatives. */
    int (*evaluate)(ModelContext *m, double t, double *dx);
    /* The event indicators at time t (after evaluate at t). */
    void (*event_indicators)(const ModelContext *m, double t, double *z);
    /* The next time event after t: 1 with *next, or 0 for none. */
    int (*next_time_event)(const ModelContext *m, double t, double *next);
    /* fmi2CompletedIntegratorStep at time t: the checks of an accepted state (NULL: none). */
    int (*completed_step)(ModelContext *m, double t);
} ModelExchange;

/* Exact partial derivatives at time t and the current states and inputs: dv_unknown[i] =
 * sum_j d unknown[i] / d known[j] dv_known[j] (value references: unknowns are outputs,
 * locals and state derivatives, knowns states and inputs). Returns 0, or 1 with the
 * reason in m->message (a value reference that is neither). */
typedef int (*DirectionalDerivative)(ModelContext *m, double t, const unsigned *unknown,
                                     size_t n_unknown, const unsigned *known, size_t n_known,
                                     const double *dv_known, double *dv_unknown);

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
    size_t n_locals;
    /* Co-Simulation: brings the locals up to date after start or a step (NULL: no locals).
     * Called only when a local is read, so a step costs nothing for them. */
    void (*refresh_locals)(ModelContext *m);
    const ModelExchange *model_exchange; /* NULL: Co-Simulation only */
    DirectionalDerivative directional;   /* NULL: not provided */
} ModelInfo;

extern const ModelInfo MODEL_INFO;

#endif
