/*
 * ehss_host: the project's own co-simulation master in C, for the native FMUs on any
 * desktop without Python. It loads the FMUs of a system (each unpacked in a folder: its
 * binaries/<platform>/<model identifier> library), sets their parameters, connects outputs
 * to inputs and steps them at a fixed communication step in the order of the system file
 * (Gauss-Seidel: each component reads the values its sources have at that moment), then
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
 *   real NAME VR BITS            a Real start value: the IEEE-754 bits as 0x... (exact on
 *   integer NAME VR VALUE        every C library); an Integer start value
 *   connect FROM VR TO VR        an output of FROM to an input of TO
 *   record NAME VR LABEL         a Real output written to the CSV column LABEL
 *
 * Every FMI call is checked: a status worse than fmi2Warning ends the run with exit status
 * 1 and the FMU's log on stderr (every instance freed). Built for linux64 (gcc, dlopen)
 * and win64 (MinGW-w64, LoadLibrary) with the FMUs' flags (fmu_common/build.py).
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#if defined(_WIN32)
#include <windows.h>
#define HOST_PLATFORM "win64"
#define HOST_SUFFIX ".dll"
#define HOST_SEPARATOR "\\"
typedef HMODULE Library;
static Library library_open(const char *path) { return LoadLibraryA(path); }
static void *library_symbol(Library lib, const char *name) {
    FARPROC proc = GetProcAddress(lib, name);
    void *symbol;
    memcpy(&symbol, &proc, sizeof symbol);
    return symbol;
}
static void library_close(Library lib) { FreeLibrary(lib); }
/* Why the last library_open failed: the system error code and its text (126: the library
 * or a DLL it imports was not found). */
static void library_error(char *text, size_t size) {
    DWORD code = GetLastError();
    int n = snprintf(text, size, "error %lu: ", (unsigned long)code);
    if (n < 0 || (size_t)n >= size) return;
    if (FormatMessageA(FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, NULL, code,
                       0, text + n, (DWORD)(size - (size_t)n), NULL) == 0)
        snprintf(text + n, size - (size_t)n, "no message");
    for (char *end = text + strlen(text); end > text && (end[-1] == '\n' || end[-1] == '\r');)
        *--end = '\0';
}
#else
#include <dlfcn.h>
#define HOST_PLATFORM "linux64"
#define HOST_SUFFIX ".so"
#define HOST_SEPARATOR "/"
typedef void *Library;
static Library library_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(Library lib, const char *name) { return dlsym(lib, name); }
static void library_close(Library lib) { dlclose(lib); }
/* Why the last library_open failed: the dynamic loader's message. */
static void library_error(char *text, size_t size) {
    const char *reason = dlerror();
    snprintf(text, size, "%s", reason ? reason : "no message");
}
#endif

#define MAX_COMPONENTS 8
#define MAX_ITEMS 512
#define MAX_PATH_TEXT 1024

/* The FMI functions the host calls, resolved once per component. */
typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization_mode;
    fmi2ExitInitializationModeTYPE *exit_initialization_mode;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2DoStepTYPE *do_step;
} Api;

/* One component: its library, instance, the values it reads from its sources (inputs)
 * and the outputs the others or the record read from it. */
typedef struct {
    char name[64], model_identifier[128], guid[64], dir[MAX_PATH_TEXT];
    Library library;
    Api api;
    fmi2Component instance;
    fmi2ValueReference in_vrs[MAX_ITEMS], out_vrs[MAX_ITEMS];
    double in_values[MAX_ITEMS], out_values[MAX_ITEMS];
    size_t n_in, n_out;
    int in_source[MAX_ITEMS], in_slot[MAX_ITEMS]; /* component and out slot of each input */
} Component;

typedef struct {
    int component;
    fmi2ValueReference vr;
    int is_integer;
    double real;
    int integer;
} Start;

typedef struct {
    int component, slot;
    char label[128];
} Column;

