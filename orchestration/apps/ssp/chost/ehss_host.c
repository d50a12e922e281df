/*
 * ehss_host: the project's own co-simulation master in C, for the native FMUs on any
 * desktop without Python. It loads the FMUs of a system (each unpacked in a folder: its
 * binaries/<platform>/<model identifier> library), sets their parameters, connects outputs
 * to inputs and steps them at a fixed communication step in the order of the system file
 * (Gauss-Seidel: each component reads the values its sources have at that moment) with the
 * master's own step loop (orchestration/master/loop.c, in chunks of rows), then
 * writes the recorded outputs as CSV (%.17g: every double exactly) and prints a summary
 * with a 64-bit FNV-1a hash of every recorded bit.
 *
 *   ehss_host SYSTEM_FILE OUTPUT.csv
 *
 * The system file (written by orchestration/apps/ssp/chost/host.py from an SSP package), one
 * item per line, '#' starts a comment:
 *
 *   step NUM DEN                 communication step NUM/DEN s; t_k = (k NUM) / DEN
 *   steps N                      number of steps
 *   component NAME MODEL_ID GUID DIR   an FMU unpacked in DIR (the rest of the line);
 *                                the order of the lines is the stepping order
 *   component3 NAME MODEL_ID TOKEN DIR the same for an FMI 3.0 Co-Simulation FMU (its
 *                                instantiation token; Float64 and Int32 for Real, Integer)
 *   real NAME VR BITS            a Real start value: the IEEE-754 bits as 0x... (exact on
 *   integer NAME VR VALUE        every C library); an Integer start value
 *   connect FROM VR TO VR        an output of FROM to an input of TO
 *   record NAME VR LABEL         a Real output written to the CSV column LABEL
 *
 * Every FMI call is checked: a status worse than fmi2Warning ends the run with exit status
 * 1 and the FMU's log on stderr (every instance freed). Built for linux64 (gcc, dlopen)
 * and win64 (MinGW-w64, LoadLibrary) with the FMUs' flags (fmu_common/build.py), the
 * loaders of fmi2_loader.h and fmi3_loader.h beside this file. An FMI 3.0 component is
 * instantiated without event mode and early return and stepped by the same loop through
 * the master's FMI 3.0 call adapter (orchestration/master/fmi3_calls.c, compiled in).
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_loader.h"
#include "fmi3_calls.h"
#include "fmi3_loader.h"
#include "loop.h"

#define MAX_COMPONENTS 8
#define MAX_ITEMS 512
#define MAX_PATH_TEXT 1024

/* One component: its library, instance, the value references it gets set (its connected
 * inputs) and gets (the outputs the others or the record read from it), and the source of
 * each input (component and out slot). */
typedef struct {
    char name[64], model_identifier[128], guid[64], dir[MAX_PATH_TEXT];
    Fmi2Library library;
    int fmi3; /* an FMI 3.0 FMU: api3 and calls3, not api */
    Fmi2Api api;
    Fmi3Api api3;
    Fmi3Calls calls3; /* the step loop's handle of an FMI 3.0 component */
    void *instance;   /* fmi2Component or fmi3Instance */
    fmi2ValueReference in_vrs[MAX_ITEMS], out_vrs[MAX_ITEMS];
    size_t n_in, n_out;
    int in_source[MAX_ITEMS], in_slot[MAX_ITEMS];
} Component;

typedef struct {
    int component;
    fmi2ValueReference vr;
    int is_integer;
    double real;
    int integer;
} Start;

/* A recorded output: its component, out slot and, once planned, its cell in a row. */
typedef struct {
    int component, slot;
    int64_t cell;
    char label[128];
} Column;

/* A system and its run by the step loop of loop.c: one row of the record holds, per
 * component, a block of its inputs then a block of its outputs (columns in_col and
 * out_col); rows holds CHUNK_STEPS + 1 rows, the last one of a chunk becoming the first of
 * the next. */
typedef struct {
    Component comps[MAX_COMPONENTS];
    int n_comps;
    Start starts[MAX_ITEMS];
    int n_starts;
    Column columns[MAX_ITEMS];
    int n_columns;
    long long step_num, step_den, n_steps;
    EhssComponent steps[MAX_COMPONENTS];
    int64_t links[MAX_COMPONENTS][2 * MAX_ITEMS];
    int64_t n_cols;
    double *rows;
} System;

