/* front.h: what the parts of the FMU's C front share (docs/fmus.md, "The C front").
 *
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
 *   - in a self-contained build (TS_SELF_CONTAINED, tethersat/fmu/runtime.py), in a process
 *     without Python, starts the CPython the FMU carries in resources/runtime/ after checking
 *     every file of it, the machine's glibc and the libraries it needs (python.c); a runtime
 *     another of our FMUs started is shared, this FMU's own packages added to its path;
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
 *
 * The parts: python.c finds and starts CPython and looks up the API the front calls;
 * pythonfmu.c loads pythonfmu's library and forwards calls to it; instances.c keeps the
 * registries of instances and states, the state machine and the variables' rules, and writes
 * the messages; fmi2.c is the FMI 2.0 API. Standard C11 (-std=c11 -pedantic) and POSIX.
 */
#ifndef TETHERSAT_FRONT_H
#define TETHERSAT_FRONT_H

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
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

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

extern const char *const TYPE_NAME[];


/* --- Python, found at run time (python.c) ------------------------------------------------ */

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
/* PyStatus: public since 3.8, its layout unchanged since (Include/cpython/initconfig.h) */
typedef struct {
    int type_;
    const char *func;
    const char *err_msg;
    int exitcode;
} PyStatus;
#define PyBUF_WRITABLE 0x0001
#define PyBUF_FORMAT 0x0004
#define PyBUF_C_CONTIGUOUS 0x0038

#define PY_API(X) \
    X(int, Py_IsInitialized, (void)) \
    X(void, PyConfig_InitPythonConfig, (void *)) \
    X(PyStatus, PyConfig_SetBytesArgv, (void *, Py_ssize_t, char *const *)) \
    X(PyStatus, Py_InitializeFromConfig, (const void *)) \
    X(void, PyConfig_Clear, (void *)) \
    X(int, PyStatus_Exception, (PyStatus)) \
    X(const char *, Py_GetVersion, (void)) \
    X(void *, PyEval_SaveThread, (void)) \
    X(PyGILState_STATE, PyGILState_Ensure, (void)) \
    X(void, PyGILState_Release, (PyGILState_STATE)) \
    X(PyObject *, PyThreadState_GetDict, (void)) \
    X(void, Py_IncRef, (PyObject *)) \
    X(void, Py_DecRef, (PyObject *)) \
    X(void, PyErr_Clear, (void)) \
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
    X(PyObject *, PySys_GetObject, (const char *)) \
    X(PyObject *, PyUnicode_DecodeFSDefault, (const char *)) \
    X(int, PySequence_Contains, (PyObject *, PyObject *)) \
    X(int, PyList_Append, (PyObject *, PyObject *))

#define PY_FIELD(ret, name, args) ret (*name) args;
/* the functions looked up in the interpreter (python.c); the exception API by version: 3.12's
 * PyErr_GetRaisedException where there is one, else PyErr_Fetch (3.10, 3.11) */
typedef struct {
    PY_API(PY_FIELD)
    PyObject *None;
    PyObject *(*PyErr_GetRaisedException)(void);
    void (*PyErr_Fetch)(PyObject **, PyObject **, PyObject **);
} PythonApi;
#undef PY_FIELD
extern PythonApi py;

#define Py_XDECREF(o) do { PyObject *o_ = (PyObject *)(o); if (o_) py.Py_DecRef(o_); } while (0)
#define Py_CLEAR(o) do { PyObject *c_ = (PyObject *)(o); (o) = NULL; Py_XDECREF(c_); } while (0)
static inline PyObject *Py_NewRef(PyObject *o) { py.Py_IncRef(o); return o; }
#define PyGILState_Ensure() py.PyGILState_Ensure()
#define PyGILState_Release(g) py.PyGILState_Release(g)
#define PyThreadState_GetDict() py.PyThreadState_GetDict()
#define PyErr_Clear() py.PyErr_Clear()


/* --- pythonfmu's library (pythonfmu.c) --------------------------------------------------- */