typedef struct {
    Component comps[MAX_COMPONENTS];
    int n_comps;
    Start starts[MAX_ITEMS];
    int n_starts;
    Column columns[MAX_ITEMS];
    int n_columns;
    long long step_num, step_den, n_steps;
} System;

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
    if (strcmp(key, "component") == 0 && a && b && c) {
        char *dir = strtok(NULL, "\r\n");
        if (dir == NULL || s->n_comps >= MAX_COMPONENTS)
            return fail("line %d: component", number);
        while (*dir == ' ' || *dir == '\t') dir++;
        Component *comp = &s->comps[s->n_comps++];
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

/* c->api.field = the library's function (memcpy: ISO C has no cast between object
 * and function pointers). */
#define RESOLVE(field, function)                                                               \
    do {                                                                                       \
        void *symbol_ = library_symbol(c->library, #function);                                 \
        if (symbol_ == NULL) return fail("%s: no %s in %s", c->name, #function, path);         \
        memcpy(&c->api.field, &symbol_, sizeof symbol_);                                       \
    } while (0)

/* Load the library of c and resolve its functions. */
static int load(Component *c) {
    char path[MAX_PATH_TEXT + 256];
    snprintf(path, sizeof path,
             "%s" HOST_SEPARATOR "binaries" HOST_SEPARATOR HOST_PLATFORM HOST_SEPARATOR
             "%s" HOST_SUFFIX,
             c->dir, c->model_identifier);
    c->library = library_open(path);
    if (c->library == NULL) {
        char reason[512];
        library_error(reason, sizeof reason);
        return fail("%s: cannot load %s (%s)", c->name, path, reason);
    }
    RESOLVE(instantiate, fmi2Instantiate);
    RESOLVE(free_instance, fmi2FreeInstance);
    RESOLVE(setup_experiment, fmi2SetupExperiment);
    RESOLVE(enter_initialization_mode, fmi2EnterInitializationMode);
    RESOLVE(exit_initialization_mode, fmi2ExitInitializationMode);
    RESOLVE(terminate, fmi2Terminate);
    RESOLVE(set_real, fmi2SetReal);
    RESOLVE(get_real, fmi2GetReal);
    RESOLVE(set_integer, fmi2SetInteger);
    RESOLVE(do_step, fmi2DoStep);
    return 0;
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
        fmi2Status status_ = (call);                                                           \
        if (status_ > fmi2Warning) {                                                           \
            fail("%s: %s failed (status %d)", c->name, what, (int)status_);                    \
            return 1;                                                                          \
        }                                                                                      \
    } while (0)

static fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

static int start(System *s) {
    for (int i = 0; i < s->n_comps; i++) {
        Component *c = &s->comps[i];
        char uri[MAX_PATH_TEXT + 64];
        if (load(c)) return 1;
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
        CHECK(c->api.get_real(c->instance, c->out_vrs, c->n_out, c->out_values), "fmi2GetReal");
    }
    return 0;
}

static uint64_t fnv1a(uint64_t hash, double value) {
    unsigned char bytes[8];
    memcpy(bytes, &value, sizeof bytes);
    for (int i = 0; i < 8; i++) hash = (hash ^ bytes[i]) * 1099511628211ULL;
    return hash;
}

static uint64_t record(const System *s, FILE *out, double t, uint64_t hash) {
    fprintf(out, "%.17g", t);
    for (int j = 0; j < s->n_columns; j++) {
        double v = s->comps[s->columns[j].component].out_values[s->columns[j].slot];
        fprintf(out, ",%.17g", v);
        hash = fnv1a(hash, v);
    }
    fprintf(out, "\n");
    return hash;
}

static int run(System *s, FILE *out, uint64_t *hash) {
    double h = (double)s->step_num / (double)s->step_den;
    *hash = record(s, out, 0.0, 14695981039346656037ULL);
    for (long long k = 0; k < s->n_steps; k++) {
        double t = ((double)k * (double)s->step_num) / (double)s->step_den;
        for (int i = 0; i < s->n_comps; i++) {
            Component *c = &s->comps[i];
            for (size_t j = 0; j < c->n_in; j++)
                c->in_values[j] = s->comps[c->in_source[j]].out_values[c->in_slot[j]];
            if (c->n_in)
                CHECK(c->api.set_real(c->instance, c->in_vrs, c->n_in, c->in_values),
                      "fmi2SetReal");
            CHECK(c->api.do_step(c->instance, t, h, fmi2True), "fmi2DoStep");
            CHECK(c->api.get_real(c->instance, c->out_vrs, c->n_out, c->out_values),
                  "fmi2GetReal");
        }
        *hash = record(s, out, ((double)(k + 1) * (double)s->step_num) / (double)s->step_den,
                       *hash);
    }
    return 0;
}

static void stop(System *s) {
    for (int i = s->n_comps - 1; i >= 0; i--) {
        Component *c = &s->comps[i];
        if (c->instance) {
            c->api.terminate(c->instance);
            c->api.free_instance(c->instance);
        }
        if (c->library) library_close(c->library);
    }
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: ehss_host SYSTEM_FILE OUTPUT.csv\n");
        return 2;
    }
    static System system;
    if (read_system(&system, argv[1])) return 2;
    FILE *out = fopen(argv[2], "w");
    if (out == NULL) return fail("cannot write %s", argv[2]) + 1;
    fprintf(out, "time");
    for (int j = 0; j < system.n_columns; j++) fprintf(out, ",%s", system.columns[j].label);
    fprintf(out, "\n");
    uint64_t hash = 0;
    int rc = start(&system) || run(&system, out, &hash);
    fclose(out);
    stop(&system);
    if (rc) return 1;
    printf("ehss_host %s: %lld steps of %lld/%lld s, %d components, %d columns\n",
           HOST_PLATFORM, system.n_steps, system.step_num, system.step_den, system.n_comps,
           system.n_columns);
    for (int j = 0; j < system.n_columns; j++) {
        const Column *col = &system.columns[j];
        printf("  %s(end) = %.17g\n", col->label,
               system.comps[col->component].out_values[col->slot]);
    }
    printf("  hash %016llx\n", (unsigned long long)hash);
    return 0;
}
