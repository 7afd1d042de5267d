/* The C front of a tethersat FMU: the FMU's binary, in front of pythonfmu's export library.
 *
 * pythonfmu 0.7.0 turns every Python exception into fmi2Fatal and then frees the instance's
 * Python objects while keeping pointers to them: the next call on that instance is a
 * use-after-free that crashes the host. It also accepts calls the FMI 2.0 state machine forbids
 * and values the model description does not allow. This front (docs/fmi-notes.md):
 *
 *   - keeps the FMI 2.0 co-simulation state machine per instance (instantiated, initialization
 *     mode, stepping, terminated) and the FMU's time;
 *   - knows every variable's value reference, type, causality, variability and bounds (written
 *     into front_model.h at build time from the variable tables) and refuses, with fmi2Error
 *     and a logged message naming the variable, the value and the rule, every call that breaks
 *     them, before it reaches Python: the instance is left as it was;
 *   - checks the GUID at fmi2Instantiate, the instance pointer of every call (a registry: a
 *     freed or foreign pointer is refused, never dereferenced), and every FMU state pointer and
 *     serialized state (format tag, GUID, CRC-32);
 *   - forwards what is valid to pythonfmu's library (binaries/linux64/<id>_pythonfmu.so),
 *     holding the GIL across the call, and reads the failure that the Python slave reports
 *     through the thread state's dict ("tethersat.fmu.report"): the slave never raises, so
 *     pythonfmu never sees a Python exception, and the front returns fmi2Error or fmi2Discard;
 *   - keeps the hot calls short (pythonfmu 0.7.0 spends ~3.5 us on every call it forwards,
 *     docs/fmi-notes.md): at instantiation the slave hands the front ("tethersat.fmu.fast" in
 *     the same dict) a mirror of its Real outputs, a buffer of doubles ([0] non-zero when
 *     current, [1 + vr] output vr) that it rewrites after each step and the front marks stale
 *     before any call it forwards, its do_step and its set_real; the front answers
 *     fmi2GetReal of outputs from the mirror without entering Python, calls do_step and
 *     set_real itself (pythonfmu's fmi2DoStep and fmi2SetReal only call them too, and flush a
 *     log queue our slaves do not use), and does not pass on the values of an fmi2SetReal
 *     that a variable already has (a co-simulation master sets constant inputs every step);
 *   - links no libpython (docs/receiving.md): it uses the interpreter already in the process
 *     when there is one (a Python host), else it finds a CPython (3.10 or newer) at the first
 *     fmi2Instantiate ($TETHERSAT_PYTHON, else python3 on PATH), loads that Python's libpython
 *     into the global symbol scope (numpy's extensions and pythonfmu's library need it there)
 *     and starts the interpreter itself, so that pythonfmu never finalizes it (scipy does not
 *     survive an embedded Py_Finalize). Every Python function the front calls is looked up
 *     in that interpreter at run time, all of them in CPython's stable ABI, so one binary
 *     serves every Python from the oldest one tethersat supports on;
 *   - decodes the resource URI (RFC 8089: file:///p, file://localhost/p, file:/p, with
 *     percent-encoding) and hands pythonfmu, which reads only a plain path, one it can read.
 *
 * Messages of status fmi2Discard and worse are always logged; others only with logging on.
 */
#define _GNU_SOURCE   /* dladdr */
#include <dlfcn.h>
#include <fcntl.h>
#include <ctype.h>
#include <float.h>
#include <stddef.h>
#include <math.h>
#include <pthread.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>
#include <wchar.h>

#include "fmi2Functions.h"

enum { T_REAL, T_INTEGER, T_BOOLEAN, T_STRING };
enum { C_PARAMETER, C_INPUT, C_OUTPUT };
enum { V_FIXED, V_TUNABLE, V_CONTINUOUS };

typedef struct {
    unsigned vr;
    int type, causality, variability;
    const char *name, *unit;
    int has_min, has_max, min_open;
    double min, max;
} TsVar;

/* TS_MODEL_IDENTIFIER, TS_GUID, TS_INNER, TS_SLAVE_MODULE, TS_REQUIRES[], TS_VARS[], TS_NVARS */
#include "front_model.h"

static const char *TYPE_NAME[] = {"Real", "Integer", "Boolean", "String"};

/* ---------------------------------------------------------------------------------------- */
/* Python, found at run time                                                                 */

/* The few types of CPython's stable ABI the front uses; no Python.h, so that nothing in here
 * can reach an interpreter's internals or a symbol that is not looked up below. */
typedef struct PyObj PyObject;
typedef ssize_t Py_ssize_t;
typedef int PyGILState_STATE;
typedef struct {   /* Py_buffer: in the stable ABI since 3.11, its layout unchanged since 3.0 */
    void *buf;
    PyObject *obj;
    Py_ssize_t len, itemsize;
    int readonly, ndim;
    char *format;
    Py_ssize_t *shape, *strides, *suboffsets;
    void *internal;
} Py_buffer;
#define PyBUF_WRITABLE 0x0001
#define PyBUF_FORMAT 0x0004
#define PyBUF_C_CONTIGUOUS 0x0038

