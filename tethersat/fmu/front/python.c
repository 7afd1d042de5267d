/* python.c: the CPython the front runs in, found at run time and started through PyConfig.
 * Every function is looked up in that interpreter (PY_API in front.h), all of them in CPython's
 * stable ABI or its public initialization API, so one binary serves every CPython 3.10+. */
#include "front.h"
/* Whether o is a tuple of n items (no error left set either way). */
int is_tuple(PyObject *o, Py_ssize_t n) {
    Py_ssize_t k = o ? py.PyTuple_Size(o) : -1;
    if (k < 0) PyErr_Clear();
    return k == n;
}

/* (a, b), or (a, None) when b is NULL: a new reference, NULL when it could not be made */
PyObject *pair(double a, const double *b) {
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

PythonApi py;
PythonFound python;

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

/* PyConfig's first fields, the same in every CPython from 3.8 to 3.14 (Include/cpython/
 * initconfig.h): _config_init, isolated, use_environment, dev_mode, install_signal_handlers.
 * The rest of the struct is not read or written here; PYCONFIG_SIZE is room for any
 * version's (3.13's is under 600 bytes). */
enum { PYCONFIG_SIZE = 8192, PYCONFIG_INIT_PYTHON = 2 };
typedef struct {
    int config_init, isolated, use_environment, dev_mode, install_signal_handlers;
} PyConfigHead;

/* Start the interpreter by PyConfig (Py_InitializeFromConfig): the Python configuration, with
 * the environment read as python3 reads it, no signal handlers (the host keeps its own), and
 * argv[0] = the executable found, from which CPython derives the program name, sys.prefix and
 * a venv's pyvenv.cfg. 1, else 0 and the reason. */
static int start_python(const char *exe, char *why, size_t nwhy) {
    static _Alignas(max_align_t) unsigned char config[PYCONFIG_SIZE];
    PyConfigHead head;
    py.PyConfig_InitPythonConfig(config);
    memcpy(&head, config, sizeof head);
    if (head.config_init != PYCONFIG_INIT_PYTHON || head.isolated != 0
        || head.install_signal_handlers != 1) {   /* not the layout above: do not write to it */
        py.PyConfig_Clear(config);
        snprintf(why, nwhy, "the Python loaded (%s) has a PyConfig this FMU does not know",
                 py.Py_GetVersion());
        return 0;
    }
    head.install_signal_handlers = 0;
    memcpy(config, &head, sizeof head);
    char *argv[] = {(char *)(*exe ? exe : "python3"), NULL};
    PyStatus st = py.PyConfig_SetBytesArgv(config, 1, argv);
    if (!py.PyStatus_Exception(st)) st = py.Py_InitializeFromConfig(config);
    py.PyConfig_Clear(config);
    if (py.PyStatus_Exception(st)) {
        snprintf(why, nwhy, "%s could not start: %.200s%s%.1000s", *exe ? exe : "Python",
                 st.func ? st.func : "", st.func ? ": " : "",
                 st.err_msg ? st.err_msg : "no reason given");
        return 0;
    }
    return 1;
}

/* The text of the exception set now, cleared (the GIL held): 1 and the text in buf, or 0. By
 * PyErr_GetRaisedException where the Python has it (3.12+), else PyErr_Fetch (3.10, 3.11,
 * where it is the one way and not deprecated). */
int exception_text(char *buf, size_t n) {
    PyObject *type = NULL, *value = NULL, *tb = NULL;
    if (py.PyErr_GetRaisedException) value = py.PyErr_GetRaisedException();
    else py.PyErr_Fetch(&type, &value, &tb);
    PyObject *text = value ? py.PyObject_Str(value) : NULL;
    const char *t = text ? py.PyUnicode_AsUTF8AndSize(text, NULL) : NULL;
    if (t) snprintf(buf, n, "%s", t);
    Py_XDECREF(text);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
    PyErr_Clear();
    return t != NULL;
}

/* "2.34" against "2.17": <0, 0, >0 as a is older, the same, newer (numbers, not text) */
static int version_cmp(const char *a, const char *b) {
    while (*a || *b) {
        long x = strtol(a, (char **)&a, 10), y = strtol(b, (char **)&b, 10);
        if (x != y) return x < y ? -1 : 1;
        if (*a == '.') a++;
        if (*b == '.') b++;
        if ((*a && !isdigit((unsigned char)*a)) || (*b && !isdigit((unsigned char)*b))) break;
    }
    return 0;
}

/* The runtime a self-contained FMU carries (resources/runtime/, tethersat/fmu/runtime.py),
 * checked before anything of it is loaded: every file there with its size, this machine's
 * glibc against the oldest the runtime runs on; its libraries beyond glibc preloaded where the
 * machine has none of that name. 1 with its libpython and program name, else 0 and what is
 * missing. */
static int runtime_ready(const char *res, char *lib, char *exe, char *version, char *why,
                         size_t nwhy) {
    char path[4200], line[4400], rel[4096], name[256], glibc[32] = "";
    snprintf(path, sizeof path, "%s/%s/runtime.txt", res, TS_RUNTIME);
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(why, nwhy, "the resources folder is damaged: %.4000s is missing (unzip the "
                 "whole FMU again)", path);
        return 0;
    }
    long files = 0;
    int ok = 1;
    while (ok && fgets(line, sizeof line, f)) {
        long size;
        line[strcspn(line, "\r\n")] = 0;
        if (sscanf(line, "file %4095s %ld", rel, &size) == 2) {
            struct stat st;
            snprintf(path, sizeof path, "%s/%s/%s", res, TS_RUNTIME, rel);
            files++;
            if (stat(path, &st)) {
                snprintf(why, nwhy, "the resources folder is damaged: %s/%.3000s is missing "
                         "(unzip the whole FMU again)", TS_RUNTIME, rel);
                ok = 0;
            } else if (st.st_size != size) {
                snprintf(why, nwhy, "the resources folder is damaged: %s/%.3000s has %lld "
                         "bytes, not %ld (unzip the whole FMU again)", TS_RUNTIME, rel,
                         (long long)st.st_size, size);
                ok = 0;
            }
        } else if (sscanf(line, "python %31s", version) == 1) {
        } else if (sscanf(line, "libpython %4095s", rel) == 1) {
            snprintf(lib, 4096, "%.2000s/%s/%.2000s", res, TS_RUNTIME, rel);
        } else if (sscanf(line, "program %255s", name) == 1) {
            snprintf(exe, 4096, "%.2000s/%s/%s", res, TS_RUNTIME, name);
        } else if (sscanf(line, "glibc %31s", glibc) == 1) {
            const char *(*libc_version)(void);
            *(void **)&libc_version = dlsym(RTLD_DEFAULT, "gnu_get_libc_version");
            const char *have = libc_version ? libc_version() : NULL;
            if (!have || version_cmp(have, glibc) < 0) {
                snprintf(why, nwhy, "the Python this FMU carries needs glibc %s or newer, and "
                         "this machine has %s%s: run the FMU on a newer Linux, or use its "
                         "plain build with a Python of the machine's own", glibc,
                         have ? "glibc " : "a C library that is not glibc", have ? have : "");
                ok = 0;
            }
        }
    }
    fclose(f);
    if (ok && (!*lib || !*exe || !*version || !*glibc || !files)) {
        snprintf(why, nwhy, "the resources folder is damaged: %s/runtime.txt is incomplete "
                 "(unzip the whole FMU again)", TS_RUNTIME);
        ok = 0;
    }
    /* preloaded only after every file checked: nothing is loaded from a damaged folder */
    f = ok ? fopen((snprintf(path, sizeof path, "%s/%s/runtime.txt", res, TS_RUNTIME), path), "r")
           : NULL;
    while (ok && f && fgets(line, sizeof line, f)) {
        if (sscanf(line, "preload %4095s %255s", rel, name) != 2) continue;
        if (dlopen(name, RTLD_NOW | RTLD_GLOBAL)) continue;   /* the machine's own */
        snprintf(path, sizeof path, "%s/%s/%s", res, TS_RUNTIME, rel);
        if (!dlopen(path, RTLD_NOW | RTLD_GLOBAL)) {
            snprintf(why, nwhy, "cannot load the bundled %s: %.2000s", name, dlerror());
            ok = 0;
        }
    }
    if (f) fclose(f);
    return ok;
}

