/*
 * The model's side of a native FMU's instance, for both FMI layers (fmi2_functions.c for
 * FMI 2.0, fmi3_functions.c for the FMI 3.0 twins), over the model's hooks (model.h): its
 * values (inputs, outputs, parameters, locals: one block, one vector per kind), the
 * model's context, the time a Model Exchange host set and whether what a getter reads waits
 * for the model. Each layer keeps its own FMI state, clock and logger beside it, and turns
 * a 0 returned here into its own status: the model's reason is then in m.message.
 *
 * One definition of what the two layers do alike: start values and reset, the lazy
 * evaluation behind the getters, initialisation, the FMU states (fmu_layer.h) and the
 * Model Exchange calls (states, derivatives, event indicators).
 */
#ifndef EHSS_MODEL_INSTANCE_H
#define EHSS_MODEL_INSTANCE_H

#include <stddef.h>

#include "fmu_layer.h"
#include "model.h"

typedef struct {
    double *block[4]; /* the start of each kind's vector in values, by FmuKind */
    double *values;   /* inputs, outputs, parameters, locals: one block */
    int stale;        /* outputs or locals wait for the model (model_instance_refresh) */
    double time;      /* Model Exchange: the time the host set, s */
    ModelContext m;
} ModelInstance;

/* A new instance's values and data at their start values, for Model Exchange or
 * Co-Simulation; location: the resource URI (malloc'ed, owned by mi from now on). Returns
 * 0 when out of memory (model_instance_free then frees what there is). */
FMU_INTERNAL int model_instance_init(ModelInstance *mi, char *location, int model_exchange);

/* Frees what model_instance_init allocated (not the model's resource: MODEL_INFO.release). */
FMU_INTERNAL void model_instance_free(ModelInstance *mi);

/* The start values again (reset): values, parameters, data, times; not the resource. */
FMU_INTERNAL void model_instance_defaults(ModelInstance *mi);

/* Brings what a getter reads up to date: Model Exchange evaluates the model at the time,
 * states and inputs set since the last evaluation; Co-Simulation computes the locals after
 * a step, when the first local is read, so that steps whose locals nobody reads cost
 * nothing. Returns 0 after a failing evaluation (Co-Simulation cannot fail). */
FMU_INTERNAL int model_instance_refresh(ModelInstance *mi);

/* The getters' loop over the table (every step and component: inline): the Real values of
 * vr[0 .. n) into v, the locals brought up to date first when stale (Co-Simulation: cannot
 * fail; a Model Exchange layer refreshes before). Returns n, or the index of the first
 * value reference that is no Real of the table (the layer refuses it, or serves it). */
static inline size_t model_instance_get_reals(ModelInstance *mi, const unsigned *vr, size_t n,
                                              double *v) {
    const FmuVariable *vars = MODEL_INFO.variables;
    const size_t n_vars = MODEL_INFO.n_variables;
    for (size_t i = 0; i < n; i++) {
        unsigned r = vr[i];
        if (r >= n_vars || vars[r].type != FMU_REAL) return i;
        if (vars[r].kind == FMU_LOCAL && mi->stale) (void)model_instance_refresh(mi);
        v[i] = mi->block[vars[r].kind][vars[r].index];
    }
    return n;
}

/* The end of initialisation: the model started (and, for Model Exchange, its own checks and
 * a first evaluation at the start time). Returns 0 on a refusal. */
FMU_INTERNAL int model_instance_start(ModelInstance *mi);

/* Model Exchange in initialisation mode (initializing: 1): the model started from the
 * parameters set so far (model_instance_start starts it again), so that states,
 * derivatives and event indicators can be read there. Returns 0 on a refusal. */
FMU_INTERNAL int model_instance_provisional_start(ModelInstance *mi, int initializing);

/* The vectors a Model Exchange host reads. */
typedef enum { ME_STATES, ME_DERIVATIVES, ME_EVENT_INDICATORS, ME_NOMINALS } MeVector;

/* The length of the vector read (the model's states or event indicators). */
FMU_INTERNAL size_t model_instance_length(MeVector read);

/* The Model Exchange read (after the layer's checks, initializing: 1 in initialisation
 * mode) into v: the states, the derivatives (an evaluation), the event indicators (after
 * an evaluation if stale) or the states' nominal magnitudes. Returns 0 on a refusal. */
FMU_INTERNAL int model_instance_read(ModelInstance *mi, MeVector read, int initializing,
                                     double *v);

/* The FMU states of an instance whose layer is in FMI state bit state with clock: get, set
 * (state and clock restored into *state and *clock), the serialized size, serialize and
 * deserialize (the checksum under the model's GUID or token). NULL, or the reason. */
FMU_INTERNAL const char *model_instance_get_state(ModelInstance *mi, unsigned state,
                                                  Fmi2Clock clock, void **snapshot);
FMU_INTERNAL const char *model_instance_set_state(ModelInstance *mi, const void *snapshot,
                                                  unsigned *state, Fmi2Clock *clock);
FMU_INTERNAL size_t model_instance_serialized_size(ModelInstance *mi);
FMU_INTERNAL const char *model_instance_serialize(ModelInstance *mi, const void *snapshot,
                                                  unsigned char *bytes, size_t size);
FMU_INTERNAL const char *model_instance_deserialize(ModelInstance *mi,
                                                    const unsigned char *bytes, size_t size,
                                                    void **snapshot);

#endif
