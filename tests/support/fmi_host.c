/*
 * A minimal FMI 2.0 Co-Simulation host in C (no Python), for the teardown and leak tests
 * (tests/test_fmu_teardown.py): loads each FMU's linux64 binary with the C hosts' one
 * loader (orchestration/apps/ssp/chost/fmi2_loader.h), runs one mode and returns from main,
 * so that the process exit runs every library's destructors.
 *
 * usage: fmi_host MODE N DIR ID GUID [DIR ID GUID ...]
 *   DIR unpacked FMU folder, ID model identifier, GUID from its modelDescription.xml
 *   MODE instfree  instantiate every FMU, then free, nothing between
 *        full      instantiate, setup, enter, exit, N doStep of 1 ms, terminate, free
 *        static    as full without terminate and free: an atexit handler registered
 *                  before the FMUs were loaded does both during exit() (a host whose
 *                  instances are owned by a static object)
 *        cycles    N times per FMU: instantiate, initialise, 3 doStep, terminate, free;
 *                  prints "rss CYCLE KB" after cycle N/10 and after cycle N
 * Exit status 0 when every call succeeded; what each call returned goes to stderr.
 */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_loader.h"

#define MAX_FMUS 4
#define H 1e-3

typedef struct {
    const char *id, *guid;
    char resources[4200];
    Fmi2Api api;
    fmi2Component c;
} Fmu;

static Fmu fmus[MAX_FMUS];
static int n_fmus = 0;
static int failures = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)category;
    if (status > fmi2Warning) fprintf(stderr, "log %s (%d): %s\n", name, (int)status, message);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void check(const Fmu *f, const char *call, fmi2Status status) {
    if (status > fmi2Warning) {
        fprintf(stderr, "%s: %s returned %d\n", f->id, call, (int)status);
        failures++;
    }
}

static long rss_kb(void) {
    FILE *file = fopen("/proc/self/status", "r");
    char line[256];
    long kb = -1;
    while (file != NULL && fgets(line, sizeof line, file) != NULL) {
        if (strncmp(line, "VmRSS:", 6) == 0) {
            kb = atol(line + 6);
            break;
        }
    }
    if (file != NULL) fclose(file);
    return kb;
}

static int instantiate(Fmu *f) {
    f->c = f->api.instantiate("host", fmi2CoSimulation, f->guid, f->resources, &callbacks,
                              fmi2False, fmi2False);
    if (f->c == NULL) {
        fprintf(stderr, "%s: fmi2Instantiate returned NULL\n", f->id);
        failures++;
    }
    return f->c != NULL;
}

static void initialise_and_step(Fmu *f, int n) {
    check(f, "fmi2SetupExperiment",
          f->api.setup_experiment(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    check(f, "fmi2EnterInitializationMode", f->api.enter_initialization_mode(f->c));
    check(f, "fmi2ExitInitializationMode", f->api.exit_initialization_mode(f->c));
    for (int k = 0; k < n; k++)
        check(f, "fmi2DoStep", f->api.do_step(f->c, k * H, H, fmi2True));
}

static void finish(Fmu *f) {
    check(f, "fmi2Terminate", f->api.terminate(f->c));
    f->api.free_instance(f->c);
    f->c = NULL;
}

/* The static owner: terminates and frees every live instance during exit(). */
static void free_at_exit(void) {
    for (int i = 0; i < n_fmus; i++) {
        if (fmus[i].c != NULL) finish(&fmus[i]);
    }
    fprintf(stderr, "host: freed at exit, %d failures\n", failures);
}

static int load(Fmu *f, const char *dir) {
    char path[4096];
    char *absolute = realpath(dir, NULL);
    if (absolute == NULL) {
        fprintf(stderr, "no folder %s\n", dir);
        return 0;
    }
    fmi2_binary_path(path, sizeof path, absolute, f->id);
    snprintf(f->resources, sizeof f->resources, "file://%s/resources", absolute);
    free(absolute);
    Fmi2Library library = fmi2_library_open(path);
    if (library == NULL) {
        char reason[512];
        fmi2_library_error(reason, sizeof reason);
        fprintf(stderr, "dlopen %s: %s\n", path, reason);
        return 0;
    }
    const char *missing = fmi2_api_load(library, &f->api);
    if (missing != NULL) {
        fprintf(stderr, "%s: no %s\n", f->id, missing);
        return 0;
    }
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 6 || (argc - 3) % 3 != 0 || (argc - 3) / 3 > MAX_FMUS) {
        fprintf(stderr, "usage: fmi_host MODE N DIR ID GUID [DIR ID GUID ...]\n");
        return 2;
    }
    const char *mode = argv[1];
    int n = atoi(argv[2]);
    if (strcmp(mode, "static") == 0) atexit(free_at_exit); /* before any FMU is loaded */
    n_fmus = (argc - 3) / 3;
    for (int i = 0; i < n_fmus; i++) {
        fmus[i].id = argv[4 + 3 * i];
        fmus[i].guid = argv[5 + 3 * i];
        if (!load(&fmus[i], argv[3 + 3 * i])) return 3;
    }
    if (strcmp(mode, "instfree") == 0) {
        for (int i = 0; i < n_fmus; i++) {
            if (instantiate(&fmus[i])) fmus[i].api.free_instance(fmus[i].c);
            fmus[i].c = NULL;
        }
    } else if (strcmp(mode, "full") == 0 || strcmp(mode, "static") == 0) {
        for (int i = 0; i < n_fmus; i++) {
            if (instantiate(&fmus[i])) initialise_and_step(&fmus[i], n);
        }
        if (strcmp(mode, "full") == 0) {
            for (int i = 0; i < n_fmus; i++) {
                if (fmus[i].c != NULL) finish(&fmus[i]);
            }
        }
    } else if (strcmp(mode, "cycles") == 0) {
        int report = n / 10 > 0 ? n / 10 : 1;
        for (int cycle = 1; cycle <= n; cycle++) {
            for (int i = 0; i < n_fmus; i++) {
                if (!instantiate(&fmus[i])) return 4;
                initialise_and_step(&fmus[i], 3);
                finish(&fmus[i]);
            }
            if (cycle == report || cycle == n) printf("rss %d %ld\n", cycle, rss_kb());
        }
    } else {
        fprintf(stderr, "unknown mode %s\n", mode);
        return 2;
    }
    fprintf(stderr, "host: %s done, %d failures\n", mode, failures);
    return failures ? 1 : 0;
}
