/* Makes a pythonfmu FMU loadable by any host process, Python or not.
 *
 * 1. pythonfmu's binary leaves the Python C API undefined (upstream issue 202): a host that is
 *    not a Python process fails with "undefined symbol: _Py_NoneStruct". `tethersat build`
 *    links this shim against the builder's libpython and adds it as a NEEDED entry (rpath
 *    $ORIGIN) of the FMU binary, so loading the FMU loads libpython.
 * 2. numpy's and scipy's extension modules, loaded later by the interpreter, look Python
 *    symbols up in the global scope (issue 152): the constructor re-opens the already loaded
 *    libpython with RTLD_GLOBAL (RTLD_NOLOAD: never a second copy).
 * 3. In a host that is not Python, pythonfmu would start the interpreter and finalize it when
 *    the library goes away; scipy does not survive Py_Finalize when embedded (a double free in
 *    scipy._lib._uarray at exit). The constructor starts the interpreter itself (without signal
 *    handlers) and releases the GIL, so pythonfmu finds it running and never finalizes it: it
 *    lives until the process ends, as in most embedding hosts. In a Python host nothing of this
 *    happens: the interpreter is already there.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>

#ifndef TETHERSAT_LIBPYTHON
#error "build with -DTETHERSAT_LIBPYTHON=\"libpython3.X.so.1.0\""
#endif

/* The three functions of the stable C API used here (no Python headers needed). */
extern int Py_IsInitialized(void);
extern void Py_InitializeEx(int initsigs);
extern void *PyEval_SaveThread(void);

__attribute__((constructor)) static void tethersat_pyshim(void) {
    if (!dlopen(TETHERSAT_LIBPYTHON, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL))
        fprintf(stderr, "tethersat pyshim: %s not in the global scope: %s\n",
                TETHERSAT_LIBPYTHON, dlerror());
    if (!Py_IsInitialized()) {
        Py_InitializeEx(0);
        (void)PyEval_SaveThread();
    }
}
