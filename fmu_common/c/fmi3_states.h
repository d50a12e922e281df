/*
 * The FMI 3.0 call sequences of the native FMUs: Co-Simulation (FMI 3.0, section 4.3.1, the
 * state machine without event mode, intermediate update or early return, none of which the
 * FMUs offer) and, for a model with Model Exchange hooks (the plant), Model Exchange
 * (section 3.2: Event Mode and Continuous-Time Mode after initialisation): one bit per state
 * and, per API function, the mask of the states it may be called in.
 * fmu_common/c/fmi3_functions.c opens every function with one test of the instance's state
 * against its mask; on failure it logs the illegal call (FMI3_ILLEGAL_CALL) and returns
 * fmi3Error. Any fmi3Error moves the instance to FMI3_ERROR, where only the getters, the
 * FMU-state functions, fmi3Reset and fmi3FreeInstance remain.
 *
 * The states the FMUs reach keep the bit of their FMI 2.0 counterpart (fmi2_states.h:
 * Instantiated, InitializationMode, StepMode = StepComplete, EventMode,
 * ContinuousTimeMode, Terminated, Error, Fatal), so that the settable mask of a variable,
 * generated from the variable table for both versions, is tested by the same AND. A
 * Co-Simulation instance never enters Event Mode or Continuous-Time Mode, a Model Exchange
 * instance never Step Mode, so one mask per function serves both. Configuration Mode,
 * Reconfiguration Mode and Intermediate Update Mode are never entered: a function allowed
 * only there has the mask 0 and is refused in every state.
 */
#ifndef EHSS_FMI3_STATES_H
#define EHSS_FMI3_STATES_H

#include "fmi2_states.h"

enum {
    FMI3_INSTANTIATED = FMI2_INSTANTIATED,
    FMI3_INITIALIZATION_MODE = FMI2_INITIALIZATION_MODE,
    FMI3_STEP_MODE = FMI2_STEP_COMPLETE,
    FMI3_EVENT_MODE = FMI2_EVENT_MODE,
    FMI3_CONTINUOUS_TIME_MODE = FMI2_CONTINUOUS_TIME_MODE,
    FMI3_TERMINATED = FMI2_TERMINATED,
    FMI3_ERROR = FMI2_ERROR,
    FMI3_FATAL = FMI2_FATAL
};

#define FMI3_NEVER 0u
/* The two states of a Model Exchange instance after initialisation. */
#define FMI3_ME_RUNNING (FMI3_EVENT_MODE | FMI3_CONTINUOUS_TIME_MODE)
#define FMI3_ANY_STATE                                                                         \
    (FMI3_INSTANTIATED | FMI3_INITIALIZATION_MODE | FMI3_STEP_MODE | FMI3_ME_RUNNING |         \
     FMI3_TERMINATED | FMI3_ERROR | FMI3_FATAL)

#define MASK_fmi3SetDebugLogging (FMI3_ANY_STATE & ~FMI3_FATAL)
#define MASK_fmi3FreeInstance (FMI3_ANY_STATE & ~FMI3_FATAL)
#define MASK_fmi3EnterInitializationMode FMI3_INSTANTIATED
#define MASK_fmi3ExitInitializationMode FMI3_INITIALIZATION_MODE
/* Model Exchange only: Co-Simulation's eventModeUsed is refused. */
#define MASK_fmi3EnterEventMode FMI3_CONTINUOUS_TIME_MODE
#define MASK_fmi3Terminate (FMI3_STEP_MODE | FMI3_ME_RUNNING)
#define MASK_fmi3Reset MASK_fmi3FreeInstance
#define MASK_fmi3GetValues                                                                     \
    (FMI3_INITIALIZATION_MODE | FMI3_STEP_MODE | FMI3_ME_RUNNING | FMI3_TERMINATED | FMI3_ERROR)
#define MASK_fmi3SetValues                                                                     \
    (FMI3_INSTANTIATED | FMI3_INITIALIZATION_MODE | FMI3_STEP_MODE | FMI3_ME_RUNNING)
