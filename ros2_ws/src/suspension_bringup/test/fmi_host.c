/* A plain C host of an FMI 2.0 co-simulation FMU (test_fmi.py): no Python of its own, no fmpy.
 * usage: fmi_host BINARY RESOURCES_URI GUID STEPS STEP_SIZE VR...
 * Instantiates the FMU, steps it STEPS times with inputs at their start values, prints the Real variables VR...
 * one per line (17 significant digits), terminates and frees it; exit 0 when every call returned fmi2OK (see the
 * end of main for why it leaves with _exit). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s] ", category);
    vfprintf(stderr, message, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

#define LOAD(f) f##TYPE *f = (f##TYPE *)dlsym(lib, #f); if (!f) { fprintf(stderr, "no %s\n", #f); return 3; }
#define CHECK(call) if ((call) != fmi2OK) { fprintf(stderr, "%s failed\n", #call); return 5; }

int main(int argc, char **argv) {
    if (argc < 7) { fprintf(stderr, "usage: fmi_host BINARY RESOURCES_URI GUID STEPS STEP_SIZE VR...\n"); return 1; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2GetReal) LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};   /* lives as long as the process */
    fmi2Component c = fmi2Instantiate("c_host", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 4; }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))
    CHECK(fmi2EnterInitializationMode(c))
    CHECK(fmi2ExitInitializationMode(c))
    int steps = atoi(argv[4]);
    double h = atof(argv[5]);
    for (int k = 0; k < steps; k++) CHECK(fmi2DoStep(c, k * h, h, fmi2True))
    for (int i = 6; i < argc; i++) {
        fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[i]);
        fmi2Real y;
        CHECK(fmi2GetReal(c, &vr, 1, &y))
        printf("%.17g\n", y);
    }
    CHECK(fmi2Terminate(c))
    fmi2FreeInstance(c);
    /* Leave without the process's exit handlers: pythonfmu 0.7.0's binary can abort the process during them, after
     * a clean fmi2FreeInstance ("free(): corrupted unsorted chunks": in some runs, depending on the process's
     * memory layout, never under gdb or valgrind). Every FMI call above returned fmi2OK. */
    fflush(stdout);
    _exit(0);
}