/* Steps per call of the step loop, and the FMI call names by its call index. */
#define CHUNK_STEPS 2000
static const char *const CALLS[3] = {"fmi2SetReal", "fmi2DoStep", "fmi2GetReal"};
static const char *const CALLS3[3] = {"fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64"};

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)category;
    if (status == fmi2OK) return;
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s] ", instance ? instance : "?");
    vfprintf(stderr, message, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message) {
    (void)category;
    if (status == fmi3OK) return;
    fprintf(stderr, "[%s] %s\n", env ? (const char *)env : "?", message ? message : "");
}

static int fail(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "ehss_host: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    return 1;
}

static int find_component(const System *s, const char *name) {
    for (int i = 0; i < s->n_comps; i++)
        if (strcmp(s->comps[i].name, name) == 0) return i;
    return -1;
}

/* The out slot of vr in component c (added if new); -1 when full. */
static int out_slot(Component *c, fmi2ValueReference vr) {
    for (size_t i = 0; i < c->n_out; i++)
        if (c->out_vrs[i] == vr) return (int)i;
    if (c->n_out >= MAX_ITEMS) return -1;
    c->out_vrs[c->n_out] = vr;
    return (int)c->n_out++;
}

static int parse_line(System *s, char *line, int number) {
    char *hash = strchr(line, '#');
    if (hash) *hash = '\0';
    char *key = strtok(line, " \t\r\n");
    if (key == NULL) return 0;
    char *a = strtok(NULL, " \t\r\n");
    char *b = strtok(NULL, " \t\r\n");
    char *c = strtok(NULL, " \t\r\n");
    if (strcmp(key, "step") == 0 && a && b) {
        s->step_num = atoll(a);
        s->step_den = atoll(b);
        return 0;
    }
    if (strcmp(key, "steps") == 0 && a) {
        s->n_steps = atoll(a);
        return 0;
    }
    if ((strcmp(key, "component") == 0 || strcmp(key, "component3") == 0) && a && b && c) {
        char *dir = strtok(NULL, "\r\n");
        if (dir == NULL || s->n_comps >= MAX_COMPONENTS)
            return fail("line %d: component", number);
        while (*dir == ' ' || *dir == '\t') dir++;
        Component *comp = &s->comps[s->n_comps++];
        comp->fmi3 = key[9] == '3';
        snprintf(comp->name, sizeof comp->name, "%s", a);
        snprintf(comp->model_identifier, sizeof comp->model_identifier, "%s", b);
        snprintf(comp->guid, sizeof comp->guid, "%s", c);
        snprintf(comp->dir, sizeof comp->dir, "%s", dir);
        return 0;
    }
    int ca = a ? find_component(s, a) : -1;
    if ((strcmp(key, "real") == 0 || strcmp(key, "integer") == 0) && ca >= 0 && b && c &&
        s->n_starts < MAX_ITEMS) {
        Start *st = &s->starts[s->n_starts++];
        st->component = ca;
        st->vr = (fmi2ValueReference)strtoul(b, NULL, 10);
        st->is_integer = key[0] == 'i';
        if (st->is_integer) {
            st->integer = atoi(c);
        } else {
            uint64_t bits = (uint64_t)strtoull(c, NULL, 16);
            memcpy(&st->real, &bits, sizeof st->real);
        }
        return 0;
    }
    if (strcmp(key, "connect") == 0 && ca >= 0 && b && c) {
        char *vr_to = strtok(NULL, " \t\r\n");
        int cb = find_component(s, c);
        if (cb < 0 || vr_to == NULL) return fail("line %d: connect", number);
        Component *to = &s->comps[cb];
        int slot = out_slot(&s->comps[ca], (fmi2ValueReference)strtoul(b, NULL, 10));
        if (slot < 0 || to->n_in >= MAX_ITEMS) return fail("line %d: too many", number);
        to->in_vrs[to->n_in] = (fmi2ValueReference)strtoul(vr_to, NULL, 10);
        to->in_source[to->n_in] = ca;
        to->in_slot[to->n_in] = slot;
        to->n_in++;
        return 0;
    }
    if (strcmp(key, "record") == 0 && ca >= 0 && b && c && s->n_columns < MAX_ITEMS) {
        Column *col = &s->columns[s->n_columns++];
        col->component = ca;
        col->slot = out_slot(&s->comps[ca], (fmi2ValueReference)strtoul(b, NULL, 10));
        snprintf(col->label, sizeof col->label, "%s", c);
        return col->slot < 0 ? fail("line %d: too many", number) : 0;
    }
    return fail("line %d: cannot read '%s'", number, key);
}

