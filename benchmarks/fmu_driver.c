/*
 * fmu_driver.c -- steps an FMI 2.0 co-simulation FMU binary from C, with no
 * Python in the loop, and prints the wall time per simulated revolution.
 * Used by benchmarks/bench_rotor.py (real-time factor without importer
 * overhead, and under callgrind for the breakdown by function).
 *
 *   fmu_driver BINARY.so UNZIPDIR GUID REVS STEPS_PER_REV [name=value ...]
 *
 * Parameters as vr=value (Real), vr:i=value (Integer) or vr:b=0|1 (Boolean), set in
 * initialization mode;
 * read=N reads hub.force[3] after every N-th doStep only (default 1; 0: never), to time the
 * outputs on demand; reads=VR,VR,... reads those Real value references instead (one
 * fmi2GetReal call, at most 64); sets=VR,VR,... sets those Real inputs after every doStep
 * (before the read; 0.01 sin of the step count: a master that feeds a controller back).
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    (void)category;
    if (status < fmi2Warning) return;
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s] ", name);
    vfprintf(stderr, message, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

#define LOAD(T, f)                                                                             \
    T f = (T)dlsym(lib, #f);                                                                   \
    if (!f) {                                                                                  \
        fprintf(stderr, "missing %s\n", #f);                                                   \
        return 2;                                                                              \
    }

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: %s BINARY UNZIPDIR GUID REVS STEPS_PER_REV [name=value ...]\n",
                argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
    LOAD(fmi2InstantiateTYPE *, fmi2Instantiate)
    LOAD(fmi2SetupExperimentTYPE *, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE *, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE *, fmi2ExitInitializationMode)
    LOAD(fmi2SetRealTYPE *, fmi2SetReal)
    LOAD(fmi2SetIntegerTYPE *, fmi2SetInteger)
    LOAD(fmi2SetBooleanTYPE *, fmi2SetBoolean)
    LOAD(fmi2DoStepTYPE *, fmi2DoStep)
    LOAD(fmi2GetRealTYPE *, fmi2GetReal)
    LOAD(fmi2FreeInstanceTYPE *, fmi2FreeInstance)

    char uri[4200];
    snprintf(uri, sizeof uri, "file://%s/resources/", argv[2]);
    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, NULL};
    fmi2Component c = fmi2Instantiate("bench", fmi2CoSimulation, argv[3], uri, &cb, fmi2False,
                                      fmi2False);
    if (!c) return 3;
    const int revs = atoi(argv[4]), spr = atoi(argv[5]);
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning) return 3;
    if (fmi2EnterInitializationMode(c) > fmi2Warning) return 3;
    double omega = 392.0 * 2.0 * 3.14159265358979323846 / 60.0;
    long readEvery = 1;
    fmi2ValueReference outs[64] = {303}; /* hub.force[3] */
    size_t nOut = 1;
    fmi2ValueReference ins[64];
    size_t nIn = 0;
    for (int i = 6; i < argc; i++) {
        /* vr=value (Real) or vr:i=value (Integer) or read=N or reads=VR,VR,... */
        unsigned vr;
        double v;
        int iv;
        if (strncmp(argv[i], "reads=", 6) == 0 || strncmp(argv[i], "sets=", 5) == 0) {
            const int isRead = argv[i][0] == 'r';
            fmi2ValueReference *list = isRead ? outs : ins;
            size_t *n = isRead ? &nOut : &nIn;
            *n = 0;
            for (char *s = strchr(argv[i], '=') + 1; *s && *n < 64;) {
                char *end;
                list[(*n)++] = (fmi2ValueReference)strtoul(s, &end, 10);
                if (end == s) {
                    fprintf(stderr, "bad argument %s\n", argv[i]);
                    return 2;
                }
                s = *end == ',' ? end + 1 : end;
            }
        } else if (sscanf(argv[i], "read=%d", &iv) == 1 && iv >= 0) {
            readEvery = iv;
        } else if (sscanf(argv[i], "%u:b=%d", &vr, &iv) == 2) {
            fmi2Boolean x = iv ? fmi2True : fmi2False;
            if (fmi2SetBoolean(c, &vr, 1, &x) > fmi2Warning) return 4;
        } else if (sscanf(argv[i], "%u:i=%d", &vr, &iv) == 2) {
            fmi2Integer x = iv;
            if (fmi2SetInteger(c, &vr, 1, &x) > fmi2Warning) return 4;
        } else if (sscanf(argv[i], "%u=%lf", &vr, &v) == 2) {
            if (fmi2SetReal(c, &vr, 1, &v) > fmi2Warning) return 4;
            if (vr == 3) omega = v; /* rotor.omega */
        } else {
            fprintf(stderr, "bad argument %s\n", argv[i]);
            return 2;
        }
    }
    if (fmi2ExitInitializationMode(c) > fmi2Warning) return 3;
    const double rev = 2.0 * 3.14159265358979323846 / omega, h = rev / spr;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    double t = 0.0, sink = 0.0;
    for (long k = 0; k < (long)revs * spr; k++) {
        if (fmi2DoStep(c, t, h, fmi2True) > fmi2Warning) return 5;
        t += h;
        if (nIn > 0) {
            double u[64];
            for (size_t j = 0; j < nIn; j++) u[j] = 0.01 * sin(0.1 * (double)k + (double)j);
            if (fmi2SetReal(c, ins, nIn, u) > fmi2Warning) return 5;
        }
        if (readEvery > 0 && (k + 1) % readEvery == 0) {
            double y[64];
            if (fmi2GetReal(c, outs, nOut, y) > fmi2Warning) return 5;
            sink += y[0];
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double wall = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    const long nRead = readEvery > 0 ? (long)revs * spr / readEvery : 0;
    printf("%.9f %.9f %.6g\n", wall / revs, rev, nRead > 0 ? sink / (double)nRead : 0.0);
    fmi2FreeInstance(c);
    dlclose(lib);
    return 0;
}
