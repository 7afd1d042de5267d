/* Calls a TetherSat FMU in orders the FMI 2.0 standard forbids, from plain C (no Python, no FMI
 * library), and prints one line "label status" per call: what a C tool sees.
 *
 *   misuse FMU_DIR GUID VR_M VR_L_U VR_X VR_PITCH
 *
 * Log messages go to stderr as "[LOG status] message". Exit code 0 when the sequence ran to
 * its end (whatever the statuses), 3 when the final good run failed.
 */
#include <math.h>

#include "host_common.h"

#define SHOW(label, call) printf("%s %d\n", label, (int)(call))

int main(int argc, char **argv) {
    if (argc != 7) { fprintf(stderr, "usage: misuse FMU_DIR GUID VR_M VR_L_U VR_X VR_PITCH\n"); return 2; }
    const char *dir = argv[1], *guid = argv[2];
    fmi2ValueReference m = (fmi2ValueReference)atoi(argv[3]), lu = (fmi2ValueReference)atoi(argv[4]),
                       x = (fmi2ValueReference)atoi(argv[5]), pitch = (fmi2ValueReference)atoi(argv[6]),
                       bad = 99999;
    char path[PATH_MAX], resources[PATH_MAX + 16];
    snprintf(path, sizeof path, "%s/binaries/linux64/TetherSat.so", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 3; }
    LOAD(Instantiate) LOAD(SetupExperiment) LOAD(EnterInitializationMode)
    LOAD(ExitInitializationMode) LOAD(SetReal) LOAD(GetReal) LOAD(DoStep) LOAD(Terminate)
    LOAD(FreeInstance) LOAD(Reset) LOAD(DeSerializeFMUstate) LOAD(SetFMUstate)
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    double v, one = 1.0, minus = -1.0, far = 200e3, ok_l = 60e3;
    fmi2FMUstate st = NULL;

    fmi2Component c = Instantiate("c", fmi2CoSimulation, "{not-this-one}", resources, &cb, fmi2False, fmi2True);
    printf("instantiate with a wrong GUID %s\n", c ? "instance" : "NULL");
    c = Instantiate("c", fmi2ModelExchange, guid, resources, &cb, fmi2False, fmi2True);
    printf("instantiate as model exchange %s\n", c ? "instance" : "NULL");
    c = Instantiate("c", fmi2CoSimulation, guid, resources, &cb, fmi2False, fmi2True);
    if (!c) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return 3; }
    SHOW("doStep before initialization", DoStep(c, 0.0, 10.0, fmi2True));
    SHOW("getReal before initialization", GetReal(c, &x, 1, &v));
    SHOW("setup", SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    SHOW("enter", EnterInitializationMode(c));
    SHOW("enter again", EnterInitializationMode(c));
    SHOW("setReal invalid value reference", SetReal(c, &bad, 1, &one));
    SHOW("setReal an output", SetReal(c, &pitch, 1, &one));
    SHOW("setReal m = -1", SetReal(c, &m, 1, &minus));
    SHOW("setReal l_u = 200 km", SetReal(c, &lu, 1, &far));
    SHOW("exit with l_u = 200 km", ExitInitializationMode(c));
    SHOW("setReal l_u = 60 km", SetReal(c, &lu, 1, &ok_l));
    SHOW("exit", ExitInitializationMode(c));
    SHOW("setReal a fixed parameter after initialization", SetReal(c, &lu, 1, &far));
    SHOW("doStep at the wrong time", DoStep(c, 5.0, 10.0, fmi2True));
    SHOW("doStep h = -1", DoStep(c, 0.0, -1.0, fmi2True));
    SHOW("doStep h = inf", DoStep(c, 0.0, INFINITY, fmi2True));
    SHOW("doStep h = 1e300", DoStep(c, 0.0, 1e300, fmi2True));
    SHOW("deserialize garbage", DeSerializeFMUstate(c, (const fmi2Byte *)"garbage garbage garbage "
         "garbage garbage garbage garbage garbage garbage garbage garbage garbage garbage", 120, &st));
    SHOW("setFMUstate with a foreign pointer", SetFMUstate(c, (fmi2FMUstate)&v));
    SHOW("doStep", DoStep(c, 0.0, 10.0, fmi2True));
    SHOW("terminate", Terminate(c));
    SHOW("doStep after terminate", DoStep(c, 10.0, 10.0, fmi2True));
    SHOW("reset", Reset(c));
    SHOW("setup after reset", SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    SHOW("enter after reset", EnterInitializationMode(c));
    SHOW("exit after reset", ExitInitializationMode(c));
    int failed = 0;
    for (int k = 0; k < 10; k++) failed |= DoStep(c, k * 10.0, 10.0, fmi2True) != fmi2OK;
    failed |= GetReal(c, &x, 1, &v) != fmi2OK;
    printf("ten good steps %d\nx after them %.17g\n", failed, v);
    SHOW("terminate at the end", Terminate(c));
    FreeInstance(c);
    FreeInstance(c);                 /* twice: the host's bug, which must not corrupt memory */
    SHOW("getReal on the freed instance", GetReal(c, &x, 1, &v));
    printf("end 0\n");
    return failed ? 3 : 0;
}