static int read_system(System *s, const char *path) {
    FILE *f = fopen(path, "r");
    if (f == NULL) return fail("cannot open %s", path);
    char line[2048];
    int number = 0, rc = 0;
    while (rc == 0 && fgets(line, sizeof line, f)) rc = parse_line(s, line, ++number);
    fclose(f);
    if (rc) return rc;
    if (s->n_comps == 0 || s->step_num <= 0 || s->step_den <= 0 || s->n_steps <= 0)
        return fail("%s: needs step, steps and at least one component", path);
    return 0;
}

/* Load the library of c and resolve its functions. */
static int load(Component *c) {
    char path[MAX_PATH_TEXT + 256];
    if (c->fmi3) {
        fmi3_binary_path(path, sizeof path, c->dir, c->model_identifier);
    } else {
        fmi2_binary_path(path, sizeof path, c->dir, c->model_identifier);
    }
    c->library = fmi2_library_open(path);
    if (c->library == NULL) {
        char reason[512];
        fmi2_library_error(reason, sizeof reason);
        return fail("%s: cannot load %s (%s)", c->name, path, reason);
    }
    const char *missing =
        c->fmi3 ? fmi3_api_load(c->library, &c->api3) : fmi2_api_load(c->library, &c->api);
    if (missing != NULL) return fail("%s: no %s in %s", c->name, missing, path);
    return 0;
}

/* The record layout and the step loop's view of every component (loop.h): each input's
 * link to its source's output cell, in the next row when the source steps before it
 * (Gauss-Seidel, the order of the system file). Returns 1 when out of memory. */
static int plan(System *s) {
    int64_t in_col[MAX_COMPONENTS], out_col[MAX_COMPONENTS], col = 0;
    for (int i = 0; i < s->n_comps; i++) {
        in_col[i] = col;
        col += (int64_t)s->comps[i].n_in;
        out_col[i] = col;
        col += (int64_t)s->comps[i].n_out;
    }
    s->n_cols = col > 0 ? col : 1;
    for (int i = 0; i < s->n_comps; i++) {
        Component *c = &s->comps[i];
        for (size_t j = 0; j < c->n_in; j++) {
            int source = c->in_source[j];
            s->links[i][2 * j] = in_col[i] + (int64_t)j;
            s->links[i][2 * j + 1] =
                out_col[source] + c->in_slot[j] + (source < i ? s->n_cols : 0);
        }
        EhssComponent *e = &s->steps[i];
        e->in_vrs = c->in_vrs;
        e->n_in = c->n_in;
        e->in_col = in_col[i];
        e->out_vrs = c->out_vrs;
        e->n_out = c->n_out;
        e->out_col = out_col[i];
        e->links = s->links[i];
        e->n_links = (int64_t)c->n_in;
    }
    for (int j = 0; j < s->n_columns; j++) {
        s->columns[j].cell = out_col[s->columns[j].component] + s->columns[j].slot;
    }
    s->rows = calloc((size_t)(CHUNK_STEPS + 1) * (size_t)s->n_cols, sizeof(double));
    return s->rows == NULL ? fail("out of memory") : 0;
}

/* The loaded functions and instance of c as the step loop calls them (the FMI 2.0
 * signatures of loop.h). */
static void bind_component(EhssComponent *e, Component *c) {
    if (c->fmi3) { /* through the adapter: its Fmi3Calls is the handle */
        c->calls3.instance = c->instance;
        c->calls3.set_float64 = (fmi3_set_float64_fn)c->api3.set_float64;
        c->calls3.do_step = (fmi3_do_step_fn)c->api3.do_step;
        c->calls3.get_float64 = (fmi3_get_float64_fn)c->api3.get_float64;
        e->handle = &c->calls3;
        e->set_real = ehss_fmi3_set_real;
        e->do_step = ehss_fmi3_do_step;
        e->get_real = ehss_fmi3_get_real;
        return;
    }
    e->handle = c->instance;
    e->set_real = (ehss_set_real_fn)c->api.set_real;
    e->do_step = (ehss_do_step_fn)c->api.do_step;
    e->get_real = (ehss_get_real_fn)c->api.get_real;
}

