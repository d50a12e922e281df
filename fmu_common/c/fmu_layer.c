/*
 * What the project's FMI layers share below their API types (fmu_layer.h).
 */
#include "fmu_layer.h"

#include <stdlib.h>
#include <string.h>

uint64_t fmu_fnv1a(uint64_t hash, const void *bytes, size_t n) {
    for (size_t i = 0; i < n; i++) {
        hash ^= ((const unsigned char *)bytes)[i];
        hash *= 1099511628211ULL;
    }
    return hash;
}

size_t fmu_state_size(const FmuStateParts *p) {
    return sizeof(FmuStateHeader) + p->n_values * sizeof(double) + p->data_size;
}

size_t fmu_state_serialized_size(const FmuStateParts *p) {
    return fmu_state_size(p) + sizeof(uint64_t);
}

static uint64_t checksum(const FmuStateParts *p, const unsigned char *snapshot) {
    uint64_t hash = fmu_fnv1a(FMU_FNV1A_START, p->token, strlen(p->token));
    return fmu_fnv1a(hash, snapshot, fmu_state_size(p));
}

/* A new snapshot, or the host's to overwrite; NULL when out of memory. */
static unsigned char *snapshot_of(const FmuStateParts *p, void *given) {
    return given ? (unsigned char *)given : (unsigned char *)malloc(fmu_state_size(p));
}

const char *fmu_state_get(const FmuStateParts *p, FmuStateHeader header, void **state) {
    if (state == NULL) return "FMUstate must not be NULL";
    unsigned char *blob = snapshot_of(p, *state);
    if (blob == NULL) return "out of memory";
    header.size = fmu_state_size(p);
    memcpy(blob, &header, sizeof header);
    memcpy(blob + sizeof header, p->values, p->n_values * sizeof(double));
    memcpy(blob + sizeof header + p->n_values * sizeof(double), p->data, p->data_size);
    *state = blob;
    return NULL;
}

const char *fmu_state_set(const FmuStateParts *p, const void *state, FmuStateHeader *header) {
    const unsigned char *blob = (const unsigned char *)state;
    if (blob == NULL) return "not a state of this FMU";
    FmuStateHeader read;
    memcpy(&read, blob, sizeof read);
    if (read.size != fmu_state_size(p)) return "not a state of this FMU";
    *header = read;
    memcpy(p->values, blob + sizeof read, p->n_values * sizeof(double));
    memcpy(p->data, blob + sizeof read + p->n_values * sizeof(double), p->data_size);
    return NULL;
}

void fmu_state_free(void **state) {
    if (state == NULL || *state == NULL) return;
    free(*state);
    *state = NULL;
}

const char *fmu_state_serialize(const FmuStateParts *p, const void *state, unsigned char *bytes,
                                size_t size) {
    if (state == NULL || bytes == NULL || size < fmu_state_serialized_size(p)) {
        return "buffer too small";
    }
    uint64_t sum = checksum(p, (const unsigned char *)state);
    memcpy(bytes, state, fmu_state_size(p));
    memcpy(bytes + fmu_state_size(p), &sum, sizeof sum);
    return NULL;
}

const char *fmu_state_deserialize(const FmuStateParts *p, const unsigned char *bytes,
                                  size_t size, void **state) {
    uint64_t sum;
    if (bytes == NULL || state == NULL || size != fmu_state_serialized_size(p)) {
        return "not a state of this FMU";
    }
    memcpy(&sum, bytes + fmu_state_size(p), sizeof sum);
    if (sum != checksum(p, bytes)) return "not a state of this FMU";
    unsigned char *blob = snapshot_of(p, *state);
    if (blob == NULL) return "out of memory";
    memcpy(blob, bytes, fmu_state_size(p));
    *state = blob;
    return NULL;
}

int fmu_vector_refused(const char *what, const void *v, size_t n, size_t expected, char *why,
                       size_t len) {
    if (n == expected && (n == 0 || v != NULL)) return 0;
    if (n == expected) {
        snprintf(why, len, "%s is NULL", what);
    } else {
        snprintf(why, len, "%s has %zu elements, the model has %zu", what, n, expected);
    }
    return 1;
}
