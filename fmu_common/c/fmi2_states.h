/*
 * The FMI 2.0 call sequences of Co-Simulation (FMI 2.0.1, section 4.2.4) and Model Exchange
 * (section 3.2.3): one bit per state and, per API function, the mask of the states it may
 * be called in. The two interfaces share Instantiated, InitializationMode, Terminated,
 * Error and Fatal; Co-Simulation adds the step states, Model Exchange EventMode and
 * ContinuousTimeMode. An instance of one interface never enters a state of the other, so
 * one mask per function serves both (fmi2DoStep is refused in EventMode, fmi2SetTime after
 * a step). A function opens with
 * one test of the instance's state against its mask; on failure it logs the illegal call
 * (FMI2_ILLEGAL_CALL) and returns fmi2Error. Any fmi2Error moves the instance to
 * FMI2_ERROR, where only the getters, the FMU-state functions, fmi2Reset and
 * fmi2FreeInstance remain. fmi2DoStep also checks its arguments (fmi2_step_refused).
 *
 * Applied by fmu_common/c/fmi2_common.h (fmi2_allowed, FMI2_CHECK_STATE), the part that the
 * native FMUs' API (fmi2_functions.c) and the status shim of the pythonfmu FMUs
 * (pythonfmu_shim.c) share: one definition for both.
 */
#ifndef EHSS_FMI2_STATES_H
#define EHSS_FMI2_STATES_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>

typedef enum {
    FMI2_INSTANTIATED = 1 << 0,
    FMI2_INITIALIZATION_MODE = 1 << 1,
    FMI2_STEP_COMPLETE = 1 << 2,
    FMI2_STEP_IN_PROGRESS = 1 << 3,
    FMI2_STEP_FAILED = 1 << 4,
    FMI2_STEP_CANCELED = 1 << 5,
    FMI2_TERMINATED = 1 << 6,
    FMI2_ERROR = 1 << 7,
    FMI2_FATAL = 1 << 8,
    FMI2_EVENT_MODE = 1 << 9,
    FMI2_CONTINUOUS_TIME_MODE = 1 << 10
} Fmi2State;

#define FMI2_ANY_STATE 0x7ff
/* The two states of a Model Exchange instance after initialisation. */
#define FMI2_ME_RUNNING (FMI2_EVENT_MODE | FMI2_CONTINUOUS_TIME_MODE)

#define MASK_fmi2SetDebugLogging (FMI2_ANY_STATE & ~FMI2_FATAL)
#define MASK_fmi2FreeInstance                                                                  \
    (FMI2_INSTANTIATED | FMI2_INITIALIZATION_MODE | FMI2_STEP_COMPLETE | FMI2_STEP_FAILED |    \
     FMI2_STEP_CANCELED | FMI2_TERMINATED | FMI2_ERROR | FMI2_ME_RUNNING)
#define MASK_fmi2SetupExperiment FMI2_INSTANTIATED
#define MASK_fmi2EnterInitializationMode FMI2_INSTANTIATED
#define MASK_fmi2ExitInitializationMode FMI2_INITIALIZATION_MODE
#define MASK_fmi2Terminate (FMI2_STEP_COMPLETE | FMI2_STEP_FAILED | FMI2_ME_RUNNING)
#define MASK_fmi2Reset MASK_fmi2FreeInstance
#define MASK_fmi2GetReal                                                                       \
    (FMI2_INITIALIZATION_MODE | FMI2_STEP_COMPLETE | FMI2_STEP_FAILED | FMI2_STEP_CANCELED |   \
     FMI2_TERMINATED | FMI2_ERROR | FMI2_ME_RUNNING)
#define MASK_fmi2GetInteger MASK_fmi2GetReal
#define MASK_fmi2GetBoolean MASK_fmi2GetReal
#define MASK_fmi2GetString MASK_fmi2GetReal
#define MASK_fmi2SetReal                                                                       \
    (FMI2_INSTANTIATED | FMI2_INITIALIZATION_MODE | FMI2_STEP_COMPLETE | FMI2_ME_RUNNING)
