/* A co-simulation master in plain C (no Python, no FMI library): several FMUs in one process,
 * coupled as tethersat's master couples them (Gauss-Seidel), from a plan written by the test.
 *
 *   cosim PLAN
 *
 * PLAN, one item a line, in this order:
 *   fmu NAME DIR MODEL_IDENTIFIER GUID   an instance of the FMU unzipped in DIR (file order)
 *   real|integer|boolean NAME VR VALUE   a parameter, set in initialization mode
 *   stage                                starts a stage of the initial exchange
 *   link SRC VR DST VR                   a connection (of the last stage)
 *   order NAME                           the stepping order, one a line
 *   record NAME VR                       a Real to print after each step
 *   run START STOP STEP
 *
 * Initialization as the master's: every instance instantiated (logging on), set up and put in
 * initialization mode with its parameters, in file order; the stages exchanged; every
 * instance out of initialization mode; the stages exchanged again. Then for k = 0, 1, ...:
 * t = START + k STEP; in stepping order, each instance gets its inputs from the outputs as they
 * are, then steps. One CSV line per communication point: time and the recorded Reals (%.17g).
 * Log messages go to stderr as "[LOG status] message". Exit codes: 0 ok, 2 a bad plan, 3 an
 * FMI call failed.
 */
#include <math.h>

#include "host_common.h"

enum { MAXF = 16, MAXP = 256, MAXL = 64 };

typedef struct {
    char name[64], dir[PATH_MAX], id[64], guid[64];
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *Instantiate;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2GetRealTYPE *GetReal;
    fmi2DoStepTYPE *DoStep;
    fmi2TerminateTYPE *Terminate;
    fmi2FreeInstanceTYPE *FreeInstance;
} Fmu;

typedef struct { int fmu; char type; fmi2ValueReference vr; double value; } Param;
typedef struct { int src, dst, stage; fmi2ValueReference svr, dvr; } Link;

static Fmu fmus[MAXF];
static Param params[MAXP];
static Link links[MAXL];
static int nf, np, nl, nstages, order[MAXF], norder, rec_fmu[MAXL];
static fmi2ValueReference rec_vr[MAXL];
static int nrec;

static int by_name(const char *name) {
    for (int k = 0; k < nf; k++)
        if (!strcmp(fmus[k].name, name)) return k;
    fprintf(stderr, "the plan names no FMU %s\n", name);
    exit(2);
}

#define CHECK(call, what, f) do { fmi2Status s_ = (call); if (s_ > fmi2Warning) { \
    fprintf(stderr, "%s of %s failed with status %d\n", what, (f)->name, (int)s_); return 3; } } while (0)

static int link_one(const Link *l) {
    fmi2Real v;
    CHECK(fmus[l->src].GetReal(fmus[l->src].c, &l->svr, 1, &v), "fmi2GetReal", &fmus[l->src]);
    CHECK(fmus[l->dst].SetReal(fmus[l->dst].c, &l->dvr, 1, &v), "fmi2SetReal", &fmus[l->dst]);
    return 0;
}

static int exchange_stages(void) {
    for (int s = 0; s < nstages; s++)
        for (int k = 0; k < nl; k++)
            if (links[k].stage == s && link_one(&links[k])) return 3;
    return 0;
}

