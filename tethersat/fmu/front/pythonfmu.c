/* pythonfmu.c: pythonfmu's export library beside the front's binary, loaded once, and the calls
 * forwarded to it with the GIL held, the slave's report and its mirror of the outputs read. */
#include "front.h"

Inner inner;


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
void release_py_state(void) {
    if (inner.lib && inner.finalize) inner.finalize();
}

/* pythonfmu's library beside this one; NULL and the reason in *why when it cannot be loaded */
int load_inner(const char *res, char *why, size_t n) {
    pthread_mutex_lock(&lock);
    if (!python.tried) {
        python.tried = 1;
        python.ok = find_python(res);
    }
    int ok = inner.lib != NULL;
    if (!python.ok && TS_SELF_CONTAINED) {
        snprintf(why, n, "%s cannot start the Python it carries: %s", TS_MODEL_IDENTIFIER,
                 python.why);
    } else if (!python.ok) {
        snprintf(why, n, "%s runs in CPython 3.%d or newer and found none: %s. Install one "
                 "(with resources/requirements.txt), or set TETHERSAT_PYTHON to its python "
                 "executable (see the FMU's documentation, \"Receiving these FMUs\")",
                 TS_MODEL_IDENTIFIER, TS_PY_MIN_MINOR, python.why);
    } else if (!ok) {
        Dl_info info;
        char path[4096];
        if (!dladdr(&inner, &info) || !info.dli_fname) {   /* an object of this binary */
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
#define SYM(f) if (!(*(void **)&inner.f = dlsym(lib, "fmi2" #f))) { \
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
/* Forwarding: the GIL held across the call, the slave's report read after it               */

static const char REPORT_KEY[] = "tethersat.fmu.report";
static PyObject *report_key; /* interned once, under the GIL: no string built per call */

PyObject *key(void) {
    if (!report_key) report_key = py.PyUnicode_InternFromString(REPORT_KEY);
    return report_key;
}

void clear_report(void) {
    PyObject *d = PyThreadState_GetDict();
    if (d && key() && py.PyDict_GetItem(d, report_key)) py.PyDict_DelItem(d, report_key);
    PyErr_Clear();
}

static const char FAST_KEY[] = "tethersat.fmu.fast";
static PyObject *fast_key;

void drop_fast(Instance *in) {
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
void take_fast(Instance *in) {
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

fmi2Status take_report(Instance *in, const char *fn, fmi2Status st) {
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
fmi2Status call_slave(Instance *in, const char *fn, PyObject *method, PyObject *a,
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

/* FORWARD's two halves (front.h): the GIL taken and the mirror marked stale before the call,
 * the slave's report read and the GIL released after it. */
void forward_begin(Instance *in) {
    in->gil = PyGILState_Ensure();
    clear_report();
    if (in->mirror) in->mirror[0] = 0.0;
}

fmi2Status forward_end(Instance *in, const char *fn, fmi2Status st) {
    st = take_report(in, fn, st);
    PyGILState_Release(in->gil);
    return st;
}

