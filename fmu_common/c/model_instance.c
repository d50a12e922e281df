/*
 * The model's side of a native FMU's instance, for both FMI layers (model_instance.h).
 */
#include "model_instance.h"

#include <stdlib.h>
#include <string.h>

static size_t n_values(void) {
    return MODEL_INFO.n_inputs + MODEL_INFO.n_outputs + MODEL_INFO.n_parameters +
           MODEL_INFO.n_locals;
}

/* What an FMU state copies: the values and the model's data, serialized under the GUID. */
static FmuStateParts parts(ModelInstance *mi) {
    FmuStateParts p = {mi->values, n_values(), mi->m.data, MODEL_INFO.data_size,
                       MODEL_INFO.guid};
    return p;
}

int model_instance_init(ModelInstance *mi, char *location, int model_exchange) {
    mi->m.resource_location = location;
    mi->values = (double *)calloc(n_values() ? n_values() : 1, sizeof(double));
    mi->m.data = calloc(MODEL_INFO.data_size ? MODEL_INFO.data_size : 1, 1);
    if (location == NULL || mi->values == NULL || mi->m.data == NULL) return 0;
    mi->m.model_exchange = model_exchange;
    mi->m.inputs = mi->values;
    mi->m.outputs = mi->values + MODEL_INFO.n_inputs;
    mi->m.parameters = mi->m.outputs + MODEL_INFO.n_outputs;
    mi->m.locals = mi->m.parameters + MODEL_INFO.n_parameters;
    mi->block[FMU_INPUT] = mi->m.inputs;
    mi->block[FMU_OUTPUT] = mi->m.outputs;
    mi->block[FMU_PARAMETER] = mi->m.parameters;
    mi->block[FMU_LOCAL] = mi->m.locals;
    model_instance_defaults(mi);
    return 1;
}

void model_instance_free(ModelInstance *mi) {
    free((char *)mi->m.resource_location);
    free(mi->values);
    free(mi->m.data);
}

void model_instance_defaults(ModelInstance *mi) {
    memset(mi->values, 0, n_values() * sizeof(double));
    memcpy(mi->m.parameters, MODEL_INFO.parameter_starts,
           MODEL_INFO.n_parameters * sizeof(double));
    memset(mi->m.data, 0, MODEL_INFO.data_size);
    mi->m.start_time = 0.0;
    mi->time = 0.0;
    mi->stale = 0;
}

int model_instance_refresh(ModelInstance *mi) {
    if (mi->m.model_exchange) {
        if (MODEL_INFO.model_exchange->evaluate(&mi->m, mi->time, NULL)) return 0;
    } else if (MODEL_INFO.refresh_locals != NULL) {
        MODEL_INFO.refresh_locals(&mi->m);
    }
    mi->stale = 0;
    return 1;
}

int model_instance_start(ModelInstance *mi) {
    if (MODEL_INFO.start(&mi->m)) return 0;
    if (!mi->m.model_exchange) {
        mi->stale = MODEL_INFO.n_locals > 0;
        return 1;
    }
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (me->start != NULL && me->start(&mi->m)) return 0;
    mi->time = mi->m.start_time;
    if (me->evaluate(&mi->m, mi->time, NULL)) return 0;
    mi->stale = 0;
    return 1;
}

int model_instance_provisional_start(ModelInstance *mi, int initializing) {
    if (!initializing) return 1;
    if (MODEL_INFO.start(&mi->m)) return 0;
    mi->time = mi->m.start_time;
    mi->stale = 1;
    return 1;
}

size_t model_instance_length(MeVector read) {
    const ModelExchange *me = MODEL_INFO.model_exchange;
    return read == ME_EVENT_INDICATORS ? me->n_event_indicators : me->n_states;
}

int model_instance_read(ModelInstance *mi, MeVector read, int initializing, double *v) {
    const ModelExchange *me = MODEL_INFO.model_exchange;
    if (read == ME_NOMINALS) {
        me->nominals(&mi->m, v);
        return 1;
    }
    if (!model_instance_provisional_start(mi, initializing)) return 0;
    switch (read) {
    case ME_STATES: me->get_states(&mi->m, v); return 1;
    case ME_DERIVATIVES:
        if (me->evaluate(&mi->m, mi->time, v)) return 0;
        mi->stale = 0;
        return 1;
    default:
        if (mi->stale && !model_instance_refresh(mi)) return 0;
        me->event_indicators(&mi->m, mi->time, v);
        return 1;
    }
}

const char *model_instance_get_state(ModelInstance *mi, unsigned state, Fmi2Clock clock,
                                     void **snapshot) {
    FmuStateParts p = parts(mi);
    FmuStateHeader header = {0, state, mi->stale, clock, mi->time};
    return fmu_state_get(&p, header, snapshot);
}

const char *model_instance_set_state(ModelInstance *mi, const void *snapshot, unsigned *state,
                                     Fmi2Clock *clock) {
    FmuStateParts p = parts(mi);
    FmuStateHeader header;
    const char *why = fmu_state_set(&p, snapshot, &header);
    if (why != NULL) return why;
    *state = header.state;
    *clock = header.clock;
    mi->stale = header.stale;
    mi->time = header.time;
    mi->m.start_time = header.clock.start_time;
    return NULL;
}

size_t model_instance_serialized_size(ModelInstance *mi) {
    FmuStateParts p = parts(mi);
    return fmu_state_serialized_size(&p);
}

const char *model_instance_serialize(ModelInstance *mi, const void *snapshot,
                                     unsigned char *bytes, size_t size) {
    FmuStateParts p = parts(mi);
    return fmu_state_serialize(&p, snapshot, bytes, size);
}

const char *model_instance_deserialize(ModelInstance *mi, const unsigned char *bytes,
                                       size_t size, void **snapshot) {
    FmuStateParts p = parts(mi);
    return fmu_state_deserialize(&p, bytes, size, snapshot);
}