/* The FMU's resources folder as a file URI (file:///C:/... on Windows). */
static void resource_uri(const Component *c, char *out, size_t size) {
    const char *dir = c->dir;
    size_t n = (size_t)snprintf(out, size, "file://%s", dir[0] == '/' ? "" : "/");
    for (const char *p = dir; *p && n + 1 < size; p++) out[n++] = *p == '\\' ? '/' : *p;
    out[n] = '\0';
    strncat(out, "/resources", size - strlen(out) - 1);
}

#define CHECK(call, what)                                                                      \
    do {                                                                                       \
        int status_ = (int)(call); /* fmi2Status or fmi3Status: the same values */             \
        if (status_ > (int)fmi2Warning) {                                                      \
            fail("%s: %s failed (status %d)", c->name, what, status_);                         \
            return 1;                                                                          \
        }                                                                                      \
    } while (0)

static fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

/* Instantiate and initialise the FMI 3.0 component c (index i) with its start values and
 * get its outputs after initialisation into the first row. */
static int start3(System *s, int i, Component *c) {
    char path[MAX_PATH_TEXT + 64];
    snprintf(path, sizeof path, "%s" FMI2_SEPARATOR "resources" FMI2_SEPARATOR, c->dir);
    c->instance = c->api3.instantiate(c->name, c->guid, path, fmi3False, fmi3False, fmi3False,
                                      fmi3False, NULL, 0, c->name, logger3, NULL);
    if (c->instance == NULL) return fail("%s: fmi3InstantiateCoSimulation failed", c->name);
    CHECK(c->api3.enter_initialization_mode(c->instance, fmi3False, 0.0, 0.0, fmi3False, 0.0),
          "fmi3EnterInitializationMode");
    for (int k = 0; k < s->n_starts; k++) {
        const Start *st = &s->starts[k];
        if (st->component != i) continue;
        if (st->is_integer) {
            CHECK(c->api3.set_int32(c->instance, &st->vr, 1, &st->integer, 1), "fmi3SetInt32");
        } else {
            CHECK(c->api3.set_float64(c->instance, &st->vr, 1, &st->real, 1), "fmi3SetFloat64");
        }
    }
    CHECK(c->api3.exit_initialization_mode(c->instance), "fmi3ExitInitializationMode");
    CHECK(c->api3.get_float64(c->instance, c->out_vrs, c->n_out, s->rows + s->steps[i].out_col,
                              c->n_out),
          "fmi3GetFloat64");
    bind_component(&s->steps[i], c);
    return 0;
}

static int start(System *s) {
    for (int i = 0; i < s->n_comps; i++) {
        Component *c = &s->comps[i];
        char uri[MAX_PATH_TEXT + 64];
        if (load(c)) return 1;
        if (c->fmi3) {
            if (start3(s, i, c)) return 1;
            continue;
        }
        resource_uri(c, uri, sizeof uri);
        c->instance = c->api.instantiate(c->name, fmi2CoSimulation, c->guid, uri, &CALLBACKS,
                                         fmi2False, fmi2False);
        if (c->instance == NULL) return fail("%s: fmi2Instantiate failed", c->name);
        CHECK(c->api.setup_experiment(c->instance, fmi2False, 0.0, 0.0, fmi2False, 0.0),
              "fmi2SetupExperiment");
        CHECK(c->api.enter_initialization_mode(c->instance), "fmi2EnterInitializationMode");
        for (int k = 0; k < s->n_starts; k++) {
            const Start *st = &s->starts[k];
            if (st->component != i) continue;
            if (st->is_integer) {
                CHECK(c->api.set_integer(c->instance, &st->vr, 1, &st->integer),
                      "fmi2SetInteger");
            } else {
                CHECK(c->api.set_real(c->instance, &st->vr, 1, &st->real), "fmi2SetReal");
            }
        }
        CHECK(c->api.exit_initialization_mode(c->instance), "fmi2ExitInitializationMode");
        CHECK(c->api.get_real(c->instance, c->out_vrs, c->n_out, s->rows + s->steps[i].out_col),
              "fmi2GetReal");
        bind_component(&s->steps[i], c);
    }
    return 0;
}

