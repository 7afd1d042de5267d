/* fmi2.c: the FMI 2.0 co-simulation API: each function checks its call against the state
 * machine and the variables' rules (instances.c), then forwards it to pythonfmu (pythonfmu.c). */
#include "front.h"
/* The FMI 2.0 functions                                                                     */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static void say0(const fmi2CallbackFunctions *cb, fmi2String name, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    if (cb) say(cb->logger, cb->componentEnvironment, name, 1, fmi2Error, fmt, ap);
    va_end(ap);
}

/* The path part of a file URI, percent-decoded (decode) or as written (for the hosts that do
 * not encode: "file:///tmp/a#b/resources"), without trailing slashes. */
static void uri_path(const char *p, int decode, char *dir, size_t n) {
    size_t k = 0;
    for (; *p && k + 1 < n && !(decode && (*p == '?' || *p == '#')); p++) {
        unsigned v;
        if (decode && p[0] == '%' && isxdigit((unsigned char)p[1])
            && isxdigit((unsigned char)p[2]) && sscanf(p + 1, "%2x", &v) == 1 && v != 0) {
            dir[k++] = (char)v;
            p += 2;
        } else {
            dir[k++] = *p;
        }
    }
    dir[k] = 0;
    while (k > 1 && dir[k - 1] == '/') dir[--k] = 0;
}

/* The first line of dir/slavemodule.txt in line, or 0 when there is none. */
static int slave_module(const char *dir, char *line, size_t n) {
    char path[4200];
    snprintf(path, sizeof path, "%s/slavemodule.txt", dir);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    if (!fgets(line, (int)n, f)) line[0] = 0;
    fclose(f);
    line[strcspn(line, "\r\n")] = 0;
    return 1;
}

/* The folder an RFC 8089 file URI names (file:///p, file://localhost/p, file:/p) in dir; 0 and
 * the reason when it is not such a URI or not this FMU's resources folder. */
static int resource_dir(const char *uri, char *dir, size_t n, char *why, size_t nwhy) {
    const char *p = uri;
    if (strncmp(p, "file:", 5)) {
        snprintf(why, nwhy, "is not a file: URI");
        return 0;
    }
    p += 5;
    if (!strncmp(p, "//", 2)) {   /* an authority: empty or localhost, this machine */
        p += 2;
        if (!strncmp(p, "localhost/", 10)) p += 9;
        else if (*p != '/') {
            snprintf(why, nwhy, "names a folder on another host");
            return 0;
        }
    }
    if (*p != '/') {
        snprintf(why, nwhy, "has no absolute path");
        return 0;
    }
    char line[256] = "";
    for (int decode = 1; decode >= 0; decode--) {
        uri_path(p, decode, dir, n);
        if (!slave_module(dir, line, sizeof line)) continue;
        if (!strcmp(line, TS_SLAVE_MODULE)) return 1;
        snprintf(why, nwhy, "holds the resources of the FMU %.200s, not of %s", line,
                 TS_MODEL_IDENTIFIER);
        return 0;
    }
    uri_path(p, 1, dir, n);
    snprintf(why, nwhy, "is not an FMU's resources folder (no %.2000s/slavemodule.txt)", dir);
    return 0;
}

/* The resource URI as pythonfmu 0.7.0 reads it: it strips "file://" and turns "%20" into a
 * space, and nothing else (docs/fmi-notes.md). A folder whose path holds "%20" itself goes as
 * /proc/self/fd/N, a descriptor of the folder held open by the instance. */
static int uri_for_pythonfmu(const char *dir, char *uri, size_t n, int *fd) {
    *fd = -1;
    if (strstr(dir, "%20")) {
        if ((*fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC)) < 0) return 0;
        snprintf(uri, n, "file:///proc/self/fd/%d", *fd);
    } else {
        snprintf(uri, n, "file://%s", dir);
    }
    return 1;
}

/* The modules the FMU needs, imported in the interpreter it runs in, the GIL held: 1, or 0
 * with what is missing and the command that installs it in msg. */