#define MASK_fmi2SetInteger MASK_fmi2SetReal
#define MASK_fmi2SetBoolean MASK_fmi2SetReal
#define MASK_fmi2SetString MASK_fmi2SetReal
#define MASK_fmi2GetFMUstate MASK_fmi2FreeInstance
#define MASK_fmi2SetFMUstate MASK_fmi2FreeInstance
#define MASK_fmi2FreeFMUstate MASK_fmi2FreeInstance
#define MASK_fmi2SerializedFMUstateSize MASK_fmi2FreeInstance
#define MASK_fmi2SerializeFMUstate MASK_fmi2FreeInstance
#define MASK_fmi2DeSerializeFMUstate MASK_fmi2FreeInstance
#define MASK_fmi2GetDirectionalDerivative MASK_fmi2GetReal
#define MASK_fmi2SetRealInputDerivatives MASK_fmi2SetReal
#define MASK_fmi2GetRealOutputDerivatives                                                      \
    (FMI2_STEP_COMPLETE | FMI2_STEP_FAILED | FMI2_STEP_CANCELED | FMI2_TERMINATED | FMI2_ERROR)
#define MASK_fmi2DoStep FMI2_STEP_COMPLETE
#define MASK_fmi2CancelStep FMI2_STEP_IN_PROGRESS
#define MASK_fmi2GetStatus                                                                     \
    (FMI2_STEP_COMPLETE | FMI2_STEP_IN_PROGRESS | FMI2_STEP_FAILED | FMI2_TERMINATED)
#define MASK_fmi2GetRealStatus MASK_fmi2GetStatus
#define MASK_fmi2GetIntegerStatus MASK_fmi2GetStatus
#define MASK_fmi2GetBooleanStatus MASK_fmi2GetStatus
#define MASK_fmi2GetStringStatus MASK_fmi2GetStatus

/* Model Exchange only (FMI 2.0.1, section 3.2.3). */
#define MASK_fmi2EnterEventMode FMI2_ME_RUNNING
#define MASK_fmi2NewDiscreteStates FMI2_EVENT_MODE
#define MASK_fmi2EnterContinuousTimeMode FMI2_EVENT_MODE
#define MASK_fmi2CompletedIntegratorStep FMI2_CONTINUOUS_TIME_MODE
#define MASK_fmi2SetTime FMI2_ME_RUNNING
#define MASK_fmi2SetContinuousStates FMI2_CONTINUOUS_TIME_MODE
#define MASK_fmi2GetEventIndicators                                                            \
    (FMI2_INITIALIZATION_MODE | FMI2_ME_RUNNING | FMI2_TERMINATED | FMI2_ERROR)
#define MASK_fmi2GetContinuousStates MASK_fmi2GetEventIndicators
#define MASK_fmi2GetDerivatives MASK_fmi2GetEventIndicators
#define MASK_fmi2GetNominalsOfContinuousStates                                                 \
    (FMI2_INSTANTIATED | FMI2_ME_RUNNING | FMI2_TERMINATED | FMI2_ERROR)

/* The states in which a variable may be set, one mask per value reference (generated from
 * the variable table: fmu_common/codegen.py): an input wherever setting is allowed, a
 * fixed parameter until initialisation ends, an output or a local never. A setter's check
 * of one variable is then one AND with the instance's state. */
#define SETTABLE_INPUT MASK_fmi2SetReal
#define SETTABLE_PARAMETER (FMI2_INSTANTIATED | FMI2_INITIALIZATION_MODE)
#define SETTABLE_NEVER 0

/* The log line of a call the state forbids: model identifier, instance name, function,
 * state name (fmi2_state_name). */
#define FMI2_ILLEGAL_CALL "%s '%s': %s: illegal call sequence in state %s"

