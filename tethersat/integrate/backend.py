"""The one backend rule: which code runs the kernel's source (tethersat.model.kernel), decided once.

``TETHERSAT_KERNEL`` is read once, when this module is imported, and resolved once per
process, on the first call that needs the kernel (``resolve``), from what this machine has,
never from what the process did before:

- ``auto`` (the default): the module `tethersat build` compiled ahead of time for these
  sources and this interpreter (the one a self-contained FMU carries, ``bundled_aot_path``,
  else ``aot_path``: 0.8 MB, no numba in the process); else numba's
  just-in-time compile of the same source (cached on disk in the user's cache folder); else,
  where neither works here, the source run as Python, with the reason (``Backend.reason``).
- ``compiled``: the same, but an error where neither compiled kind loads.
- ``jit``: numba's just-in-time compile only, never the ahead-of-time module.
- ``python``: the kernel's source run as Python.

Every path takes its functions from ``functions``: simulate, the batch, the equilibrium search,
Floquet and the TetherSat FMU. A density model the compiled kernel has no form for
(``kernel.supports``: NRLMSIS evaluated point by point, a user's model) runs on the Python
functions of the same source, with the model's own ``delta``. ``parallel`` gives a function
compiled for all cores (numba's parallel compile) for many points: the same bits, point by
point. This module is the only one that knows numba.
"""

from __future__ import annotations

import hashlib
import os
import types
from dataclasses import dataclass
from importlib.machinery import EXTENSION_SUFFIXES
from importlib.util import find_spec, module_from_spec, spec_from_file_location
from pathlib import Path

import numpy as np

from ..errors import ParameterError, SimulationError
from ..model import frame, kernel

CHOICES = ("auto", "compiled", "jit", "python")
REQUESTED = os.environ.get("TETHERSAT_KERNEL", "auto").strip().lower() or "auto"
AOT_MODULE = "_tethersat_kernel"
PARALLEL_POINTS = 1000  # points above which the equilibrium search runs on all cores
# the sources the compiled code is made of: their hash names its cache (``cache_folder``)
SOURCES = (kernel.__file__, frame.__file__, __file__)


@dataclass(frozen=True)
class Backend:
    """The resolved backend of this process.

    Attributes:
        name: "aot" (the ahead-of-time module), "jit" (numba's compile) or "python".
        reason: why it is not the first choice of the rule, "" when it is.
    """

    name: str
    reason: str = ""

    @property
    def compiled(self) -> bool:
        """Whether the kernel runs compiled."""
        return self.name != "python"


def check() -> str:
    """TETHERSAT_KERNEL as given, checked (the CLI checks it before anything is written).

    Returns:
        str: one of CHOICES.

    Raises:
        ParameterError: naming TETHERSAT_KERNEL when it is none of CHOICES.
    """
    if REQUESTED not in CHOICES:
        raise ParameterError(
            f"TETHERSAT_KERNEL must be one of {', '.join(CHOICES)}, got {REQUESTED!r}",
            name="TETHERSAT_KERNEL",
        )
    return REQUESTED


def resolve() -> Backend:
    """The backend of this process, resolved on the first call by the rule above, the same
    whatever ran before.

    Returns:
        Backend: its name and, where the rule fell back, the reason.

    Raises:
        SimulationError: TETHERSAT_KERNEL=compiled or jit where no compiled kernel loads.
    """
    global _resolved
    if _resolved is None:
        _resolved = _resolve(check())
    if isinstance(_resolved, SimulationError):
        raise _resolved
    return _resolved


def _resolve(choice: str) -> Backend | SimulationError:
    if choice == "python":
        return Backend("python", "TETHERSAT_KERNEL=python")
    why = []
    if choice != "jit":
        found = _ahead_of_time()
        if isinstance(found, dict):
            _COMPILED_NS.__dict__.update(found)
            return Backend("aot")
        why.append(found)
    ns = _jit()
    if isinstance(ns, dict):
        _COMPILED_NS.__dict__.update({name: ns[name] for name in kernel.PUBLIC})
        return Backend("jit", "; ".join(why))
    why.append(ns)
    if choice in ("compiled", "jit"):
        return SimulationError(
            f"TETHERSAT_KERNEL={choice}, but the compiled kernel cannot load here "
            f"({'; '.join(why)}): install numba, or set TETHERSAT_KERNEL=python or auto"
        )
    return Backend("python", "; ".join(why))


def functions(model=None, compiled: bool | None = None) -> types.SimpleNamespace:
    """The kernel's public functions (kernel.PUBLIC) for a run in a density model.

    Args:
        model: the density model the run reads (None: no air, or one held from outside).
        compiled: False for the Python functions whatever the rule says; None or True for
            the rule's.

    Returns:
        types.SimpleNamespace: the functions by name, and ``compiled`` (bool): whether they
        are compiled ones (not where the model has no compiled form).
    """
    if compiled is not False and kernel.supports(model) and resolve().compiled:
        return _COMPILED_NS
    return _PYTHON_NS


