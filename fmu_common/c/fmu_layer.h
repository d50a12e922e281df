/*
 * What the project's FMI layers share below their API types (no fmi2 or fmi3 type is named
 * here): the native FMUs' FMU states, for both of their layers (fmi2_functions.c for FMI
 * 2.0, fmi3_functions.c for the FMI 3.0 twins); the checksum the pythonfmu FMUs' status
 * shim (pythonfmu_shim.c) also puts on its own serialized states; the formatting of a log
 * line; the length test of a Model Exchange vector.
 *
 * A snapshot (an fmi2FMUstate or fmi3FMUState) is one block: a header (FmuStateHeader: the
 * snapshot's size, the instance's state bit, its stale flag, its clock and, for Model
 * Exchange, its time), the instance's values and the model's plain data (model.h). A
 * serialized state is the snapshot and its checksum: FNV-1a (64 bits) of the FMU's GUID or
 * instantiation token and the snapshot, so that bytes this FMU did not serialize (altered,
 * truncated, another FMU's) are refused rather than restored as a state.
 *
 * Each function returns NULL on success, else the reason the layer logs with its own status
 * type ("not a state of this FMU", "out of memory", ...).
 */
#ifndef EHSS_FMU_LAYER_H
#define EHSS_FMU_LAYER_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "fmi2_states.h"

/* Not exported from the FMU's library. */
#if defined(__GNUC__) && !defined(_WIN32)
#define FMU_INTERNAL __attribute__((visibility("hidden")))
#else
#define FMU_INTERNAL
#endif

/* The start of a snapshot: what an instance keeps beside its values and the model's data. */
typedef struct {
    size_t size;    /* of the whole snapshot, bytes: a snapshot of another FMU differs */
    unsigned state; /* the FMI state bit */
    int stale;      /* outputs or locals wait for the model */
    Fmi2Clock clock;
    double time; /* Model Exchange: the time set by the host, s */
} FmuStateHeader;

/* The parts of an instance a snapshot copies, and the token its serialization checks. */
typedef struct {
    double *values;
    size_t n_values;
    void *data; /* the model's plain data */
    size_t data_size;
    const char *token; /* the GUID (FMI 2.0) or instantiation token (FMI 3.0) */
} FmuStateParts;

/* The size of a snapshot and of a serialized one, bytes. */
FMU_INTERNAL size_t fmu_state_size(const FmuStateParts *p);
FMU_INTERNAL size_t fmu_state_serialized_size(const FmuStateParts *p);

/* GetFMUstate: header (its size is filled in here), values and data into *state, which is
 * allocated when NULL. */
FMU_INTERNAL const char *fmu_state_get(const FmuStateParts *p, FmuStateHeader header,
                                       void **state);

/* SetFMUstate: the snapshot state back into the values and data, its header into *header.
 * Nothing is changed when state is NULL or not a snapshot of this FMU. */
FMU_INTERNAL const char *fmu_state_set(const FmuStateParts *p, const void *state,
                                       FmuStateHeader *header);

/* FreeFMUstate: frees *state and sets it NULL. */
FMU_INTERNAL void fmu_state_free(void **state);

/* SerializeFMUstate: the snapshot state and its checksum into bytes[0 .. size). */
FMU_INTERNAL const char *fmu_state_serialize(const FmuStateParts *p, const void *state,
                                             unsigned char *bytes, size_t size);

/* DeSerializeFMUstate: bytes[0 .. size), checked, into *state (allocated when NULL). */
FMU_INTERNAL const char *fmu_state_deserialize(const FmuStateParts *p,
                                               const unsigned char *bytes, size_t size,
                                               void **state);

/* The start of FNV-1a (64 bits), and its continuation from hash over bytes[0 .. n). */
#define FMU_FNV1A_START 14695981039346656037ULL
FMU_INTERNAL uint64_t fmu_fnv1a(uint64_t hash, const void *bytes, size_t n);

/* A log line from the variadic arguments after fmt into the array buf (a function's body
 * whose last named parameter is fmt). */
#define FMU_FORMAT(buf, fmt)                                                                   \
    do {                                                                                       \
        va_list ap_;                                                                           \
        va_start(ap_, fmt);                                                                    \
        vsnprintf(buf, sizeof buf, fmt, ap_);                                                  \
        va_end(ap_);                                                                           \
    } while (0)

/* The test of a vector a Model Exchange function is handed (what: its name in the FMI
 * standard; n elements at v; the model has expected): 0 if it fits, else 1 with the reason
 * in why. */
FMU_INTERNAL int fmu_vector_refused(const char *what, const void *v, size_t n, size_t expected,
                                    char *why, size_t len);

#endif
