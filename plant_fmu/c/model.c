/*
 * The native plant FMU (EhssPlantNative and its vendor variant): the model part of the
 * shared FMI 2.0 API (fmu_common/c/fmi2_functions.c, model.h) over the plant core
 * (plant_core.h), for Co-Simulation (RK4 steps) and Model Exchange (the host integrates
 * HydraulicPlant.derivatives), with exact directional derivatives in both. The variables
 * and their value references come from the generated plant_variables.h, the GUID and model
 * identifier of the variant from the generated fmu_variant.h (fmu_common/build.py writes
 * both).
 */
#include <stdio.h>
#include <string.h>

#include "fmu_variant.h"
#include "model.h"
#include "plant_core.h"

static const FmuVariable VARIABLES[PLANT_N_NATIVE_VARIABLES] = {
    PLANT_NATIVE_VARIABLES(FMU_VARIABLE)};
static const double STARTS[PLANT_N_PARAMETERS] = PLANT_PARAMETER_STARTS;

/* The instance's model data: the plant and, for Model Exchange, the state vector the host
 * integrates (plant_core.h: x, v, p1, p2, spool_x, spool_v). */
typedef struct {
    Plant plant;
    double y[PLANT_N_STATES];
} PlantModel;

/* Exit of initialisation: the table's check, then HydraulicPlant.reset and the first
 * measurement at the experiment's start time. */
static int start(ModelContext *m) {
    if (plant_check(m->parameters, m->message, sizeof m->message) >= 0) return 1;
    PlantModel *d = (PlantModel *)m->data;
    plant_start(&d->plant, m->parameters, m->start_time, m->outputs);
    const Plant *p = &d->plant;
    double y[PLANT_N_STATES] = {p->x, p->v, p->p1, p->p2, 0.0, 0.0};
    memcpy(d->y, y, sizeof y);
    return 0;
}

static int step(ModelContext *m, double t, double h) {
    return plant_step(&((PlantModel *)m->data)->plant, t, h, m->inputs[PLANT_IN_u],
                      m->inputs[PLANT_IN_F_ext], m->outputs, m->message, sizeof m->message);
}

static double time_reached(const ModelContext *m) {
    return ((const PlantModel *)m->data)->plant.t;
}

static void refresh_locals(ModelContext *m) {
    plant_locals(&((const PlantModel *)m->data)->plant, m->locals);
}

/* ---- Model Exchange ---------------------------------------------------------------------- */

static int me_start(ModelContext *m) {
    return plant_me_refused(m->parameters, m->message, sizeof m->message);
}

static void get_states(const ModelContext *m, double *x) {
    memcpy(x, ((const PlantModel *)m->data)->y, sizeof(double) * PLANT_N_STATES);
}

static void set_states(ModelContext *m, const double *x) {
    memcpy(((PlantModel *)m->data)->y, x, sizeof(double) * PLANT_N_STATES);
}

static void nominals(const ModelContext *m, double *x_nominal) {
    plant_nominals(m->parameters, x_nominal);
}

static int me_evaluate(ModelContext *m, double t, double *dx) {
    PlantModel *d = (PlantModel *)m->data;
    return plant_me_evaluate(&d->plant, t, d->y, m->inputs[PLANT_IN_u],
                             m->inputs[PLANT_IN_F_ext], m->outputs, m->locals, dx, m->message,
                             sizeof m->message) != 0;
}

/* The continuous states as Model Exchange orders them: the host's (Model Exchange), or the
 * plant's fields, the state after the last step (Co-Simulation), in cs. */
static const double *state_vector(const ModelContext *m, double cs[PLANT_N_STATES]) {
    const PlantModel *d = (const PlantModel *)m->data;
    const Plant *p = &d->plant;
    if (m->model_exchange) return d->y;
    cs[0] = p->x;
    cs[1] = p->v;
    cs[2] = p->p1;
    cs[3] = p->p2;
    cs[4] = p->c.spool_dynamic ? p->xv : 0.0;
    cs[5] = p->c.spool_dynamic ? p->vxv : 0.0;
    return cs;
}

/* The event indicators at the states of state_vector (FMI 3.0 also serves them to a
 * Co-Simulation instance, as variables). */
