/*
 * The native signal source EhssSourceNative: the model part of the shared FMI 2.0 API
 * (fmu_common/c/fmi2_functions.c, model.h). It plays back the table
 * resources/ehss_source_table.bin exactly as orchestration/apps/ssp/source_table.py's
 * SignalTable.values_at does (the same operations): outputs at communication point t are
 * the table's values at t, linear between rows, the first row before t0 and the last after
 * the end; a time within SNAP grid steps of a row is that row exactly. After
 * initialisation they are the values at the start time, after doStep(t, h) at t + h.
 *
 * The table file (little-endian), written by orchestration/apps/ssp/source_fmu/native.py:
 *   "EHSSTAB1", uint32 number of columns (SOURCE_N_OUTPUTS, in output order), uint32 0,
 *   uint64 number of rows n >= 1, double t0 [s], double h [s] > 0,
 *   then n rows of the columns' doubles.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ehss_math.h"
#include "fmu_variant.h"
#include "model.h"
#include "source_variables.h"

#define TABLE_FILE "ehss_source_table.bin"
#define TABLE_MAGIC "EHSSTAB1"
/* source_table.SNAP: a time within this fraction of a step of row k is read as t_k. */
#define SNAP 1e-6

static const FmuVariable VARIABLES[SOURCE_N_NATIVE_VARIABLES] = {
    SOURCE_NATIVE_VARIABLES(FMU_VARIABLE)};
static const double STARTS[1] = {0.0}; /* the source has no parameters */

typedef struct {
    uint64_t n_rows;
    double t0, h;
    double *rows; /* n_rows x SOURCE_N_OUTPUTS */
} Table;

/* The model's data: the time of the outputs. */
typedef struct {
    double t;
} Source;

/* The file system path of the resources URI location (file:///dir, file:/dir, with %XX
 * escapes; on Windows file:///C:/dir is C:/dir), or 0 if it is no file URI. */
static int uri_path(const char *uri, char *out, size_t size) {
    const char *p;
    if (strncmp(uri, "file://", 7) == 0) {
        p = uri + 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(uri, "file:", 5) == 0) {
        p = uri + 5;
    } else {
        return 0;
    }
#if defined(_WIN32)
    if (p[0] == '/' && p[1] && p[2] == ':') p++; /* /C:/dir */
#endif
    size_t n = 0;
    for (; *p && n + 1 < size; p++) {
        unsigned hi, lo;
        if (p[0] == '%' && p[1] && p[2] && sscanf(p + 1, "%1x%1x", &hi, &lo) == 2) {
            out[n++] = (char)(hi * 16 + lo);
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
    return 1;
}

/* Read the table of m's resources into a new Table; NULL with the reason in m->message. */
static Table *load_table(ModelContext *m) {
    char dir[1024], path[1100];
    if (!uri_path(m->resource_location, dir, sizeof dir)) {
        snprintf(m->message, sizeof m->message, "fmuResourceLocation '%.400s' is no file URI",
                 m->resource_location);
        return NULL;
    }
    size_t len = strlen(dir);
    snprintf(path, sizeof path, "%s%s" TABLE_FILE, dir,
             len && (dir[len - 1] == '/' || dir[len - 1] == '\\') ? "" : "/");
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        snprintf(m->message, sizeof m->message, "cannot open the signal table %.400s", path);
        return NULL;
    }
    char magic[8];
    uint32_t columns, reserved;
    uint64_t n_rows;
    double t0, h;
    Table *t = NULL;
    if (fread(magic, 1, 8, f) == 8 && memcmp(magic, TABLE_MAGIC, 8) == 0 &&
        fread(&columns, sizeof columns, 1, f) == 1 &&
        fread(&reserved, sizeof reserved, 1, f) == 1 &&
        fread(&n_rows, sizeof n_rows, 1, f) == 1 && fread(&t0, sizeof t0, 1, f) == 1 &&
        fread(&h, sizeof h, 1, f) == 1 && columns == SOURCE_N_OUTPUTS && n_rows >= 1 &&
        n_rows < ((uint64_t)1 << 40) && h > 0.0 && t0 - t0 == 0.0 && h - h == 0.0) {
        t = (Table *)malloc(sizeof *t);
        double *rows = (double *)malloc((size_t)n_rows * SOURCE_N_OUTPUTS * sizeof(double));
        if (t != NULL && rows != NULL &&
            fread(rows, sizeof(double) * SOURCE_N_OUTPUTS, (size_t)n_rows, f) == n_rows) {
            t->n_rows = n_rows;
            t->t0 = t0;
            t->h = h;
            t->rows = rows;
        } else {
            free(rows);
            free(t);
            t = NULL;
        }
    }
    fclose(f);
    if (t == NULL) {
        snprintf(m->message, sizeof m->message, "%.400s is not a signal table of %d columns",
                 path, SOURCE_N_OUTPUTS);
    }
    return t;
}

/* SignalTable.locate and values_at: the outputs at time t. */
static void values_at(const Table *table, double t, double *out) {
    double pos = (t - table->t0) / table->h;
    double k = ehss_round_half_even(pos);
    double frac;
    double gap = pos - k;
    if ((gap < 0.0 ? -gap : gap) <= SNAP) {
        frac = 0.0;
    } else {
        k = ehss_floor(pos);
        frac = pos - k;
    }
    double last = (double)(table->n_rows - 1);
    if (k < 0.0) {
        k = 0.0;
        frac = 0.0;
    } else if (k >= last) {
        k = last;
        frac = 0.0;
    }
    const double *row = table->rows + (size_t)k * SOURCE_N_OUTPUTS;
    for (int j = 0; j < SOURCE_N_OUTPUTS; j++) {
        out[j] = frac == 0.0 ? row[j] : row[j] + frac * (row[j + SOURCE_N_OUTPUTS] - row[j]);
    }
}

static int start(ModelContext *m) {
    if (m->resource == NULL) {
        m->resource = load_table(m);
        if (m->resource == NULL) return 1;
    }
    Source *s = (Source *)m->data;
    s->t = m->start_time;
    values_at((const Table *)m->resource, s->t, m->outputs);
    return 0;
}

static int step(ModelContext *m, double t, double h) {
    Source *s = (Source *)m->data;
    s->t = t + h;
    values_at((const Table *)m->resource, s->t, m->outputs);
    return 0;
}

static double time_reached(const ModelContext *m) { return ((const Source *)m->data)->t; }

static void release(ModelContext *m) {
    Table *t = (Table *)m->resource;
    if (t != NULL) {
        free(t->rows);
        free(t);
        m->resource = NULL;
    }
}

const ModelInfo MODEL_INFO = {FMU_MODEL_IDENTIFIER,
                              FMU_GUID,
                              VARIABLES,
                              SOURCE_N_NATIVE_VARIABLES,
                              SOURCE_N_INPUTS,
                              SOURCE_N_OUTPUTS,
                              SOURCE_N_PARAMETERS,
                              STARTS,
                              sizeof(Source),
                              start,
                              step,
                              time_reached,
                              release,
                              0,
                              NULL,
                              NULL,
                              NULL};