/* The interpreter in this process, or one found, loaded and started: 1, else 0 and the reason
 * in python.why. For a self-contained FMU in a process without Python, the Python it carries
 * in resources folder res. Called once, under the lock. */
int find_python(const char *res) {
    char *why = python.why;
    size_t nwhy = sizeof python.why;
    void *h = RTLD_DEFAULT;
    char lib[4096] = "", exe[4096] = "", version[32] = "";
    if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized") && TS_SELF_CONTAINED) {
        if (!runtime_ready(res, lib, exe, version, why, nwhy)) return 0;
        if (!(h = dlopen(lib, RTLD_NOW | RTLD_GLOBAL))) {
            snprintf(why, nwhy, "cannot load the Python this FMU carries (%s): %s", lib,
                     dlerror());
            return 0;
        }
        python.started = 2;
    } else if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) {   /* no Python in this process */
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
        python.started = 1;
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
    *(void **)&py.PyErr_GetRaisedException = dlsym(h, "PyErr_GetRaisedException");
    *(void **)&py.PyErr_Fetch = dlsym(h, "PyErr_Fetch");
    if (!py.PyErr_GetRaisedException && !py.PyErr_Fetch) {
        snprintf(why, nwhy, "the Python loaded has neither PyErr_GetRaisedException nor "
                 "PyErr_Fetch: not a CPython");
        return 0;
    }
    if (!py.Py_IsInitialized()) {
        if (!start_python(exe, why, nwhy)) return 0;
        (void)py.PyEval_SaveThread();
    }
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *prefix = py.PySys_GetObject("prefix");   /* borrowed */
    const char *p = prefix ? py.PyUnicode_AsUTF8AndSize(prefix, NULL) : NULL;
    snprintf(python.prefix, sizeof python.prefix, "%s", p ? p : "");
    char marker[4200];   /* a tethersat runtime (ours or another FMU's) holds its manifest */
    snprintf(marker, sizeof marker, "%s/runtime.txt", python.prefix);
    python.runtime = *python.prefix && !access(marker, R_OK);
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

/* A self-contained FMU in a tethersat runtime that another FMU started: its own packages
 * (pymsis for the Atmosphere) on the path after that runtime's, when both carry the same
 * CPython minor version; in any other Python nothing changes (the front's import check then
 * names what is missing). The GIL held. */
void add_own_packages(const char *res) {
    char path[4200], line[4400], site[4096] = "", version[32] = "";
    int have_major, have_minor, our_major, our_minor;
    if (!TS_SELF_CONTAINED || !python.runtime) return;   /* the host's Python: as it is */
    snprintf(path, sizeof path, "%s/%s/runtime.txt", res, TS_RUNTIME);
    FILE *f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f)) {
        sscanf(line, "python %31s", version);
        sscanf(line, "site %4095s", site);
    }
    if (f) fclose(f);
    if (!*site || sscanf(version, "%d.%d", &our_major, &our_minor) != 2
        || sscanf(python.version, "%d.%d", &have_major, &have_minor) != 2
        || our_major != have_major || our_minor != have_minor)
        return;
    snprintf(path, sizeof path, "%s/%s/%s", res, TS_RUNTIME, site);
    PyObject *sys_path = py.PySys_GetObject("path");   /* borrowed */
    PyObject *entry = py.PyUnicode_DecodeFSDefault(path);
    if (sys_path && entry && py.PySequence_Contains(sys_path, entry) == 0)
        py.PyList_Append(sys_path, entry);
    Py_XDECREF(entry);
    PyErr_Clear();
}

/* Which Python the FMU runs in, for the log. */
void which_python(char *buf, size_t n) {
    if (python.started == 2)
        snprintf(buf, n, "the CPython %s this FMU carries (%s), started by this FMU",
                 python.version, python.prefix);
    else if (python.started == 1)
        snprintf(buf, n, "CPython %s at %s, found and started by this FMU", python.version,
                 python.exe);
    else if (python.runtime)
        snprintf(buf, n, "the CPython %s that another self-contained FMU carries (%s), "
                 "started by it", python.version, python.prefix);
    else
        snprintf(buf, n, "the host's own CPython %s (%s)", python.version, python.exe);
}