def parallel(name: str, model=None):
    """A public function on all cores, for many points (a sweep's batch, a map's equilibria):
    the same bits as ``functions()``'s, point by point.

    Args:
        name: one of kernel.PARALLEL.
        model: the density model, as for ``functions``.

    Returns:
        The function: numba's parallel compile where the kernel runs compiled (numba is then
        imported, also beside the serial ahead-of-time module), else the rule's one.
    """
    if kernel.supports(model) and resolve().compiled:
        ns = _jit()
        if isinstance(ns, dict):
            return ns[f"{name}_parallel"]
    return getattr(functions(model), name)


# --- the Python backend: the kernel's own functions, run as Python ----------------------------
# It reads its state, coefficients, atmosphere parameters and reels from lists: Python's
# floats, not numpy's scalars (three times faster, the same bits). The kernel's argument names
# say which: those it reads as floats go as lists, and of those the ones it writes come back.
AS_LISTS = frozenset(("s", "k", "K", "air", "reel", "reels", "orb", "op", "row", "rates",
                      "states", "state_rows", "l_s", "t", "lam"))  # fmt: skip
WRITTEN = frozenset(("s", "reel", "reels", "row", "states"))


def _with_lists(f):
    """f called on lists where its arguments are named in AS_LISTS, those in WRITTEN copied
    back into the arrays given."""
    names = f.__code__.co_varnames[: f.__code__.co_argcount]
    lists = tuple(j for j, n in enumerate(names) if n in AS_LISTS)
    written = tuple(j for j, n in enumerate(names) if n in WRITTEN)

    def call(*given):
        args = list(given)
        for j in lists:
            if isinstance(args[j], np.ndarray):
                args[j] = args[j].tolist()
        out = f(*args)
        for j in written:
            given[j][...] = args[j]
        return out

    call.__wrapped__ = f  # type: ignore[attr-defined]
    return call


def _python_functions() -> types.SimpleNamespace:
    fs = {name: _with_lists(getattr(kernel, name)) for name in kernel.PUBLIC}
    return types.SimpleNamespace(compiled=False, **fs)


# --- the compiled backends -------------------------------------------------------------------
def aot_path() -> str:
    """Where `tethersat build` puts the ahead-of-time module of these sources for this
    interpreter.

    Returns:
        str: in the kernel's cache folder (``cache_folder``), ``aot_name()``.
    """
    return os.path.join(cache_folder(), aot_name())


def aot_name() -> str:
    """The module's path below its folder: a subfolder per numpy major version (the module is
    built against numpy's C API), named with this interpreter's extension suffix
    (cpython-311-x86_64-linux-gnu), so another Python never finds it."""
    return os.path.join(
        f"aot-numpy{np.__version__.partition('.')[0]}", AOT_MODULE + EXTENSION_SUFFIXES[0]
    )


def bundled_aot_path() -> str:
    """Where a self-contained FMU carries the module: beside this file (``aot_name()``)."""
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), aot_name())


def cache_folder() -> str:
    """numba's cache for this kernel.

    Returns:
        str: the user's cache folder (XDG_CACHE_HOME or ~/.cache), a subfolder named by the
        SHA-256 of the sources the compiled code is made of (SOURCES): every copy of the same
        sources (the installed package, each extraction of an FMU) shares it, and a changed
        source gets a new one.
    """
    digest = hashlib.sha256()
    for path in SOURCES:
        digest.update(Path(path).read_bytes())
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(root, "tethersat", "numba", f"kernel-{digest.hexdigest()[:20]}")


def _ahead_of_time() -> dict | str:
    """PUBLIC from the ahead-of-time module (``aot_path``), or why not: none built for this
    interpreter, or it does not import (built for another numpy, a damaged file)."""
    path = bundled_aot_path()  # a self-contained FMU's, else the cache's
    if not os.path.isfile(path):
        path = aot_path()
    if not os.path.isfile(path):
        return "no ahead-of-time kernel built for these sources (`tethersat build` makes it)"
    try:
        spec = spec_from_file_location(AOT_MODULE, path)
        if spec is None or spec.loader is None:
            return f"the ahead-of-time kernel {path} does not load"
        mod = module_from_spec(spec)
        spec.loader.exec_module(mod)
        return {name: getattr(mod, name) for name in kernel.PUBLIC}
    except Exception as exc:  # numba's JIT then, or the Python functions
        return f"the ahead-of-time kernel {path} does not import ({exc})"


