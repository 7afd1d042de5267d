/* Time from fmi2Instantiate to the end of the first fmi2DoStep of one FMU, in a fresh process
 * (cold: the interpreter started, the modules imported) and again for a second instance in the
 * same process (warm). Compiled and run by bench_self_contained.py.
 *
 *   start_host FMU_DIR MODEL_IDENTIFIER GUID STEP
 *
 * Prints "cold_s warm_s". Exit codes: 0 ok, 2 usage, 3 an FMI call failed.
 */
#include <time.h>

#include "../tests/c_host/host_common.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 5) { fprintf(stderr, "usage: start_host FMU_DIR ID GUID STEP\n"); return 2; }
    const char *dir = argv[1], *id = argv[2], *guid = argv[3];
    double step = atof(argv[4]), took[2];
    char path[PATH_MAX + 64], resources[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 3; }
    LOAD(Instantiate) LOAD(SetupExperiment) LOAD(EnterInitializationMode)
    LOAD(ExitInitializationMode) LOAD(DoStep) LOAD(Terminate) LOAD(FreeInstance)
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    for (int k = 0; k < 2; k++) {
        double t0 = now();
        fmi2Component c = Instantiate("start", fmi2CoSimulation, guid, resources, &cb, fmi2False,
                                      fmi2False);
        if (!c || SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 100 * step) > fmi2Warning
            || EnterInitializationMode(c) > fmi2Warning || ExitInitializationMode(c) > fmi2Warning
            || DoStep(c, 0.0, step, fmi2True) > fmi2Warning) {
            fprintf(stderr, "the FMU failed to start\n");
            return 3;
        }
        took[k] = now() - t0;
        Terminate(c);
        FreeInstance(c);
    }
    printf("%.6f %.6f\n", took[0], took[1]);
    return 0;
}