#define PY_API(X) \
    X(int, Py_IsInitialized, (void)) \
    X(void, Py_InitializeEx, (int)) \
    X(void, Py_SetProgramName, (const wchar_t *)) \
    X(wchar_t *, Py_DecodeLocale, (const char *, size_t *)) \
    X(const char *, Py_GetVersion, (void)) \
    X(void *, PyEval_SaveThread, (void)) \
    X(PyGILState_STATE, PyGILState_Ensure, (void)) \
    X(void, PyGILState_Release, (PyGILState_STATE)) \
    X(PyObject *, PyThreadState_GetDict, (void)) \
    X(void, Py_IncRef, (PyObject *)) \
    X(void, Py_DecRef, (PyObject *)) \
    X(void, PyErr_Clear, (void)) \
    X(void, PyErr_Fetch, (PyObject **, PyObject **, PyObject **)) \
    X(PyObject *, PyObject_Str, (PyObject *)) \
    X(PyObject *, PyDict_GetItem, (PyObject *, PyObject *)) \
    X(int, PyDict_DelItem, (PyObject *, PyObject *)) \
    X(PyObject *, PyDict_GetItemString, (PyObject *, const char *)) \
    X(int, PyDict_SetItemString, (PyObject *, const char *, PyObject *)) \
    X(int, PyDict_DelItemString, (PyObject *, const char *)) \
    X(PyObject *, PyUnicode_InternFromString, (const char *)) \
    X(const char *, PyUnicode_AsUTF8AndSize, (PyObject *, Py_ssize_t *)) \
    X(PyObject *, PyTuple_New, (Py_ssize_t)) \
    X(Py_ssize_t, PyTuple_Size, (PyObject *)) \
    X(PyObject *, PyTuple_GetItem, (PyObject *, Py_ssize_t)) \
    X(int, PyTuple_SetItem, (PyObject *, Py_ssize_t, PyObject *)) \
    X(PyObject *, PyFloat_FromDouble, (double)) \
    X(PyObject *, PyLong_FromLong, (long)) \
    X(PyObject *, PyLong_FromUnsignedLong, (unsigned long)) \
    X(long, PyLong_AsLong, (PyObject *)) \
    X(int, PyCallable_Check, (PyObject *)) \
    X(int, PyObject_IsTrue, (PyObject *)) \
    X(PyObject *, PyObject_CallFunctionObjArgs, (PyObject *, ...)) \
    X(int, PyObject_GetBuffer, (PyObject *, Py_buffer *, int)) \
    X(void, PyBuffer_Release, (Py_buffer *)) \
    X(PyObject *, PyImport_ImportModule, (const char *)) \
    X(PyObject *, PySys_GetObject, (const char *))

#define PY_FIELD(ret, name, args) ret (*name) args;
static struct { PY_API(PY_FIELD) PyObject *None; } py;
#undef PY_FIELD

#define Py_XDECREF(o) do { PyObject *o_ = (PyObject *)(o); if (o_) py.Py_DecRef(o_); } while (0)
#define Py_CLEAR(o) do { PyObject *c_ = (PyObject *)(o); (o) = NULL; Py_XDECREF(c_); } while (0)
static PyObject *Py_NewRef(PyObject *o) { py.Py_IncRef(o); return o; }
#define PyGILState_Ensure() py.PyGILState_Ensure()
#define PyGILState_Release(g) py.PyGILState_Release(g)
#define PyThreadState_GetDict() py.PyThreadState_GetDict()
#define PyErr_Clear() py.PyErr_Clear()

/* Whether o is a tuple of n items (no error left set either way). */
static int is_tuple(PyObject *o, Py_ssize_t n) {
    Py_ssize_t k = o ? py.PyTuple_Size(o) : -1;
    if (k < 0) PyErr_Clear();
    return k == n;
}

/* (a, b), or (a, None) when b is NULL: a new reference, NULL when it could not be made */
static PyObject *pair(double a, const double *b) {
    PyObject *t = py.PyTuple_New(2), *x = py.PyFloat_FromDouble(a);
    PyObject *y = b ? py.PyFloat_FromDouble(*b) : Py_NewRef(py.None);
    if (!t || !x || !y) {
        Py_XDECREF(t);
        Py_XDECREF(x);
        Py_XDECREF(y);
        return NULL;
    }
    py.PyTuple_SetItem(t, 0, x);
    py.PyTuple_SetItem(t, 1, y);
    return t;
}

static struct {
    int tried, ok;
    char why[4096];    /* why there is no Python, when there is none */
    char exe[4096];    /* the interpreter (sys.executable), for messages */
    char version[32];
} python;