#define MASK_fmi3GetClock FMI3_NEVER /* no clocks: Event Mode only */
#define MASK_fmi3SetClock FMI3_NEVER
#define MASK_fmi3VariableDependencies                                                          \
    (FMI3_INSTANTIATED | FMI3_INITIALIZATION_MODE | FMI3_STEP_MODE | FMI3_TERMINATED |         \
     FMI3_ERROR)
#define MASK_fmi3FMUState MASK_fmi3FreeInstance
#define MASK_fmi3GetDirectionalDerivative MASK_fmi3GetValues
#define MASK_fmi3EnterConfigurationMode (FMI3_INSTANTIATED | FMI3_STEP_MODE | FMI3_EVENT_MODE)
#define MASK_fmi3ExitConfigurationMode FMI3_NEVER  /* Configuration Mode is never entered */
#define MASK_fmi3Intervals FMI3_NEVER              /* no clocks */
#define MASK_fmi3EvaluateDiscreteStates FMI3_NEVER /* clocked partitions only */
#define MASK_fmi3UpdateDiscreteStates FMI3_EVENT_MODE
#define MASK_fmi3EnterStepMode FMI3_NEVER /* Co-Simulation from Event Mode only */

/* Model Exchange (section 3.2.1). */
#define MASK_fmi3EnterContinuousTimeMode FMI3_EVENT_MODE
#define MASK_fmi3CompletedIntegratorStep FMI3_CONTINUOUS_TIME_MODE
#define MASK_fmi3SetTime FMI3_ME_RUNNING
#define MASK_fmi3SetContinuousStates FMI3_CONTINUOUS_TIME_MODE
#define MASK_fmi3GetModelValues                                                                \
    (FMI3_INITIALIZATION_MODE | FMI3_ME_RUNNING | FMI3_TERMINATED | FMI3_ERROR)
#define MASK_fmi3GetNumberOf MASK_fmi3FreeInstance
#define MASK_fmi3GetOutputDerivatives (FMI3_STEP_MODE | FMI3_TERMINATED | FMI3_ERROR)
#define MASK_fmi3DoStep FMI3_STEP_MODE
#define MASK_fmi3ActivateModelPartition FMI3_NEVER /* Scheduled Execution only */

/* The value reference of FMI 3.0's independent variable time [s] (fmu_common/fmi3.py
 * declares it): read by fmi3GetFloat64, never set. */
#define FMI3_TIME_VALUE_REFERENCE 2147483647u

/* The value reference of the first event indicator of a Model Exchange model (the table's
 * order; the others count down from it, fmu_common/fmi3.py: event_indicator_vr): FMI 3.0
 * declares event indicators as variables. Read by fmi3GetFloat64, never set. */
#define FMI3_EVENT_INDICATOR_VR (FMI3_TIME_VALUE_REFERENCE - 1u)
/* The most event indicators a model may have (fmi3GetFloat64 computes them on the stack). */
#define FMI3_MAX_EVENT_INDICATORS 64

/* The log line of a call the state forbids: model identifier, instance name, function,
 * state name (fmi3_state_name). */
#define FMI3_ILLEGAL_CALL "%s '%s': %s: illegal call sequence in state %s"

/* The name of a state bit as the FMI 3.0 standard writes it. */
static inline const char *fmi3_state_name(unsigned state) {
    switch (state) {
    case FMI3_INSTANTIATED: return "Instantiated";
    case FMI3_INITIALIZATION_MODE: return "InitializationMode";
    case FMI3_STEP_MODE: return "StepMode";
    case FMI3_EVENT_MODE: return "EventMode";
    case FMI3_CONTINUOUS_TIME_MODE: return "ContinuousTimeMode";
    case FMI3_TERMINATED: return "Terminated";
    case FMI3_ERROR: return "Error";
    case FMI3_FATAL: return "Fatal";
    default: return "unknown";
    }
}

#endif