static int requirements_met(const char *dir, char *msg, size_t n) {
    for (const char *const *m = TS_REQUIRES; *m; m++) {
        PyObject *mod = py.PyImport_ImportModule(*m);
        if (mod) {
            Py_XDECREF(mod);
            continue;
        }
        char t[600] = "import failed";
        exception_text(t, sizeof t);
        snprintf(msg, n, "fmi2Instantiate: %s needs the Python module %s, which the Python it "
                 "runs in (%.1000s, version %s) cannot import: %.500s. Install the FMU's "
                 "requirements into that Python with: %.1000s -m pip install -r "
                 "'%.1000s/requirements.txt' (or set "
                 "TETHERSAT_PYTHON to a Python that has them; see the FMU's documentation, "
                 "\"Receiving these FMUs\")", TS_MODEL_IDENTIFIER, *m, python.exe,
                 python.version, t, python.exe, dir);
        return 0;
    }
    return 1;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char why[4200], dir[4096], uri[4200], msg[9000];
    int fd = -1;
    if (!cb || !cb->logger) return NULL;   /* FMI 2.0 requires a logger; nowhere to tell */
    if (!name || !*name) {
        say0(cb, name, "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (type != fmi2CoSimulation) {
        say0(cb, name, "fmi2Instantiate: %s supports co-simulation only (fmuType = %d)",
             TS_MODEL_IDENTIFIER, (int)type);
        return NULL;
    }
    if (!guid || strcmp(guid, TS_GUID)) {
        say0(cb, name, "fmi2Instantiate: GUID %s is not this FMU's %s: the model description "
             "and the binary come from different builds", guid ? guid : "(NULL)", TS_GUID);
        return NULL;
    }
    if (!resources || !resource_dir(resources, dir, sizeof dir, why, sizeof why)) {
        say0(cb, name, "fmi2Instantiate: fmuResourceLocation %s %s", resources ? resources
             : "(NULL)", resources ? why : "is not given: it must be this FMU's resources "
             "folder");
        return NULL;
    }
    if (!load_inner(dir, why, sizeof why)) {
        say0(cb, name, "fmi2Instantiate: %s", why);
        return NULL;
    }
    PyGILState_STATE g = PyGILState_Ensure();
    add_own_packages(dir);
    int met = requirements_met(dir, msg, sizeof msg);
    PyGILState_Release(g);
    if (!met) {
        say0(cb, name, "%s", msg);
        return NULL;
    }
    if (!uri_for_pythonfmu(dir, uri, sizeof uri, &fd)) {
        say0(cb, name, "fmi2Instantiate: cannot open the resources folder %s", dir);
        return NULL;
    }
    Instance *in = calloc(1, sizeof *in);
    if (!in || !(in->name = strdup(name))) {
        free(in);
        if (fd >= 0) close(fd);
        say0(cb, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    in->logger = cb->logger;
    in->env = cb->componentEnvironment;
    in->logging = loggingOn != fmi2False;
    in->mode = S_INSTANTIATED;
    in->resources_fd = fd;
    g = PyGILState_Ensure();
    clear_report();
    in->inner = inner.Instantiate(name, type, guid, uri, cb, visible, loggingOn);
    if (!in->inner && !loggingOn) {   /* pythonfmu tells why only with logging on: ask again */
        clear_report();
        in->inner = inner.Instantiate(name, type, guid, uri, cb, visible, fmi2True);
        if (in->inner) inner.SetDebugLogging(in->inner, fmi2False, 0, NULL);
    }
    fmi2Status st = take_report(in, "fmi2Instantiate", fmi2OK);
    if (!in->inner || st > fmi2Warning) drop_fast(in);
    PyGILState_Release(g);
    if (!in->inner || st > fmi2Warning) {
        if (!in->inner)
            say0(cb, name, "fmi2Instantiate: pythonfmu could not create the %s instance in %s "
                 "(Python %s); its reason is logged above", TS_MODEL_IDENTIFIER, python.exe,
                 python.version);
        if (fd >= 0) close(fd);
        free(in->name);
        free(in);
        return NULL;
    }
    pthread_mutex_lock(&lock);
    in->next = instances;
    instances = in;
    pthread_mutex_unlock(&lock);
    which_python(why, sizeof why);
    fail(in, fmi2OK, "fmi2Instantiate: %s runs in %s", TS_MODEL_IDENTIFIER, why);
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = find_instance(c);
    if (!in) return;                  /* freed twice, or not ours: the host's bug, no harm */
    pthread_mutex_lock(&lock);
    UNLINK(instances, Instance, in);
    pthread_mutex_unlock(&lock);
    if (!in->broken) {
        PyGILState_STATE g = PyGILState_Ensure();
        drop_fast(in);
        inner.FreeInstance(in->inner);
        clear_report();
        PyGILState_Release(g);
    }   /* a broken one is leaked: pythonfmu has freed its objects already */
    if (in->resources_fd >= 0) close(in->resources_fd);
    free(in->name);
    free(in);
    pthread_mutex_lock(&lock);
    int last = instances == NULL;
    pthread_mutex_unlock(&lock);
    if (last) release_py_state();   /* the last instance: see release_py_state */
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2SetDebugLogging", M_ANY, &st);
    if (!in) return st;
    if (n > 0 && !cats) return fail(in, fmi2Error, "fmi2SetDebugLogging: categories is NULL");
    in->logging = on != fmi2False;
    return FORWARD(in, "fmi2SetDebugLogging", inner.SetDebugLogging(in->inner, on, n, cats));
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
    char a[40], b[40];
    fmi2Status st;
    Instance *in = enter(c, "fmi2SetupExperiment", MASK(S_INSTANTIATED), &st);
    if (!in) return st;
    if (!isfinite(start))
        return fail(in, fmi2Error, "fmi2SetupExperiment: startTime must be finite, got %s",
                    real_text(start, a));
    if (stopDefined && !(isfinite(stop) && stop >= start))
        return fail(in, fmi2Error, "fmi2SetupExperiment: stopTime must be finite and >= "
                    "startTime = %s s, got %s", real_text(start, a), real_text(stop, b));
    /* pythonfmu passes the slave the start time alone: the stop time goes beside the call
     * (the TetherSat model compiles its kernel only for a run long enough to repay it) */
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *d = PyThreadState_GetDict();
    PyObject *e = pair(start, stopDefined ? &stop : NULL);
    if (d && e) py.PyDict_SetItemString(d, "tethersat.fmu.experiment", e);
    Py_XDECREF(e);
    PyErr_Clear();
    st = FORWARD(in, "fmi2SetupExperiment",
                 inner.SetupExperiment(in->inner, tolDefined, tol, start, stopDefined, stop));
    if (d && py.PyDict_GetItemString(d, "tethersat.fmu.experiment"))
        py.PyDict_DelItemString(d, "tethersat.fmu.experiment");
    PyErr_Clear();
    PyGILState_Release(g);
    if (st <= fmi2Warning) in->start = in->time = start;
    return st;
}

/* A call without arguments that moves the state machine on, on success: refused parameters
 * at fmi2ExitInitializationMode leave the instance in initialization mode. */
static fmi2Status transition(fmi2Component c, const char *fn, unsigned allowed,
                             fmi2Status (*call)(fmi2Component), Mode next) {
    fmi2Status st;
    Instance *in = enter(c, fn, allowed, &st);
    if (!in) return st;
    st = FORWARD(in, fn, call(in->inner));
    if (next == S_INSTANTIATED) {   /* fmi2Reset: the start values again, the run not ended */
        forget(in);
        in->ended = 0;
    }
    if (st <= fmi2Warning) {
        in->mode = next;
        if (next == S_STEP) in->time = in->start;
        if (next == S_INSTANTIATED) in->start = in->time = 0.0;
    }
    return st;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return transition(c, "fmi2EnterInitializationMode", MASK(S_INSTANTIATED),
                      inner.EnterInitializationMode, S_INIT);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return transition(c, "fmi2ExitInitializationMode", MASK(S_INIT), inner.ExitInitializationMode,
                      S_STEP);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    return transition(c, "fmi2Terminate", MASK(S_STEP), inner.Terminate, S_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {
    return transition(c, "fmi2Reset", M_ANY, inner.Reset, S_INSTANTIATED);
}

#define M_GET (MASK(S_INIT) | MASK(S_STEP) | MASK(S_TERMINATED))
#define M_SET (MASK(S_INSTANTIATED) | MASK(S_INIT) | MASK(S_STEP))

#define GETTER(Type, T, ctype, fast) \
fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, ctype value[]) { \
    fmi2Status st; \
    Instance *in = enter(c, "fmi2Get" #Type, M_GET, &st); \
    if (!in) return st; \
    if (!check_refs(in, "fmi2Get" #Type, vr, nvr, value, T, &st)) return st; \
    if (nvr == 0 || fast) return fmi2OK; \
    return FORWARD(in, "fmi2Get" #Type, inner.Get##Type(in->inner, vr, nvr, value)); \
}
GETTER(Real, T_REAL, fmi2Real, from_mirror(in, vr, nvr, value))
GETTER(Integer, T_INTEGER, fmi2Integer, 0)
GETTER(Boolean, T_BOOLEAN, fmi2Boolean, 0)
GETTER(String, T_STRING, fmi2String, 0)

/* Every value of a fmi2Set* call checked before any is forwarded: all or nothing. skip[k] is
 * set for a value that changes nothing (an unchanged fixed parameter). */
static int check_sets(Instance *in, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                      const void *values, int type, fmi2Status *st, unsigned char *skip) {
    static const size_t SIZE[] = {sizeof(fmi2Real), sizeof(fmi2Integer), sizeof(fmi2Boolean),
                                  sizeof(fmi2String)};
    if (!check_refs(in, fn, vr, nvr, values, type, st)) return 0;
    for (size_t k = 0; k < nvr; k++) {
        const TsVar *v = var_of(vr[k]);
        const void *x = (const char *)values + k * SIZE[type];
        if (type == T_REAL && !check_range(in, fn, v, *(const fmi2Real *)x, st)) return 0;
        if (type == T_INTEGER) {
            fmi2Integer i = *(const fmi2Integer *)x;
            if ((v->has_min && i < v->min) || (v->has_max && i > v->max)) {
                *st = fail(in, fmi2Error, "%s: %s must be in [%g, %g], got %d", fn, v->name,
                           v->min, v->max, (int)i);
                return 0;
            }
        }
        if (type == T_BOOLEAN) {
            fmi2Boolean b = *(const fmi2Boolean *)x;
            if (b != fmi2True && b != fmi2False) {
                *st = fail(in, fmi2Error, "%s: %s must be fmi2True (1) or fmi2False (0), got "
                           "%d", fn, v->name, (int)b);
                return 0;
            }
        }
        if (type == T_STRING && !*(const fmi2String *)x) {
            *st = fail(in, fmi2Error, "%s: %s: value is NULL", fn, v->name);
            return 0;
        }
        int how = check_settable(in, fn, v, type, x, st);
        if (!how) return 0;
        if (skip) skip[k] = how == 2;
    }
    return 1;
}

/* Integers, Booleans and Strings are few and set rarely: one forwarded call per value set. */
#define SETTER(Type, T, ctype) \
fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, \
                         const ctype value[]) { \
    fmi2Status st; \
    Instance *in = enter(c, "fmi2Set" #Type, M_SET, &st); \
    if (!in) return st; \
    unsigned char *skip = nvr ? calloc(nvr, 1) : NULL; \
    if (nvr && !skip) return fail(in, fmi2Error, "fmi2Set" #Type ": out of memory"); \
    if (check_sets(in, "fmi2Set" #Type, vr, nvr, value, T, &st, skip)) { \
        for (size_t k = 0; k < nvr && st <= fmi2Warning; k++) { \
            if (skip[k]) continue; \
            fmi2Status s1 = FORWARD(in, "fmi2Set" #Type, \
                                    inner.Set##Type(in->inner, &vr[k], 1, &value[k])); \
            if (s1 > st) st = s1; \
        } \
    } \
    free(skip); \
    return st; \
}
SETTER(Integer, T_INTEGER, fmi2Integer)
SETTER(Boolean, T_BOOLEAN, fmi2Boolean)
SETTER(String, T_STRING, fmi2String)

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2SetReal", M_SET, &st);
    if (!in) return st;
    /* only the values that change go on (setting a variable to its value changes nothing) */
    fmi2ValueReference vr_small[16], *vr_new = vr_small;
    fmi2Real value_small[16], *value_new = value_small;
    unsigned char skip_small[16], *skip = skip_small;
    if (nvr > 16) {
        vr_new = malloc(nvr * sizeof *vr_new);
        value_new = malloc(nvr * sizeof *value_new);
        skip = malloc(nvr);
        if (!vr_new || !value_new || !skip) {
            free(vr_new);
            free(value_new);
            free(skip);
            return fail(in, fmi2Error, "fmi2SetReal: out of memory");
        }
    }
    size_t n = 0;
    if (check_sets(in, "fmi2SetReal", vr, nvr, value, T_REAL, &st, skip)) {
        int twice = 0;   /* a variable set twice in one call: all go on, in order */
        for (size_t k = 0; k < nvr && !twice; k++)
            for (size_t j = 0; j < k; j++) twice |= vr[j] == vr[k];
        for (size_t k = 0; k < nvr; k++) {
            if (!skip[k] && (twice || !repeats(in, vr[k], &value[k]))) {
                vr_new[n] = vr[k];
                value_new[n++] = value[k];
            }
        }
    }
    if (n > 0 && in->set_real) {   /* the slave's set_real, as pythonfmu would call it */
        PyGILState_STATE g = PyGILState_Ensure();
        PyObject *vrs = py.PyTuple_New((Py_ssize_t)n), *xs = py.PyTuple_New((Py_ssize_t)n);
        for (size_t k = 0; vrs && xs && k < n; k++) {
            PyObject *r = py.PyLong_FromUnsignedLong(vr_new[k]);
            PyObject *x = py.PyFloat_FromDouble(value_new[k]);
            if (!r || !x) {
                Py_XDECREF(r);
                Py_XDECREF(x);
                Py_CLEAR(vrs);
                break;
            }
            py.PyTuple_SetItem(vrs, (Py_ssize_t)k, r);
            py.PyTuple_SetItem(xs, (Py_ssize_t)k, x);
        }
        st = call_slave(in, "fmi2SetReal", in->set_real, vrs, xs);
        PyGILState_Release(g);
        remember(in, vr_new, n, value_new, st);
    } else if (n > 0) {
        st = FORWARD(in, "fmi2SetReal", inner.SetReal(in->inner, vr_new, n, value_new));
        remember(in, vr_new, n, value_new, st);
    }
    if (nvr > 16) {
        free(vr_new);
        free(value_new);
        free(skip);
    }
    return st;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    char a[40], b[40];
    fmi2Status st;
    Instance *in = enter(c, "fmi2DoStep", MASK(S_STEP), &st);
    if (!in) return st;
    if (!(isfinite(h) && h > 0.0))
        return fail(in, fmi2Error, "fmi2DoStep: communicationStepSize must be a finite number "
                    "> 0 s, got %s", real_text(h, a));
    /* a host that computes t_k = t0 + k h differs from our t_(k-1) + h by a few ulps */
    double tol = 1e-9 * h + 8.0 * DBL_EPSILON * fabs(in->time);
    if (!(fabs(t - in->time) <= tol))
        return fail(in, fmi2Error, "fmi2DoStep: currentCommunicationPoint must be the FMU's "
                    "time %s s, got %s s", real_text(in->time, a), real_text(t, b));
    if (!isfinite(t + h))
        return fail(in, fmi2Error, "fmi2DoStep: t + h overflows");
    /* at |t| ~ 1e17 s a 10 s step is lost in rounding: the time would never advance */
    if (!(in->time + h > in->time))
        return fail(in, fmi2Error, "fmi2DoStep: communicationStepSize %s s is below the "
                    "resolution of the time %s s: the time would not advance",
                    real_text(h, a), real_text(in->time, b));
    if (in->ended)   /* a host that retries a terminal step: the same answer at once */
        return fail(in, fmi2Discard, "fmi2DoStep: the run has ended (fmi2Terminated is true): %s",
                    in->ended_msg);
    if (in->do_step) {   /* the slave's do_step, as pythonfmu would call it */
        PyGILState_STATE g = PyGILState_Ensure();
        st = call_slave(in, "fmi2DoStep", in->do_step, py.PyFloat_FromDouble(t),
                        py.PyFloat_FromDouble(h));
        PyGILState_Release(g);
    } else {
        st = FORWARD(in, "fmi2DoStep", inner.DoStep(in->inner, t, h, noSetPrior));
    }
    if (st <= fmi2Warning) in->time = t + h;    /* Discard or Error: the state stays at t */
    return st;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2CancelStep", M_ANY, &st);
    if (!in) return st;
    return fail(in, fmi2Error, "fmi2CancelStep: doStep is synchronous here: no step to cancel");
}

/* FMU states: a wrapper with the front's own part (mode, time) around pythonfmu's */

static State *new_state(Instance *in, fmi2FMUstate inner_state) {
    State *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->inner = inner_state;
    s->mode = in->mode;
    s->start = in->start;
    s->time = in->time;
    pthread_mutex_lock(&lock);
    s->next = states;
    states = s;
    pthread_mutex_unlock(&lock);
    return s;
}

static void drop_state(Instance *in, State *s) {
    pthread_mutex_lock(&lock);
    UNLINK(states, State, s);
    pthread_mutex_unlock(&lock);
    PyGILState_STATE g = PyGILState_Ensure();
    inner.FreeFMUstate(in->inner, &s->inner);
    clear_report();
    PyGILState_Release(g);
    free(s);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetFMUstate", M_ANY, &st);
    if (!in) return st;
    if (!FMUstate) return fail(in, fmi2Error, "fmi2GetFMUstate: FMUstate is NULL");
    State *old = *FMUstate ? find_state(*FMUstate) : NULL;
    if (*FMUstate && !old)
        return fail(in, fmi2Error, "fmi2GetFMUstate: *FMUstate is neither NULL nor a state "
                    "of this FMU");
    fmi2FMUstate got = NULL;
    st = FORWARD(in, "fmi2GetFMUstate", inner.GetFMUstate(in->inner, &got));
    if (st > fmi2Warning) {
        if (got) {
            PyGILState_STATE g = PyGILState_Ensure();
            inner.FreeFMUstate(in->inner, &got);
            PyGILState_Release(g);
        }
        return st;
    }
    if (old) drop_state(in, old);
    State *s = new_state(in, got);
    if (!s) return fail(in, fmi2Error, "fmi2GetFMUstate: out of memory");
    *FMUstate = s;
    return st;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2SetFMUstate", M_ANY, &st);
    if (!in) return st;
    State *s = find_state(FMUstate);
    if (!s)
        return fail(in, fmi2Error, "fmi2SetFMUstate: not a state of this FMU (another FMU's, "
                    "a freed one, or one made by another copy of this binary)");
    /* the front's part of the state (mode, time) beside the call: the slave checks its own
     * payload against it (an initialized model at the same time), else refuses the state */
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *d = PyThreadState_GetDict();
    double stepping = s->mode >= S_STEP;   /* (stepping, time): the slave reads it so */
    PyObject *e = pair(stepping, &s->time);
    if (d && e) py.PyDict_SetItemString(d, "tethersat.fmu.state_header", e);
    Py_XDECREF(e);
    PyErr_Clear();
    PyGILState_Release(g);
    st = FORWARD(in, "fmi2SetFMUstate", inner.SetFMUstate(in->inner, s->inner));
    g = PyGILState_Ensure();
    d = PyThreadState_GetDict();
    if (d && py.PyDict_GetItemString(d, "tethersat.fmu.state_header"))
        py.PyDict_DelItemString(d, "tethersat.fmu.state_header");
    PyErr_Clear();
    PyGILState_Release(g);
    forget(in);                               /* the state's values, not the last set */
    if (st <= fmi2Warning) {
        in->ended = 0;                        /* a state from before the end goes on */
        in->mode = s->mode;
        in->start = s->start;
        in->time = s->time;
    }
    return st;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2FreeFMUstate", M_ANY, &st);
    if (!in) return st;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    State *s = find_state(*FMUstate);
    if (!s)
        return fail(in, fmi2Error, "fmi2FreeFMUstate: not a state of this FMU (freed already?)");
    drop_state(in, s);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialized: a header (format tag, GUID, the front's part, length, CRC-32), then pythonfmu's
 * bytes. The CRC covers the header before it and the inner bytes. */
typedef struct {
    char tag[16];
    uint32_t format, mode;
    char guid[40];
    double start, time;
    uint64_t inner_size;
    uint32_t crc, reserved;
} Header;
_Static_assert(sizeof(Header) == 96, "serialized header layout");
static const char TAG[16] = "tethersat-state";   /* 15 chars and the NUL */

static uint32_t crc32(uint32_t crc, const void *data, size_t n) {
    const unsigned char *p = data;
    crc = ~crc;
    while (n--) {
        crc ^= *p++;
        for (int k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

static uint32_t header_crc(const Header *h, const void *inner_bytes) {
    return crc32(crc32(0, h, offsetof(Header, crc)), inner_bytes, (size_t)h->inner_size);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2SerializedFMUstateSize", M_ANY, &st);
    if (!in) return st;
    State *s = find_state(FMUstate);
    if (!s) return fail(in, fmi2Error, "fmi2SerializedFMUstateSize: not a state of this FMU");
    if (!size) return fail(in, fmi2Error, "fmi2SerializedFMUstateSize: size is NULL");
    size_t n = 0;
    st = FORWARD(in, "fmi2SerializedFMUstateSize",
                 inner.SerializedFMUstateSize(in->inner, s->inner, &n));
    if (st <= fmi2Warning) *size = sizeof(Header) + n;
    return st;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte bytes[],
                                 size_t size) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2SerializeFMUstate", M_ANY, &st);
    if (!in) return st;
    State *s = find_state(FMUstate);
    if (!s) return fail(in, fmi2Error, "fmi2SerializeFMUstate: not a state of this FMU");
    size_t n = 0;
    st = FORWARD(in, "fmi2SerializeFMUstate",
                 inner.SerializedFMUstateSize(in->inner, s->inner, &n));
    if (st > fmi2Warning) return st;
    if (!bytes || size < sizeof(Header) + n)
        return fail(in, fmi2Error, "fmi2SerializeFMUstate: a buffer of %zu bytes is too small "
                    "for this state's %zu (ask fmi2SerializedFMUstateSize)", size,
                    sizeof(Header) + n);
    Header h;
    memset(&h, 0, sizeof h);
    memcpy(h.tag, TAG, sizeof TAG);
    h.format = 1;
    h.mode = (uint32_t)s->mode;
    snprintf(h.guid, sizeof h.guid, "%s", TS_GUID);
    h.start = s->start;
    h.time = s->time;
    h.inner_size = n;
    st = FORWARD(in, "fmi2SerializeFMUstate",
                 inner.SerializeFMUstate(in->inner, s->inner, bytes + sizeof h, n));
    if (st > fmi2Warning) return st;
    h.crc = header_crc(&h, bytes + sizeof h);
    memcpy(bytes, &h, sizeof h);
    return st;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2DeSerializeFMUstate", M_ANY, &st);
    if (!in) return st;
    if (!FMUstate) return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: FMUstate is NULL");
    Header h;
    if (!bytes || size < sizeof h)
        return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: %zu bytes are not a serialized "
                    "state of this FMU (too short)", size);
    memcpy(&h, bytes, sizeof h);
    if (memcmp(h.tag, TAG, sizeof TAG) || h.format != 1)
        return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: not a serialized tethersat FMU "
                    "state (no \"%s\" format 1 tag)", TAG);
    h.guid[sizeof h.guid - 1] = 0;
    if (strcmp(h.guid, TS_GUID))
        return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: the state belongs to the FMU with "
                    "GUID %s, this one is %s", h.guid, TS_GUID);
    if (h.inner_size != size - sizeof h || h.mode > S_TERMINATED)
        return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: %zu bytes, but the header says "
                    "%llu: truncated or padded", size,
                    (unsigned long long)(h.inner_size + sizeof h));
    if (header_crc(&h, bytes + sizeof h) != h.crc)
        return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: checksum mismatch: the state "
                    "was changed or corrupted");
    if (!isfinite(h.time) || !isfinite(h.start))
        return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: not a state of this FMU (its "
                    "time is not finite)");
    State *old = *FMUstate ? find_state(*FMUstate) : NULL;
    fmi2FMUstate got = NULL;
    st = FORWARD(in, "fmi2DeSerializeFMUstate",
                 inner.DeSerializeFMUstate(in->inner, bytes + sizeof h, size - sizeof h, &got));
    if (st > fmi2Warning) {
        if (got) {
            PyGILState_STATE g = PyGILState_Ensure();
            inner.FreeFMUstate(in->inner, &got);
            PyGILState_Release(g);
        }
        return st;
    }
    if (old) drop_state(in, old);
    State *s = new_state(in, got);
    if (!s) return fail(in, fmi2Error, "fmi2DeSerializeFMUstate: out of memory");
    s->mode = (Mode)h.mode;
    s->start = h.start;
    s->time = h.time;
    *FMUstate = s;
    return st;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetDirectionalDerivative", M_ANY, &st);
    if (!in) return st;
    return fail(in, fmi2Error, "fmi2GetDirectionalDerivative: not provided "
                "(providesDirectionalDerivative is false)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    fmi2Status st;
    Instance *in = enter(c, "fmi2SetRealInputDerivatives", M_ANY, &st);
    if (!in) return st;
    return fail(in, fmi2Error, "fmi2SetRealInputDerivatives: not supported "
                "(canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetRealOutputDerivatives", M_ANY, &st);
    if (!in) return st;
    return fail(in, fmi2Error, "fmi2GetRealOutputDerivatives: not supported "
                "(maxOutputDerivativeOrder is 0)");
}

#define M_STATUS (MASK(S_STEP) | MASK(S_TERMINATED))

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)value;
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetStatus", M_STATUS, &st);
    if (!in) return st;
    return fail(in, fmi2Discard, "fmi2GetStatus: status kind %d is not available (doStep is "
                "synchronous)", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetRealStatus", M_STATUS, &st);
    if (!in) return st;
    if (s != fmi2LastSuccessfulTime || !value)
        return fail(in, fmi2Discard, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is "
                    "available");
    *value = in->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)value;
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetIntegerStatus", M_STATUS, &st);
    if (!in) return st;
    return fail(in, fmi2Discard, "fmi2GetIntegerStatus: status kind %d is not available",
                (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetBooleanStatus", M_STATUS, &st);
    if (!in) return st;
    if (s != fmi2Terminated || !value)
        return fail(in, fmi2Discard, "fmi2GetBooleanStatus: only fmi2Terminated is available");
    /* a Discard can be retried with a shorter step, unless the physics ended the run */
    *value = (in->mode == S_TERMINATED || in->ended) ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)value;
    fmi2Status st;
    Instance *in = enter(c, "fmi2GetStringStatus", M_STATUS, &st);
    if (!in) return st;
    return fail(in, fmi2Discard, "fmi2GetStringStatus: status kind %d is not available", (int)s);
}