def _register_locator(folder: str) -> None:
    """numba's cache for the kernel's functions (and frame's inlined ones) in ``folder`` (a
    subfolder per package) rather than next to the source: numba looks for a cache through
    its list of locator classes, and this one goes first (numba.core.caching, stable since
    numba 0.47; where it cannot be registered, numba caches next to the source as before)."""
    from numba.core import caching  # deferred: numba's, as above

    ours = {os.path.abspath(kernel.__file__), os.path.abspath(frame.__file__)}

    class _Locator(caching._CacheLocator):
        def __init__(self, py_func, py_file):
            self._lineno = py_func.__code__.co_firstlineno
            self._file = os.path.basename(py_file)
            # one subfolder per package: the cached code names its module (tethersat, or an
            # FMU's private copy, the same in each of its extractions)
            self._path = os.path.join(folder, py_func.__module__.partition(".")[0])

        def get_cache_path(self):
            return self._path

        def get_source_stamp(self):
            return os.path.basename(folder)  # the sources' hash names the folder

        def get_disambiguator(self):
            return f"{self._file}-{self._lineno}"

        @classmethod
        def from_function(cls, py_func, py_file):
            return cls(py_func, py_file) if os.path.abspath(py_file) in ours else None

    # first in numba's list; each copy's locator (the installed package's, an FMU's) claims
    # only its own files, so the others stay
    impl = caching.CacheImpl
    impl._locator_classes = [_Locator, *impl._locator_classes]


def _jit() -> dict | str:
    """numba's compile of the kernel, once per process: a namespace of its own (a copy of
    the kernel's, the functions rebound to it), PUBLIC and ``<name>_parallel``; or why not.
    Cached on disk; uncached where numba finds no folder for its cache (an FMU's copy whose
    extraction folder a host removed and loaded again from another)."""
    global _jitted
    if _jitted is None and find_spec("numba") is None:
        _jitted = "numba is not installed"
    for cache in (True, False):
        if _jitted is not None:
            break
        try:
            ns = jit_namespace(cache)
            zeros = np.zeros(len(kernel.Coefficients._fields))
            ns["rk4_point"](0.0, np.zeros(6), 0.0, 0, zeros, kernel.HELD, np.zeros(4),
                            kernel._EMPTY, kernel.NO_REEL.copy())  # fmt: skip
            _jitted = ns
        except Exception as exc:  # numba unusable here, or its cache: uncached, then none
            if not cache:
                _jitted = f"numba failed to compile the kernel ({exc})"
    return _jitted if _jitted is not None else "numba failed to compile the kernel"


def _no_model(h, model):
    """kernel._model_delta in the compiled kernel, which never runs a model of its own."""
    return 0.0, False


def _zeros(m):
    """kernel._floats in the compiled kernel: an array, not a list."""
    return np.zeros(m)


def _rows(m):
    """kernel._work in the compiled kernel: one array (6, m)."""
    return np.zeros((6, m))


def jit_namespace(cache: bool) -> dict:
    """numba's compile of the kernel's source (tethersat.integrate.aot builds the module from it).

    Args:
        cache: whether numba caches the compiled code on disk (``cache_folder``).

    Returns:
        dict: the namespace, PUBLIC compiled (numba dispatchers), ``<name>_parallel`` for
        PARALLEL, and the inlined helpers.
    """
    import numba  # deferred: 0.3 s and ~130 MB, and the other backends run without it

    global _located
    if cache and not _located:
        try:
            _register_locator(cache_folder())
            _located = True
        except Exception:  # an older numba: its own cache next to the source
            pass

    # error_model numpy: no zero-division checks; inline: one function per RK4 step for LLVM
    # (measured 472 -> 325 ns per step, the C limit 280)
    jit = numba.njit(cache=cache, nogil=True, error_model="numpy")
    inline = numba.njit(cache=cache, nogil=True, error_model="numpy", inline="always")
    parallel = numba.njit(cache=cache, nogil=True, parallel=True, error_model="numpy")
    ns = dict(vars(kernel))

    def own(name):  # the Python function, its globals this namespace
        f = vars(kernel)[name]
        return types.FunctionType(f.__code__, ns, f.__name__, f.__defaults__, f.__closure__)

    ns.update({name: inline(vars(kernel)[name]) for name in kernel.FRAME})
    # a density model of its own never reaches the compiled kernel (``functions``): a stub;
    # the RK4's scratch floats are arrays, not lists
    ns.update(
        _prange=numba.prange,
        _model_delta=inline(_no_model),
        _floats=inline(_zeros),
        _work=inline(_rows),
    )
    ns.update({name: inline(own(name)) for name in kernel.INLINED})
    ns.update({name: jit(own(name)) for name in ("_rk4_one", "_rk4_steps", *kernel.PUBLIC)})
    ns.update({f"{name}_parallel": parallel(own(name)) for name in kernel.PARALLEL})
    return ns


_resolved: Backend | SimulationError | None = None
_jitted: dict | str | None = None
_located = False  # the kernel's cache locator is registered with numba
_COMPILED_NS = types.SimpleNamespace(compiled=True)  # filled by ``resolve``
_PYTHON_NS = _python_functions()