/* What an interpreter is: its version, sys.executable and its libpython, one per line. -I:
 * neither the user's site nor PYTHON* variables change the answer. */
static const char PROBE[] =
    "import os, sys, sysconfig\n"
    "g = sysconfig.get_config_var\n"
    "v = sys.version_info\n"
    "name = g('INSTSONAME') or 'libpython%d.%d.so.1.0' % v[:2]\n"
    "dirs = [g('LIBDIR') or '', os.path.join(g('LIBDIR') or '', g('MULTIARCH') or ''),\n"
    "        os.path.join(sys.base_prefix, 'lib')]\n"
    "libs = [os.path.join(d, name) for d in dirs if os.path.isfile(os.path.join(d, name))]\n"
    "print('%d.%d.%d' % v[:3]); print(sys.executable); print(libs[0] if libs else name)\n";

/* Run PROBE in exe (python3 on PATH when NULL): 1 and its output, or 0 and the reason. */
static int probe(const char *exe, char *out, size_t n, char *why, size_t nwhy) {
    int fd[2];
    if (pipe(fd)) {
        snprintf(why, nwhy, "cannot make a pipe to ask %s what it is", exe ? exe : "python3");
        return 0;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_addclose(&fa, fd[0]);
    posix_spawn_file_actions_addclose(&fa, fd[1]);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    char *argv[] = {(char *)(exe ? exe : "python3"), "-I", "-c", (char *)PROBE, NULL};
    extern char **environ;
    pid_t pid;
    int rc = exe ? posix_spawn(&pid, exe, &fa, NULL, argv, environ)
                 : posix_spawnp(&pid, "python3", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    size_t got = 0;
    ssize_t r;
    while (rc == 0 && got + 1 < n && (r = read(fd[0], out + got, n - 1 - got)) > 0)
        got += (size_t)r;
    close(fd[0]);
    out[got] = 0;
    int status = 0;
    if (rc == 0) waitpid(pid, &status, 0);
    if (rc == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0 && got) return 1;
    if (exe) snprintf(why, nwhy, "TETHERSAT_PYTHON=%s is not a Python that runs", exe);
    else snprintf(why, nwhy, "no Python in this process and no python3 on PATH (%.1000s)",
                  getenv("PATH") ? getenv("PATH") : "PATH is not set");
    return 0;
}

static int too_old(const char *version, char *why, size_t nwhy, const char *who) {
    int major = 0, minor = 0;
    if (sscanf(version, "%d.%d", &major, &minor) == 2 && major == 3 && minor >= TS_PY_MIN_MINOR)
        return 0;
    snprintf(why, nwhy, "%s is Python %.20s; this FMU needs CPython 3.%d or newer", who, version,
             TS_PY_MIN_MINOR);
    return 1;
}

/* The interpreter in this process, or one found, loaded and started: 1, else 0 and the reason
 * in python.why. Called once, under the lock. */
static int find_python(void) {
    char *why = python.why;
    size_t nwhy = sizeof python.why;
    void *h = RTLD_DEFAULT;
    char lib[4096] = "", exe[4096] = "", version[32] = "";
    if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) {   /* no Python in this process */
        const char *want = getenv("TETHERSAT_PYTHON");
        if (want && !*want) want = NULL;
        char out[9000];
        if (!probe(want, out, sizeof out, why, nwhy)) return 0;
        if (sscanf(out, "%31[^\n]\n%4095[^\n]\n%4095[^\n]", version, exe, lib) != 3) {
            snprintf(why, nwhy, "%s did not say what it is (\"%.200s\")",
                     want ? want : "python3", out);
            return 0;
        }
        if (too_old(version, why, nwhy, exe)) return 0;
        if (!(h = dlopen(lib, RTLD_NOW | RTLD_GLOBAL))) {
            snprintf(why, nwhy, "%s (Python %s) has no shared libpython to load (%s): install "
                     "it (Debian: the libpython3.x package) or use a Python built with "
                     "--enable-shared", exe, version, dlerror());
            return 0;
        }
    }
#define PY_LOOKUP(ret, name, args) \
    if (!(*(void **)&py.name = dlsym(h, #name))) { \
        snprintf(why, nwhy, "the Python loaded has no %s: not a CPython 3.%d+", #name, \
                 TS_PY_MIN_MINOR); \
        return 0; \
    }
    PY_API(PY_LOOKUP)
#undef PY_LOOKUP
    if (!(py.None = dlsym(h, "_Py_NoneStruct"))) {
        snprintf(why, nwhy, "the Python loaded has no _Py_NoneStruct: not a CPython");
        return 0;
    }
    if (too_old(py.Py_GetVersion(), why, nwhy, *exe ? exe : "the Python in this process"))
        return 0;
    if (!py.Py_IsInitialized()) {
        if (*exe) {   /* sys.prefix, and a venv's pyvenv.cfg, follow from the program's path */
            static wchar_t *program;   /* the interpreter keeps the pointer */
            if (!program) program = py.Py_DecodeLocale(exe, NULL);
            if (program) py.Py_SetProgramName(program);
        }
        py.Py_InitializeEx(0);   /* no signal handlers: the host keeps its own */
        (void)py.PyEval_SaveThread();
    }
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *e = py.PySys_GetObject("executable");   /* borrowed */
    const char *s = e ? py.PyUnicode_AsUTF8AndSize(e, NULL) : NULL;
    snprintf(python.exe, sizeof python.exe, "%s", s && *s ? s : (*exe ? exe : "python3"));
    snprintf(python.version, sizeof python.version, "%.31s", py.Py_GetVersion());
    char *sp = strchr(python.version, ' ');
    if (sp) *sp = 0;
    PyErr_Clear();
    PyGILState_Release(g);
    return 1;
}

static struct {
    void *lib;
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetDebugLoggingTYPE *SetDebugLogging;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2ResetTYPE *Reset;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2GetStringTYPE *GetString;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2SetStringTYPE *SetString;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
    fmi2DoStepTYPE *DoStep;
    void (*finalize)(void);   /* pythonfmu's finalizePythonInterpreter, when it exports one */
} inner;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static struct Instance *instances;

/* When the host unloads the FMU with no instance alive, unload pythonfmu's library too, while
 * the interpreter still runs: its static destructors then run at the time they would have run
 * had it been the FMU's binary itself, not at process exit after Py_Finalize. */
__attribute__((destructor)) static void ts_unload(void) {
    if (inner.lib && !instances) {
        dlclose(inner.lib);
        inner.lib = NULL;
    }
}

/* pythonfmu 0.7.0 keeps its interpreter state in a static shared_ptr that it also resets from
 * its library destructor: at process exit the static's destructor frees the state, then the
 * library destructor assigns to the destroyed pointer and frees it again (valgrind: an invalid
 * read in finalizePythonInterpreter of a block freed by the exit handlers; "corrupted
 * double-linked list" when the freed block has been reused). Resetting it ourselves first, when
 * no instance of ours holds it and before those destructors run, leaves both with nothing to
 * free. The state is made again for the next instance (pythonfmu's ensurePyStateAlive). */
static void release_py_state(void) {
    if (inner.lib && inner.finalize) inner.finalize();
}

/* pythonfmu's library beside this one; NULL and the reason in *why when it cannot be loaded */
static int load_inner(char *why, size_t n) {
    pthread_mutex_lock(&lock);
    if (!python.tried) {
        python.tried = 1;
        python.ok = find_python();
    }
    int ok = inner.lib != NULL;
    if (!python.ok) {
        snprintf(why, n, "%s runs in CPython 3.%d or newer and found none: %s. Install one "
                 "(with resources/requirements.txt), or set TETHERSAT_PYTHON to its python "
                 "executable (see the FMU's documentation, \"Receiving these FMUs\")",
                 TS_MODEL_IDENTIFIER, TS_PY_MIN_MINOR, python.why);
    } else if (!ok) {
        Dl_info info;
        char path[4096];
        if (!dladdr((void *)&load_inner, &info) || !info.dli_fname) {
            snprintf(why, n, "cannot find where the FMU binary was loaded from");
            goto done;
        }
        const char *slash = strrchr(info.dli_fname, '/');
        int dir = slash ? (int)(slash - info.dli_fname) : 0;
        snprintf(path, sizeof path, "%.*s%s%s", dir, info.dli_fname, slash ? "/" : "", TS_INNER);
        void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (!lib) {
            snprintf(why, n, "cannot load %s: %s", path, dlerror());
            goto done;
        }
#define SYM(f) if (!(inner.f = (fmi2##f##TYPE *)dlsym(lib, "fmi2" #f))) { \
            snprintf(why, n, "%s has no fmi2" #f, path); dlclose(lib); goto done; }
        SYM(Instantiate) SYM(FreeInstance) SYM(SetDebugLogging) SYM(SetupExperiment)
        SYM(EnterInitializationMode) SYM(ExitInitializationMode) SYM(Terminate) SYM(Reset)
        SYM(GetReal) SYM(GetInteger) SYM(GetBoolean) SYM(GetString) SYM(SetReal)
        SYM(SetInteger) SYM(SetBoolean) SYM(SetString) SYM(GetFMUstate) SYM(SetFMUstate)
        SYM(FreeFMUstate) SYM(SerializedFMUstateSize) SYM(SerializeFMUstate)
        SYM(DeSerializeFMUstate) SYM(DoStep)
#undef SYM
        *(void **)&inner.finalize = dlsym(lib, "finalizePythonInterpreter");
        inner.lib = lib;
        /* registered after pythonfmu's static constructors ran: runs before its destructors */
        atexit(release_py_state);
        ok = 1;
    }
done:
    pthread_mutex_unlock(&lock);
    return ok;
}

/* ---------------------------------------------------------------------------------------- */
/* Instances and states: registries, so that no pointer we did not hand out is dereferenced */

typedef enum { S_INSTANTIATED, S_INIT, S_STEP, S_TERMINATED } Mode;
static const char *MODE_NAME[] = {"instantiated", "initialization mode", "stepping", "terminated"};

typedef struct Instance {
    struct Instance *next;
    fmi2Component inner;
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging;
    int broken;            /* pythonfmu answered fmi2Fatal: never call it again */
    int ended;             /* the physics ended the run (a terminal Discard): fmi2Terminated */
    char ended_msg[1024];  /* and why, repeated to a host that tries the step again */
    Mode mode;
    double start, time;
    Py_buffer view;        /* the slave's mirror of its Real outputs, when it gave one */
    double *mirror;        /* view.buf: [0] != 0 when current, [1 + vr] output vr */
    size_t nmirror;
    PyObject *do_step;     /* the slave's do_step(t, h), when it gave one (a reference) */
    PyObject *set_real;    /* and its set_real(vrs, values), the same as pythonfmu's */
    double last[TS_NVARS]; /* the value each Real variable was last set to (by TS_VARS index) */
    unsigned char known[TS_NVARS];
    int resources_fd;      /* the resources folder held open for pythonfmu, or -1 */
} Instance;

typedef struct State {
    struct State *next;
    fmi2FMUstate inner;
    Mode mode;
    double start, time;
} State;

static State *states;

static Instance *find_instance(fmi2Component c) {
    pthread_mutex_lock(&lock);
    Instance *in = instances;
    while (in && (void *)in != c) in = in->next;
    pthread_mutex_unlock(&lock);
    return in;
}

static State *find_state(fmi2FMUstate s) {
    pthread_mutex_lock(&lock);
    State *st = states;
    while (st && (void *)st != s) st = st->next;
    pthread_mutex_unlock(&lock);
    return st;
}

#define UNLINK(head, type, item) do { \
        type **p_ = &(head); \
        while (*p_ && *p_ != (item)) p_ = &(*p_)->next; \
        if (*p_) *p_ = (item)->next; \
    } while (0)

/* ---------------------------------------------------------------------------------------- */
/* Messages                                                                                  */

static const char *category(fmi2Status st) {
    switch (st) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

static void say(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name,
                int logging, fmi2Status st, const char *fmt, va_list ap) {
    if (!logger || (!logging && st < fmi2Discard)) return;
    char msg[4096];
    vsnprintf(msg, sizeof msg, fmt, ap);
    logger(env, name ? name : "", st, category(st), "%s", msg);
}

static fmi2Status fail(Instance *in, fmi2Status st, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    say(in->logger, in->env, in->name, in->logging, st, fmt, ap);
    va_end(ap);
    return st;
}

/* A value as Python's repr writes it (the shortest text that reads back as the same double,
 * "-1.0" rather than "-1"), and a bound as tethersat.errors.number_text writes it (1e6, 80000,
 * 3.141593): the front's messages then read exactly like the model's own
 * (tethersat.errors.ParameterError.out_of_range). */
static const char *real_text(double v, char buf[40]) {
    if (!isfinite(v)) {
        snprintf(buf, 40, "%s", isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
        return buf;
    }
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, 40, "%.*e", p - 1, v);
        if (strtod(buf, NULL) != v) continue;
        int x = atoi(strchr(buf, 'e') + 1);
        if (x >= -4 && x < 16) { /* else "%e" already writes as repr does: 1e-05, 1e+16 */
            snprintf(buf, 40, "%.*f", p - 1 - x > 0 ? p - 1 - x : 0, v);
            if (!strchr(buf, '.')) strcat(buf, ".0");
        }
        break;
    }
    return buf;
}

static const char *bound_text(double v, char buf[40]) {
    if (!isfinite(v) || (v == floor(v) && fabs(v) < 1e6)) {
        if (isfinite(v)) snprintf(buf, 40, "%.0f", v == 0.0 ? 0.0 : v);
        else real_text(v, buf);
        return buf;
    }
    int p = 1;   /* the shortest digits that read back as v; more than 8: a computed value */
    while (p < 17) {
        snprintf(buf, 40, "%.*e", p - 1, v);
        if (strtod(buf, NULL) == v) break;
        p++;
    }
    if (p > 8) p = 7;   /* a computed value to 7 digits: within 5e-7 of itself */
    if (fabs(v) >= 1e-3 && fabs(v) < 1e6) {
        int decimals = p - 1 - (int)floor(log10(fabs(v)));
        snprintf(buf, 40, "%.*f", decimals > 0 ? decimals : 0, v);
        if (strchr(buf, '.')) {
            char *end = buf + strlen(buf) - 1;
            while (*end == '0') *end-- = 0;
            if (*end == '.') *end = 0;
        }
        return buf;
    }
    char mant[40];
    snprintf(mant, sizeof mant, "%.*e", p - 1, v);
    char *e = strchr(mant, 'e');
    int x = atoi(e + 1);
    *e = 0;
    if (strchr(mant, '.')) {
        char *end = mant + strlen(mant) - 1;
        while (*end == '0') *end-- = 0;
        if (*end == '.') *end = 0;
    }
    snprintf(buf, 40, "%se%d", mant, x);
    return buf;
}

/* ---------------------------------------------------------------------------------------- */
/* Forwarding: the GIL held across the call, the slave's report read after it               */

static const char REPORT_KEY[] = "tethersat.fmu.report";
static PyObject *report_key; /* interned once, under the GIL: no string built per call */

static PyObject *key(void) {
    if (!report_key) report_key = py.PyUnicode_InternFromString(REPORT_KEY);
    return report_key;
}

static void clear_report(void) {
    PyObject *d = PyThreadState_GetDict();
    if (d && key() && py.PyDict_GetItem(d, report_key)) py.PyDict_DelItem(d, report_key);
    PyErr_Clear();
}

static const char FAST_KEY[] = "tethersat.fmu.fast";
static PyObject *fast_key;

static void drop_fast(Instance *in) {
    if (in->mirror) py.PyBuffer_Release(&in->view);
    in->mirror = NULL;
    in->nmirror = 0;
    Py_CLEAR(in->do_step);
    Py_CLEAR(in->set_real);
}

/* What the slave left in the dict during the call, (mirror, do_step, set_real): at
 * instantiation, or when fmi2Reset made pythonfmu create the slave anew. Take it, letting go of
 * the previous one; what is not a buffer of doubles and two callables is ignored (then every
 * call is forwarded). */
static void take_fast(Instance *in) {
    PyObject *d = PyThreadState_GetDict();
    if (!fast_key) fast_key = py.PyUnicode_InternFromString(FAST_KEY);
    PyObject *f = (d && fast_key) ? py.PyDict_GetItem(d, fast_key) : NULL; /* borrowed */
    if (!f) return;
    drop_fast(in);
    if (is_tuple(f, 3) && py.PyCallable_Check(py.PyTuple_GetItem(f, 1))
        && py.PyCallable_Check(py.PyTuple_GetItem(f, 2))
        && py.PyObject_GetBuffer(py.PyTuple_GetItem(f, 0), &in->view,
                              PyBUF_WRITABLE | PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) == 0) {
        if (in->view.itemsize == sizeof(double) && in->view.format
            && !strcmp(in->view.format, "d") && in->view.len >= (Py_ssize_t)sizeof(double)) {
            in->mirror = in->view.buf;
            in->nmirror = (size_t)in->view.len / sizeof(double);
            in->mirror[0] = 0.0;
            in->do_step = Py_NewRef(py.PyTuple_GetItem(f, 1));
            in->set_real = Py_NewRef(py.PyTuple_GetItem(f, 2));
        } else {
            py.PyBuffer_Release(&in->view);
        }
    }
    py.PyDict_DelItem(d, fast_key);
    PyErr_Clear();
}

static fmi2Status take_report(Instance *in, const char *fn, fmi2Status st) {
    if (st == fmi2Fatal) {
        in->broken = 1;
        fail(in, fmi2Fatal, "%s: pythonfmu reported a fatal error; this instance cannot be "
             "used any more (free it)", fn);
        return fmi2Fatal;
    }
    char msg[4096];
    msg[0] = 0;
    fmi2Status rs = fmi2OK;
    PyObject *d = PyThreadState_GetDict();
    PyObject *r = (d && key()) ? py.PyDict_GetItem(d, report_key) : NULL; /* borrowed */
    /* (status, message) or (status, message, terminal): a terminal Discard ends the run */
    int nr = is_tuple(r, 2) ? 2 : is_tuple(r, 3) ? 3 : 0;
    if (nr) {
        long code = py.PyLong_AsLong(py.PyTuple_GetItem(r, 0));
        const char *text = py.PyUnicode_AsUTF8AndSize(py.PyTuple_GetItem(r, 1), NULL);
        snprintf(msg, sizeof msg, "%s", text ? text : "(no message)");
        rs = (code == fmi2Discard) ? fmi2Discard : fmi2Error;
        if (rs == fmi2Discard && nr == 3 && py.PyObject_IsTrue(py.PyTuple_GetItem(r, 2)) == 1) {
            in->ended = 1;
            snprintf(in->ended_msg, sizeof in->ended_msg, "%s", msg);
        }
    }
    if (r) py.PyDict_DelItem(d, report_key);
    PyErr_Clear();                   /* before the host's logger runs (it may be Python) */
    take_fast(in);
    if (rs != fmi2OK) {
        fail(in, rs, "%s", msg);
        if (rs > st) st = rs;
    }
    return st;
}

/* One of the slave's own methods called as pythonfmu would call it, the GIL held by the
 * caller: the mirror stale first, the slave's report read after. a and b are new references
 * (stolen here; NULL when they could not be made). */
static fmi2Status call_slave(Instance *in, const char *fn, PyObject *method, PyObject *a,
                             PyObject *b) {
    clear_report();
    in->mirror[0] = 0.0;
    PyObject *r = (a && b) ? py.PyObject_CallFunctionObjArgs(method, a, b, NULL) : NULL;
    Py_XDECREF(a);
    Py_XDECREF(b);
    fmi2Status st = fmi2OK;
    if (!r) {   /* the slave never raises: this is a bug, said as such */
        PyErr_Clear();
        st = fail(in, fmi2Error, "%s: internal error: the slave raised (please report it)", fn);
    }
    Py_XDECREF(r);
    return take_report(in, fn, st);
}

/* Any forwarded call may change the outputs: the mirror is stale until the slave rewrites it. */
#define FORWARD(in, fn, call) ({ \
    PyGILState_STATE g_ = PyGILState_Ensure(); \
    clear_report(); \
    if ((in)->mirror) (in)->mirror[0] = 0.0; \
    fmi2Status s_ = (call); \
    s_ = take_report((in), (fn), s_); \
    PyGILState_Release(g_); \
    s_; })

/* ---------------------------------------------------------------------------------------- */
/* Checks                                                                                    */

#define MASK(m) (1u << (m))
#define M_ANY (MASK(S_INSTANTIATED) | MASK(S_INIT) | MASK(S_STEP) | MASK(S_TERMINATED))

static Instance *enter(fmi2Component c, const char *fn, unsigned allowed, fmi2Status *st) {
    Instance *in = find_instance(c);
    if (!in) {
        *st = fmi2Error;      /* not ours, or freed: nothing to log through */
        return NULL;
    }
    if (in->broken) {
        *st = fail(in, fmi2Error, "%s: this instance failed fatally before; free it", fn);
        return NULL;
    }
    if (!(allowed & MASK(in->mode))) {
        *st = fail(in, fmi2Error, "%s: not allowed while the instance is %s (FMI 2.0, "
                   "section 4.2.4)", fn, MODE_NAME[in->mode]);
        return NULL;
    }
    *st = fmi2OK;
    return in;
}

static const TsVar *var_of(fmi2ValueReference vr) {
    for (int k = 0; k < TS_NVARS; k++)
        if (TS_VARS[k].vr == vr) return &TS_VARS[k];
    return NULL;
}

/* The outputs asked for from the mirror, when it is current and holds them all. */
static int from_mirror(const Instance *in, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    if (!in->mirror || in->mirror[0] == 0.0) return 0;
    for (size_t k = 0; k < nvr; k++) {
        const TsVar *v = var_of(vr[k]);
        if (v->causality != C_OUTPUT || (size_t)vr[k] + 1 >= in->nmirror) return 0;
    }
    for (size_t k = 0; k < nvr; k++) value[k] = in->mirror[vr[k] + 1];
    return 1;
}

/* Whether an fmi2SetReal gives this variable the value it was last given (bit for bit). */
static int repeats(const Instance *in, fmi2ValueReference vr, const fmi2Real *value) {
    size_t j = (size_t)(var_of(vr) - TS_VARS);
    return in->known[j] && !memcmp(&in->last[j], value, sizeof(double));
}

/* After a forwarded fmi2SetReal: its values are known when it succeeded, unknown otherwise. */
static void remember(Instance *in, const fmi2ValueReference vr[], size_t nvr,
                     const fmi2Real value[], fmi2Status st) {   /* in call order: the last wins */
    for (size_t k = 0; k < nvr; k++) {
        size_t j = (size_t)(var_of(vr[k]) - TS_VARS);
        in->known[j] = st <= fmi2Warning;
        in->last[j] = value[k];
    }
}

static void forget(Instance *in) { memset(in->known, 0, sizeof in->known); }

/* every value reference known and of this type; 0 or the error already logged */
static int check_refs(Instance *in, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                      const void *values, int type, fmi2Status *st) {
    if (nvr > 0 && (!vr || !values)) {
        *st = fail(in, fmi2Error, "%s: vr or value is NULL for %zu variables", fn, nvr);
        return 0;
    }
    for (size_t k = 0; k < nvr; k++) {
        const TsVar *v = var_of(vr[k]);
        if (!v) {
            *st = fail(in, fmi2Error, "%s: %s has no variable with value reference %u", fn,
                       TS_MODEL_IDENTIFIER, vr[k]);
            return 0;
        }
        if (v->type != type) {
            *st = fail(in, fmi2Error, "%s: %s (value reference %u) is a %s, not a %s", fn,
                       v->name, vr[k], TYPE_NAME[v->type], TYPE_NAME[type]);
            return 0;
        }
    }
    return 1;
}

/* A fixed parameter set after initialization to the value it has: nothing to do, and fmi2OK
 * (a host may re-send every start value at every step, as the Compliance Checker run from an
 * input file does). */
static int unchanged_fixed(Instance *in, const TsVar *v, int type, const void *value) {
    fmi2ValueReference vr = v->vr;
    fmi2Status st = fmi2Error;
    switch (type) {
    case T_REAL: {
        fmi2Real x = 0.0;
        st = FORWARD(in, "fmi2GetReal", inner.GetReal(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && x == *(const fmi2Real *)value;
    }
    case T_INTEGER: {
        fmi2Integer x = 0;
        st = FORWARD(in, "fmi2GetInteger", inner.GetInteger(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && x == *(const fmi2Integer *)value;
    }
    case T_BOOLEAN: {
        fmi2Boolean x = 0;
        st = FORWARD(in, "fmi2GetBoolean", inner.GetBoolean(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && !x == !*(const fmi2Boolean *)value;
    }
    default: {
        fmi2String x = NULL;
        st = FORWARD(in, "fmi2GetString", inner.GetString(in->inner, &vr, 1, &x));
        return st <= fmi2Warning && x && !strcmp(x, *(const fmi2String *)value);
    }
    }
}

/* 1 to set, 2 to leave (an unchanged fixed parameter), 0 refused with the error logged */
static int check_settable(Instance *in, const char *fn, const TsVar *v, int type,
                          const void *value, fmi2Status *st) {
    if (v->causality == C_OUTPUT) {
        *st = fail(in, fmi2Error, "%s: %s is an output: outputs cannot be set", fn, v->name);
        return 0;
    }
    if (v->causality == C_PARAMETER && v->variability == V_FIXED && in->mode != S_INSTANTIATED
        && in->mode != S_INIT) {
        if (unchanged_fixed(in, v, type, value)) return 2;
        *st = fail(in, fmi2Error, "%s: %s is a fixed parameter: after "
                   "fmi2ExitInitializationMode it can only be set to the value it has (the "
                   "instance is %s); fmi2Reset the instance to change it", fn, v->name,
                   MODE_NAME[in->mode]);
        return 0;
    }
    return 1;
}

static int check_range(Instance *in, const char *fn, const TsVar *v, double x, fmi2Status *st) {
    char a[40], b[40], c[40];
    int ok = isfinite(x);
    if (ok && v->has_min) ok = v->min_open ? x > v->min : x >= v->min;
    if (ok && v->has_max) ok = x <= v->max;
    if (ok) return 1;
    const char *unit = (v->unit && strcmp(v->unit, "1")) ? v->unit : "";
    if (v->has_min || v->has_max)
        *st = fail(in, fmi2Error, "%s: %s must be in %c%s, %s%c%s%s, got %s", fn, v->name,
                   v->min_open || !v->has_min ? '(' : '[',
                   v->has_min ? bound_text(v->min, a) : "-inf",
                   v->has_max ? bound_text(v->max, b) : "inf", v->has_max ? ']' : ')',
                   *unit ? " " : "", unit, real_text(x, c));
    else
        *st = fail(in, fmi2Error, "%s: %s must be a finite number, got %s", fn, v->name,
                   real_text(x, c));
    return 0;
}

/* ---------------------------------------------------------------------------------------- */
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
        PyObject *type = NULL, *value = NULL, *tb = NULL;
        py.PyErr_Fetch(&type, &value, &tb);
        PyObject *text = value ? py.PyObject_Str(value) : NULL;
        const char *t = text ? py.PyUnicode_AsUTF8AndSize(text, NULL) : NULL;
        snprintf(msg, n, "fmi2Instantiate: %s needs the Python module %s, which the Python it "
                 "runs in (%.1000s, version %s) cannot import: %.500s. Install the FMU's "
                 "requirements into that Python with: %.1000s -m pip install -r "
                 "'%.1000s/requirements.txt' (or set "
                 "TETHERSAT_PYTHON to a Python that has them; see the FMU's documentation, "
                 "\"Receiving these FMUs\")", TS_MODEL_IDENTIFIER, *m, python.exe,
                 python.version, t ? t : "import failed", python.exe, dir);
        Py_XDECREF(text);
        Py_XDECREF(type);
        Py_XDECREF(value);
        Py_XDECREF(tb);
        PyErr_Clear();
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
    if (!load_inner(why, sizeof why)) {
        say0(cb, name, "fmi2Instantiate: %s", why);
        return NULL;
    }
    PyGILState_STATE g = PyGILState_Ensure();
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