static uint64_t fnv1a(uint64_t hash, double value) {
    unsigned char bytes[8];
    memcpy(bytes, &value, sizeof bytes);
    for (int i = 0; i < 8; i++) hash = (hash ^ bytes[i]) * 1099511628211ULL;
    return hash;
}

/* One CSV line: t, then the recorded cells of row; the hash continued over them. */
static uint64_t record(const System *s, FILE *out, double t, const double *row, uint64_t hash) {
    fprintf(out, "%.17g", t);
    for (int j = 0; j < s->n_columns; j++) {
        double v = row[s->columns[j].cell];
        fprintf(out, ",%.17g", v);
        hash = fnv1a(hash, v);
    }
    fprintf(out, "\n");
    return hash;
}

/* The steps in chunks of CHUNK_STEPS through the step loop of loop.c, every row written. */
static int run(System *s, FILE *out, uint64_t *hash) {
    static double times[CHUNK_STEPS];
    const double h = (double)s->step_num / (double)s->step_den;
    const size_t row_bytes = (size_t)s->n_cols * sizeof(double);
    *hash = record(s, out, 0.0, s->rows, 14695981039346656037ULL);
    for (long long k0 = 0; k0 < s->n_steps; k0 += CHUNK_STEPS) {
        long long m = s->n_steps - k0 < CHUNK_STEPS ? s->n_steps - k0 : CHUNK_STEPS;
        for (long long i = 0; i < m; i++) {
            times[i] = ((double)(k0 + i) * (double)s->step_num) / (double)s->step_den;
        }
        EhssFailure failure;
        int64_t done = ehss_run_steps(s->steps, s->n_comps, s->rows, s->n_cols, times, 0, m, h,
                                      0, &failure, NULL);
        for (int64_t r = 1; r <= done; r++) {
            double t = ((double)(k0 + r) * (double)s->step_num) / (double)s->step_den;
            *hash = record(s, out, t, s->rows + r * s->n_cols, *hash);
        }
        if (done < m) {
            const Component *c = &s->comps[failure.component];
            return fail("%s: %s failed (status %d)", c->name,
                        (c->fmi3 ? CALLS3 : CALLS)[failure.call], (int)failure.status);
        }
        memmove(s->rows, s->rows + m * s->n_cols, row_bytes);
    }
    return 0;
}

static void stop(System *s) {
    for (int i = s->n_comps - 1; i >= 0; i--) {
        Component *c = &s->comps[i];
        if (c->instance && c->fmi3) {
            c->api3.terminate(c->instance);
            c->api3.free_instance(c->instance);
        } else if (c->instance) {
            c->api.terminate(c->instance);
            c->api.free_instance(c->instance);
        }
        if (c->library) fmi2_library_close(c->library);
    }
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: ehss_host SYSTEM_FILE OUTPUT.csv\n");
        return 2;
    }
    static System system;
    if (read_system(&system, argv[1]) || plan(&system)) return 2;
    FILE *out = fopen(argv[2], "w");
    if (out == NULL) return fail("cannot write %s", argv[2]) + 1;
    fprintf(out, "time");
    for (int j = 0; j < system.n_columns; j++) fprintf(out, ",%s", system.columns[j].label);
    fprintf(out, "\n");
    uint64_t hash = 0;
    int rc = start(&system) || run(&system, out, &hash);
    fclose(out);
    stop(&system);
    if (rc) {
        free(system.rows);
        return 1;
    }
    printf("ehss_host %s: %lld steps of %lld/%lld s, %d components, %d columns\n",
           FMI2_PLATFORM, system.n_steps, system.step_num, system.step_den, system.n_comps,
           system.n_columns);
    for (int j = 0; j < system.n_columns; j++) {
        const Column *col = &system.columns[j];
        printf("  %s(end) = %.17g\n", col->label, system.rows[col->cell]);
    }
    printf("  hash %016llx\n", (unsigned long long)hash);
    free(system.rows);
    return 0;
}