#define SYM(f, fn) if (!(*(void **)&(f)->fn = dlsym((f)->lib, "fmi2" #fn))) { \
    fprintf(stderr, "%s has no fmi2" #fn "\n", (f)->name); return 3; }

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: cosim PLAN\n"); return 2; }
    FILE *in = fopen(argv[1], "r");
    if (!in) { fprintf(stderr, "cannot read %s\n", argv[1]); return 2; }
    char line[8192], a[64], b[64], kind[16];
    double start = 0, stop = 0, step = 0;
    unsigned u, w;
    while (fgets(line, sizeof line, in)) {
        Fmu *f = &fmus[nf];
        double v;
        if (sscanf(line, "fmu %63s %4095s %63s %63s", f->name, f->dir, f->id, f->guid) == 4) {
            if (++nf == MAXF) return 2;
        } else if (sscanf(line, "%15s %63s %u %lf", kind, a, &u, &v) == 4
                   && (!strcmp(kind, "real") || !strcmp(kind, "integer")
                       || !strcmp(kind, "boolean"))) {
            params[np++] = (Param){by_name(a), kind[0], u, v};
            if (np == MAXP) return 2;
        } else if (!strncmp(line, "stage", 5)) {
            nstages++;
        } else if (sscanf(line, "link %63s %u %63s %u", a, &u, b, &w) == 4) {
            links[nl++] = (Link){by_name(a), by_name(b), nstages - 1, u, w};
            if (nl == MAXL || nstages == 0) return 2;
        } else if (sscanf(line, "order %63s", a) == 1) {
            order[norder++] = by_name(a);
        } else if (sscanf(line, "record %63s %u", a, &u) == 2) {
            rec_fmu[nrec] = by_name(a);
            rec_vr[nrec++] = u;
            if (nrec == MAXL) return 2;
        } else if (sscanf(line, "run %lf %lf %lf", &start, &stop, &step) != 3) {
            fprintf(stderr, "not a plan line: %s", line);
            return 2;
        }
    }
    fclose(in);
    if (!nf || norder != nf || !(step > 0) || !(stop > start)) return 2;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    for (int k = 0; k < nf; k++) {
        Fmu *f = &fmus[k];
        char path[PATH_MAX + 128], resources[PATH_MAX + 32];
        snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", f->dir, f->id);
        if (!(f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL))) {
            fprintf(stderr, "dlopen failed: %s\n", dlerror());
            return 3;
        }
        SYM(f, Instantiate) SYM(f, SetupExperiment) SYM(f, EnterInitializationMode)
        SYM(f, ExitInitializationMode) SYM(f, SetReal) SYM(f, SetInteger) SYM(f, SetBoolean)
        SYM(f, GetReal) SYM(f, DoStep) SYM(f, Terminate) SYM(f, FreeInstance)
        snprintf(resources, sizeof resources, "file://%s/resources", f->dir);
        f->c = f->Instantiate(f->name, fmi2CoSimulation, f->guid, resources, &cb, fmi2False,
                              fmi2True);
        if (!f->c) { fprintf(stderr, "fmi2Instantiate of %s returned NULL\n", f->name); return 3; }
        CHECK(f->SetupExperiment(f->c, fmi2False, 0.0, start, fmi2True, stop),
              "fmi2SetupExperiment", f);
        CHECK(f->EnterInitializationMode(f->c), "fmi2EnterInitializationMode", f);
        for (int j = 0; j < np; j++) {
            const Param *p = &params[j];
            if (p->fmu != k) continue;
            if (p->type == 'r') CHECK(f->SetReal(f->c, &p->vr, 1, &p->value), "fmi2SetReal", f);
            else if (p->type == 'i') {
                fmi2Integer n = (fmi2Integer)p->value;
                CHECK(f->SetInteger(f->c, &p->vr, 1, &n), "fmi2SetInteger", f);
            } else {
                fmi2Boolean q = p->value != 0.0;
                CHECK(f->SetBoolean(f->c, &p->vr, 1, &q), "fmi2SetBoolean", f);
            }
        }
    }
    if (exchange_stages()) return 3;
    for (int k = 0; k < nf; k++)
        CHECK(fmus[k].ExitInitializationMode(fmus[k].c), "fmi2ExitInitializationMode", &fmus[k]);
    if (exchange_stages()) return 3;
    long n = (long)ceil((stop - start) / step - 1e-9);
    for (long k = 0; k < n; k++) {
        double t = start + k * step, h = fmin(step, stop - t);   /* from the step counter */
        for (int o = 0; o < norder; o++) {
            Fmu *f = &fmus[order[o]];
            for (int j = 0; j < nl; j++)
                if (links[j].dst == order[o] && link_one(&links[j])) return 3;
            CHECK(f->DoStep(f->c, t, h, fmi2True), "fmi2DoStep", f);
        }
        printf("%.17g", t + h);
        for (int j = 0; j < nrec; j++) {
            fmi2Real v;
            CHECK(fmus[rec_fmu[j]].GetReal(fmus[rec_fmu[j]].c, &rec_vr[j], 1, &v), "fmi2GetReal",
                  &fmus[rec_fmu[j]]);
            printf(",%.17g", v);
        }
        printf("\n");
    }
    for (int k = 0; k < nf; k++) {
        CHECK(fmus[k].Terminate(fmus[k].c), "fmi2Terminate", &fmus[k]);
        fmus[k].FreeInstance(fmus[k].c);
    }
    return 0;
}
