/*
 * The native plant FMU (EhssPlantNative and its vendor variant): the model part of the
 * shared FMI 2.0 API (fmu_common/c/fmi2_functions.c, model.h) over the plant core
 * (plant_core.h). The variables and their value references come from the generated
 * plant_variables.h, the GUID and model identifier of the variant from the generated
 * fmu_variant.h (fmu_common/build.py writes both).
 */
#include "fmu_variant.h"
#include "model.h"
#include "plant_core.h"

static const FmuVariable VARIABLES[PLANT_N_NATIVE_VARIABLES] = {
    PLANT_NATIVE_VARIABLES(FMU_VARIABLE)};
static const double STARTS[PLANT_N_PARAMETERS] = PLANT_PARAMETER_STARTS;

/* Exit of initialisation: the table's check, then HydraulicPlant.reset and the first
 * measurement at the experiment's start time. */
static int start(ModelContext *m) {
    if (plant_check(m->parameters, m->message, sizeof m->message) >= 0) return 1;
    plant_start((Plant *)m->data, m->parameters, m->start_time, m->outputs);
    return 0;
}

static int step(ModelContext *m, double t, double h) {
    return plant_step((Plant *)m->data, t, h, m->inputs[PLANT_IN_u], m->inputs[PLANT_IN_F_ext],
                      m->outputs, m->message, sizeof m->message);
}

static double time_reached(const ModelContext *m) { return ((const Plant *)m->data)->t; }

const ModelInfo MODEL_INFO = {FMU_MODEL_IDENTIFIER,
                              FMU_GUID,
                              VARIABLES,
                              PLANT_N_NATIVE_VARIABLES,
                              PLANT_N_INPUTS,
                              PLANT_N_OUTPUTS,
                              PLANT_N_PARAMETERS,
                              STARTS,
                              sizeof(Plant),
                              start,
                              step,
                              time_reached,
                              NULL};