/* The name of a state bit as the standard writes it. */
static inline const char *fmi2_state_name(unsigned state) {
    switch (state) {
    case FMI2_INSTANTIATED: return "Instantiated";
    case FMI2_INITIALIZATION_MODE: return "InitializationMode";
    case FMI2_STEP_COMPLETE: return "StepComplete";
    case FMI2_STEP_IN_PROGRESS: return "StepInProgress";
    case FMI2_STEP_FAILED: return "StepFailed";
    case FMI2_STEP_CANCELED: return "StepCanceled";
    case FMI2_TERMINATED: return "Terminated";
    case FMI2_ERROR: return "Error";
    case FMI2_FATAL: return "Fatal";
    case FMI2_EVENT_MODE: return "EventMode";
    case FMI2_CONTINUOUS_TIME_MODE: return "ContinuousTimeMode";
    default: return "unknown";
    }
}

/* Where the instance's clock stands: the start and (optional) stop time of
 * fmi2SetupExperiment and the communication point the next fmi2DoStep must start at. Part
 * of a saved FMU state. */
typedef struct {
    double start_time;
    double stop_time;
    int stop_defined;
    double next_point;
} Fmi2Clock;

/* The clock of a fresh (or reset) instance: start 0, no stop time (FMI 2.0 defaults). */
static inline void fmi2_clock_reset(Fmi2Clock *clock) {
    clock->start_time = 0.0;
    clock->stop_time = 0.0;
    clock->stop_defined = 0;
    clock->next_point = 0.0;
}

/* How far a communication point may lie from the expected one: a host that accumulates
 * t += h, or computes t_k = k h, lands within a few ulps of it; 1e-9 of the step (plus
 * 8 ulps of t) separates that from a gap or an overlap. */
static inline double fmi2_time_tolerance(double t, double h) {
    return 1e-9 * h + 8.0 * DBL_EPSILON * fabs(t);
}

/* A time (or step) as the shortest decimal that reads back exactly, e.g. "0.003". */
static inline void fmi2_format_time(double t, char *out, size_t size) {
    for (int precision = 1; precision <= 17; precision++) {
        snprintf(out, size, "%.*g", precision, t);
        double back;
        if (sscanf(out, "%lf", &back) == 1 && back == t) return;
    }
}

/* Why fmi2DoStep(t, h) cannot be taken with this clock (the reason into why[0 .. size)):
 * h not finite and > 0, t not the expected communication point (a gap or an overlap), or
 * t + h beyond a defined stop time. Returns 0 when the step may be taken. */
static inline int fmi2_step_refused(const Fmi2Clock *clock, double t, double h, char *why,
                                    size_t size) {
    char a[32], b[32];
    if (!isfinite(t)) {
        fmi2_format_time(t, a, sizeof a);
        snprintf(why, size, "currentCommunicationPoint must be finite, got %s", a);
        return 1;
    }
    if (!(h > 0.0) || !isfinite(h)) {
        fmi2_format_time(h, a, sizeof a);
        snprintf(why, size, "communicationStepSize must be finite and > 0, got %s", a);
        return 1;
    }
    double tolerance = fmi2_time_tolerance(clock->next_point, h);
    if (!(fabs(t - clock->next_point) <= tolerance)) {
        fmi2_format_time(t, a, sizeof a);
        fmi2_format_time(clock->next_point, b, sizeof b);
        snprintf(why, size,
                 "currentCommunicationPoint = %s s does not continue the last "
                 "communication point %s s (%s)",
                 a, b, t > clock->next_point ? "a gap" : "an overlap");
        return 1;
    }
    if (clock->stop_defined && t + h > clock->stop_time + tolerance) {
        fmi2_format_time(t + h, a, sizeof a);
        fmi2_format_time(clock->stop_time, b, sizeof b);
        snprintf(why, size,
                 "the step to %s s ends after the stop time %s s of "
                 "fmi2SetupExperiment",
                 a, b);
        return 1;
    }
    return 0;
}

#endif