static void event_indicators(const ModelContext *m, double t, double *z) {
    (void)t;
    double cs[PLANT_N_STATES];
    plant_event_indicators(&((const PlantModel *)m->data)->plant, state_vector(m, cs),
                           m->inputs[PLANT_IN_u], z);
}

static int next_time_event(const ModelContext *m, double t, double *next) {
    return plant_next_time_event(&((const PlantModel *)m->data)->plant, t, next);
}

static int completed_step(ModelContext *m, double t) {
    const PlantModel *d = (const PlantModel *)m->data;
    return plant_state_problem(&d->plant, t, d->y, m->message, sizeof m->message) != 0;
}

static const ModelExchange MODEL_EXCHANGE = {PLANT_N_STATES,  PLANT_N_EVENT_INDICATORS,
                                             me_start,        get_states,
                                             set_states,      nominals,
                                             me_evaluate,     event_indicators,
                                             next_time_event, completed_step};

/* ---- directional derivatives --------------------------------------------------------- */

/* The index of a known in the seed (the states, then the inputs), or -1. */
static int known_index(unsigned vr) {
#define STATE_INDEX(i, state_vr, derivative_vr)                                                \
    if (vr == (state_vr)) return (i);
    PLANT_STATES(STATE_INDEX)
#undef STATE_INDEX
    if (vr < PLANT_N_NATIVE_VARIABLES && VARIABLES[vr].kind == FMU_INPUT) {
        return PLANT_N_STATES + VARIABLES[vr].index;
    }
    return -1;
}

static int refuse_vr(ModelContext *m, const char *what, unsigned vr) {
    snprintf(m->message, sizeof m->message,
             "fmi2GetDirectionalDerivative: value reference %u is not %s", vr, what);
    return 1;
}

/* The partials at the state of either interface: the host's vector in Model Exchange,
 * the plant's fields (the state after the last step) in Co-Simulation; the inputs as set
 * now. */
static int directional(ModelContext *m, double t, const unsigned *unknown, size_t n_unknown,
                       const unsigned *known, size_t n_known, const double *dv_known,
                       double *dv_unknown) {
    const PlantModel *d = (const PlantModel *)m->data;
    const Plant *p = &d->plant;
    double seed[PLANT_N_STATES + PLANT_N_INPUTS] = {0.0};
    for (size_t j = 0; j < n_known; j++) {
        int i = known_index(known[j]);
        if (i < 0) return refuse_vr(m, "a continuous state or an input", known[j]);
        seed[i] += dv_known[j];
    }
    double cs[PLANT_N_STATES];
    const double *y = state_vector(m, cs);
    double d_dy[PLANT_N_STATES], d_out[PLANT_N_OUTPUTS], d_locals[PLANT_N_LOCALS];
    plant_directional(p, t, y, m->inputs[PLANT_IN_u], m->inputs[PLANT_IN_F_ext], seed, d_dy,
                      d_out, d_locals);
    for (size_t i = 0; i < n_unknown; i++) {
        unsigned vr = unknown[i];
        if (vr >= PLANT_N_NATIVE_VARIABLES || VARIABLES[vr].type != FMU_REAL ||
            (VARIABLES[vr].kind != FMU_OUTPUT && VARIABLES[vr].kind != FMU_LOCAL)) {
            return refuse_vr(m, "an output, a local or a state derivative", vr);
        }
        dv_unknown[i] = VARIABLES[vr].kind == FMU_OUTPUT ? d_out[VARIABLES[vr].index]
                                                         : d_locals[VARIABLES[vr].index];
    }
    return 0;
}

const ModelInfo MODEL_INFO = {FMU_MODEL_IDENTIFIER,
                              FMU_GUID,
                              VARIABLES,
                              PLANT_N_NATIVE_VARIABLES,
                              PLANT_N_INPUTS,
                              PLANT_N_OUTPUTS,
                              PLANT_N_PARAMETERS,
                              STARTS,
                              sizeof(PlantModel),
                              start,
                              step,
                              time_reached,
                              NULL,
                              PLANT_N_LOCALS,
                              refresh_locals,
                              &MODEL_EXCHANGE,
                              directional};