typedef struct {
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
} Inner;
extern Inner inner;

/* --- instances, states and the state machine (instances.c) ------------------------------- */

typedef enum { S_INSTANTIATED, S_INIT, S_STEP, S_TERMINATED } Mode;
extern const char *const MODE_NAME[];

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
    PyGILState_STATE gil;  /* the GIL state of the call being forwarded (forward_begin) */
} Instance;

typedef struct State {
    struct State *next;
    fmi2FMUstate inner;
    Mode mode;
    double start, time;
} State;

extern pthread_mutex_t lock;
extern Instance *instances;
extern State *states;

#define UNLINK(head, type, item) do { \
        type **p_ = &(head); \
        while (*p_ && *p_ != (item)) p_ = &(*p_)->next; \
        if (*p_) *p_ = (item)->next; \
    } while (0)

#define MASK(m) (1u << (m))
#define M_ANY (MASK(S_INSTANTIATED) | MASK(S_INIT) | MASK(S_STEP) | MASK(S_TERMINATED))

typedef struct {
    int tried, ok;
    char why[4096];    /* why there is no Python, when there is none */
    char exe[4096];    /* the interpreter (sys.executable), for messages */
    char version[32];
    char prefix[4096]; /* sys.prefix: a tethersat runtime's folder holds runtime.txt */
    int started;       /* 0 the process had it, 1 this FMU started one found, 2 its own */
    int runtime;       /* it is a tethersat runtime, ours or another FMU's (prefix/runtime.txt) */
} PythonFound;
extern PythonFound python;

/* A forwarded call, the GIL held across it; any forwarded call may change the outputs, so the
 * mirror is stale until the slave rewrites it. Standard C: the comma operator orders the two
 * halves around the call, whose status forward_end reads. */
#define FORWARD(in, fn, call) forward_end((in), (fn), (forward_begin(in), (call)))
void forward_begin(Instance *in);
fmi2Status forward_end(Instance *in, const char *fn, fmi2Status st);
int exception_text(char *buf, size_t n);

int is_tuple(PyObject *o, Py_ssize_t n);
PyObject *pair(double a, const double *b);
int find_python(const char *res);
void add_own_packages(const char *res);
void which_python(char *buf, size_t n);
void release_py_state(void);
int load_inner(const char *res, char *why, size_t n);
PyObject *key(void);
void clear_report(void);
void drop_fast(Instance *in);
void take_fast(Instance *in);
fmi2Status take_report(Instance *in, const char *fn, fmi2Status st);
fmi2Status call_slave(Instance *in, const char *fn, PyObject *method, PyObject *a, PyObject *b);
void forward_begin(Instance *in);
fmi2Status forward_end(Instance *in, const char *fn, fmi2Status st);
Instance *find_instance(fmi2Component c);
State *find_state(fmi2FMUstate s);
const char *category(fmi2Status st);
void say(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name, int logging, fmi2Status st, const char *fmt, va_list ap);
fmi2Status fail(Instance *in, fmi2Status st, const char *fmt, ...);
const char *real_text(double v, char buf[40]);
const char *bound_text(double v, char buf[40]);
Instance *enter(fmi2Component c, const char *fn, unsigned allowed, fmi2Status *st);
const TsVar *var_of(fmi2ValueReference vr);
int from_mirror(const Instance *in, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]);
int repeats(const Instance *in, fmi2ValueReference vr, const fmi2Real *value);
void remember(Instance *in, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[], fmi2Status st);
void forget(Instance *in);
int check_refs(Instance *in, const char *fn, const fmi2ValueReference vr[], size_t nvr, const void *values, int type, fmi2Status *st);
int unchanged_fixed(Instance *in, const TsVar *v, int type, const void *value);
int check_settable(Instance *in, const char *fn, const TsVar *v, int type, const void *value, fmi2Status *st);
int check_range(Instance *in, const char *fn, const TsVar *v, double x, fmi2Status *st);

#endif
