/*
 * The native controller FMU (EhssControllerNative): the model part of the shared FMI 2.0
 * API (fmu_common/c/fmi2_functions.c, model.h) over the controller core
 * (controller_core.h). The variables and their value references come from the generated
 * controller_variables.h, the GUID and model identifier of the variant from the generated
 * fmu_variant.h (fmu_common/build.py writes both).
 */
#include <stdio.h>

#include "controller_core.h"
#include "fmu_variant.h"
#include "model.h"
#include "param_check.h"

static const FmuVariable VARIABLES[CONTROLLER_N_NATIVE_VARIABLES] = {
    CONTROLLER_NATIVE_VARIABLES(FMU_VARIABLE)};
static const double STARTS[CONTROLLER_N_PARAMETERS] = CONTROLLER_PARAMETER_STARTS;

/* The model's data: the controller and the time reached. */
typedef struct {
    Controller controller;
    double t;
} ControllerModel;

/* Exit of initialisation: the parameter check of SampledController.__init__, then the
 * controller at its initial state (estimates at phi*_0). */
static int start(ModelContext *m) {
    ControllerModel *d = (ControllerModel *)m->data;
    ControllerConstants c;
    if (controller_setup(&c, m->parameters, m->message, sizeof m->message) >= 0) return 1;
    controller_start(&d->controller, &c, m->outputs);
    d->t = m->start_time;
    return 0;
}

/* One communication step: step_size / Ts samples with the inputs held. */
static int step(ModelContext *m, double t, double h) {
    ControllerModel *d = (ControllerModel *)m->data;
    char reason[sizeof m->message - 64], at[32];
    if (controller_step(&d->controller, h, m->inputs, m->outputs, reason, sizeof reason)) {
        format_repr(t, at, sizeof at);
        snprintf(m->message, sizeof m->message, "%s (at t = %s s)", reason, at);
        return 1;
    }
    d->t = t + h;
    return 0;
}

static double time_reached(const ModelContext *m) {
    return ((const ControllerModel *)m->data)->t;
}

const ModelInfo MODEL_INFO = {FMU_MODEL_IDENTIFIER,
                              FMU_GUID,
                              VARIABLES,
                              CONTROLLER_N_NATIVE_VARIABLES,
                              CONTROLLER_N_INPUTS,
                              CONTROLLER_N_OUTPUTS,
                              CONTROLLER_N_PARAMETERS,
                              STARTS,
                              sizeof(ControllerModel),
                              start,
                              step,
                              time_reached,
                              NULL,
                              0,
                              NULL,
                              NULL,
                              NULL};
