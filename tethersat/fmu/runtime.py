"""The Python runtime a self-contained FMU carries (`tethersat build --self-contained`).

Under ``resources/runtime/`` (docs/receiving.md, "A self-contained build"):

* ``lib/libpython3.X.so.1.0``: the builder's CPython shared library, stripped of its symbols
  for debugging;
* ``lib/python3.X/``: the standard library modules the import closure of every FMU's slave
  script reaches (found by ``modulefinder``, imports inside functions included: one set for
  all, since the first FMU loaded starts the interpreter for the others), as sourceless
  bytecode, and the extension modules among them in ``lib-dynload/``;
* ``lib/python3.X/site-packages/``: numpy (and pymsis for the Atmosphere): the packages the
  FMU's requirements name (``build.required_modules``), without their tests, headers and
  build tools, with the libraries their wheels carry (``numpy.libs``);
* ``lib/``: the system libraries those need beyond glibc (libffi for ctypes, zlib, the C++
  runtime of pythonfmu's library), used only where the machine lacks them;
* ``python3._pth``: the interpreter's whole ``sys.path`` (CPython 3.11+ reads it beside the
  program name the front gives it, and it implies isolated mode: no PYTHON* variable, no
  user site, no ``site`` import); on 3.10 the same folders are found by their landmark;
* ``runtime.txt``: what the front checks before it loads anything: the CPython version, the
  oldest glibc the bundled binaries need, the libraries to preload and every file's size.

An extension module that needs a system library that is not bundled (OpenSSL, bz2, lzma,
uuid, readline, ...) is left out; the standard modules that import it fall back (hashlib to
its built-in hashes) or are not on the FMUs' path. The licences of everything bundled go to
``documentation/licenses/``.
"""

from __future__ import annotations

import functools
import importlib.metadata
import importlib.util
import modulefinder
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import BuildError
from ..integrate import aot, backend

RUNTIME = "resources/runtime"
MANIFEST = "runtime.txt"
PTH = "python3._pth"  # beside the program name the front gives the interpreter
PROGRAM = "python3"  # that name: no file of it exists, CPython derives its paths from it
# what the import closure reaches but no FMU runs: scipy only in SplineTable.of_profile
# (NRLMSIS tabulated, the command line's) and the analyses' root finders; numba's compiler
# only where no compiled kernel is bundled (here it is); numpy's test helpers and build tools,
# and what only they, the interactive help or the debugger import
NOT_AT_RUN_TIME = (
    "scipy",
    "numba",
    "llvmlite",
    "setuptools",
    "pytest",
    "numpy.testing",
    "numpy.f2py",
    "numpy.distutils",
    "numpy._pyinstaller",
    "numpy.conftest",
    "numpy.typing",
    "unittest",
    "doctest",
    "pdb",
    "pydoc",
    "pydoc_data",
    "tkinter",
    "turtle",
    "idlelib",
    "lib2to3",
    "test",
    "_testcapi",
    "ensurepip",
    "distutils",
)
_PRUNED_DIRS = {
    "tests",
    "testing",
    "f2py",
    "_pyinstaller",
    "include",
    "__pycache__",
    "distutils",
    "_examples",
}
_PRUNED_SUFFIXES = (".pyi", ".pxd", ".h", ".c", ".pyx", ".a", ".lib")
# glibc's own libraries: the receiver's (the front checks its version); all else is bundled
GLIBC_LIBS = {
    "linux-vdso.so.1",
    "ld-linux-x86-64.so.2",
    "libc.so.6",
    "libm.so.6",
    "libmvec.so.1",
    "libdl.so.2",
    "libpthread.so.0",
    "librt.so.1",
    "libutil.so.1",
}
# system libraries bundled when an object needs them; an extension module that needs any other
# one is left out (module docstring)
BUNDLED_LIBS = ("libgcc_s.so.1", "libstdc++.so.6", "libffi.so.8", "libz.so.1")
LICENSE_NAMES = re.compile(r"(LICEN[CS]E|COPYING|NOTICE)", re.I)


@dataclass(frozen=True)
class Bundle:
    """A self-contained FMU's runtime.

    Attributes:
        entries: the runtime's files by their names in the FMU (resources/runtime/...).
        licences: the licences of what it carries, by file name (documentation/licenses/).
        python: the CPython version carried (3.11.7).
        packages: the site-packages distributions carried, as "name version".
        glibc: the oldest glibc the carried binaries run on (2.36).
    """

    entries: dict[str, bytes]
    licences: dict[str, bytes]
    python: str
    packages: tuple[str, ...]
    glibc: str

    @property
    def what(self) -> str:
        """CPython 3.11.7 and numpy 2.4.6 (what the model description says it carries)."""
        return f"CPython {self.python}" + "".join(f" and {p}" for p in self.packages)


def interpreter() -> dict[str, Path | str]:
    """The builder's CPython: its version, shared library, standard library and lib-dynload.

    Raises:
        BuildError: when it has no shared library (built without --enable-shared).
    """
    v = sys.version_info
    name = sysconfig.get_config_var("INSTSONAME") or f"libpython{v[0]}.{v[1]}.so.1.0"
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    dirs = [libdir, os.path.join(libdir, sysconfig.get_config_var("MULTIARCH") or "")]
    libs = [Path(d, name) for d in dirs if Path(d, name).is_file()]
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not libs:
        raise BuildError(
            f"--self-contained bundles the builder's CPython shared library, and {sys.executable} "
            "has none: build with a CPython that has one (Debian's python3 with libpython3.X, "
            "or pyenv with PYTHON_CONFIGURE_OPTS=--enable-shared)"
        )
    stdlib = Path(sysconfig.get_paths()["stdlib"])
    dynload = Path(sysconfig.get_config_var("DESTSHARED") or stdlib / "lib-dynload")
    return {
        "version": f"{v[0]}.{v[1]}.{v[2]}",
        "xy": f"{v[0]}.{v[1]}",
        "libpython": libs[0].resolve(),
        "stdlib": stdlib,
        "dynload": dynload,
    }


@functools.cache
def _needed(path: Path) -> dict[str, str]:
    """The shared libraries an object needs, by name, with where this machine finds them."""
    r = subprocess.run(["ldd", str(path)], capture_output=True, text=True)
    out = {}
    for line in r.stdout.splitlines():
        m = re.match(r"\s*(\S+)(?:\s+=>\s+(\S+))?", line)
        if m and not m.group(1).startswith("statically"):
            out[Path(m.group(1)).name] = m.group(2) or m.group(1)
    return out


def _foreign(path: Path, own_dirs: tuple[Path, ...]) -> set[str]:
    """What an object needs beyond glibc, the bundled libraries and its wheel's own."""
    return {
        n
        for n, where in _needed(path).items()
        if n not in GLIBC_LIBS
        and n not in BUNDLED_LIBS
        and not any(str(where).startswith(str(d)) for d in own_dirs)
    }


@functools.lru_cache(maxsize=4)
def closure(scripts: tuple[Path, ...], path: tuple[str, ...]) -> tuple[modulefinder.Module, ...]:
    """The modules the slave scripts reach (every FMU's: the first self-contained FMU in a
    process starts the interpreter that the others share), imports inside functions
    included, on the import path ``path`` before this interpreter's."""
    finder = modulefinder.ModuleFinder(path=[*path, *sys.path], excludes=list(NOT_AT_RUN_TIME))
    for script in scripts:
        finder.run_script(str(script))
    return tuple(finder.modules.values())


def _stdlib_files(
    mods: tuple[modulefinder.Module, ...], info: dict
) -> tuple[list[Path], list[Path]]:
    """The standard library's sources and extension modules among ``mods``, and the packages
    on the way (with every ``encodings`` codec: the interpreter picks one at start)."""
    stdlib, dynload = Path(info["stdlib"]).resolve(), Path(info["dynload"]).resolve()
    site = {
        Path(p).resolve()
        for p in (sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"])
    }
    sources, extensions = set(), set()
    for m in mods:
        file = getattr(m, "__file__", None)  # none for a built-in module
        f = Path(file).resolve() if file else None
        if f is None or any(s in f.parents for s in site):
            continue
        if f.suffix == ".so" and f.parent == dynload:
            extensions.add(f)
        elif f.suffix == ".py" and stdlib in f.parents:
            sources.add(f)
            for parent in f.relative_to(stdlib).parents:
                init = stdlib / parent / "__init__.py"
                if parent != Path(".") and init.is_file():
                    sources.add(init)
    sources |= set((stdlib / "encodings").glob("*.py"))
    return sorted(sources), sorted(extensions)


def _package_files(pkg: str) -> tuple[Path, list[Path], list[Path]]:
    """A site-packages package's folder, its files without tests and build tools, and the
    folders of the libraries its wheel carries (``<dist>.libs``)."""
    spec = importlib.util.find_spec(pkg)
    if spec is None or not spec.submodule_search_locations:
        raise BuildError(f"--self-contained bundles {pkg}, which is not installed here")
    root = Path(list(spec.submodule_search_locations)[0]).resolve()
    files = []
    for f in sorted(root.rglob("*")):
        rel = f.relative_to(root)
        if f.is_dir() or set(rel.parts[:-1]) & _PRUNED_DIRS or f.suffix in _PRUNED_SUFFIXES:
            continue
        if f.name.startswith("conftest") or f.suffix == ".pyc":
            continue
        files.append(f)
    libs = [d for d in root.parent.glob(f"{pkg}.libs") if d.is_dir()]
    return root, files, libs


def _licences(pkg: str) -> dict[str, bytes]:
    """A distribution's licence files (its wheel's own and those of the libraries it carries)."""
    dist = importlib.metadata.distribution(pkg)
    out = {}
    for f in dist.files or []:
        if LICENSE_NAMES.search(Path(str(f)).name) and ".dist-info" in str(f):
            out[f"{pkg}-{Path(str(f)).name}"] = Path(str(dist.locate_file(f))).read_bytes()
    if not out:
        raise BuildError(f"{pkg} {dist.version} has no licence file to bundle with it")
    return out


def _system_licence(path: Path) -> tuple[str, bytes]:
    """The licence of a system library bundled: its Debian package's copyright file (the
    package found by dpkg, under either spelling of a merged /usr)."""
    real = str(path.resolve())
    spellings = [real, real[4:] if real.startswith("/usr/") else "/usr" + real]
    for p in spellings:
        r = (
            subprocess.run(["dpkg", "-S", p], capture_output=True, text=True)
            if shutil.which("dpkg")
            else None
        )
        if r is not None and r.returncode == 0:
            pkg = r.stdout.split(":", 1)[0].strip()
            copyright_file = Path("/usr/share/doc", pkg, "copyright")
            if copyright_file.is_file():
                return f"{pkg}-copyright.txt", copyright_file.read_bytes()
    raise BuildError(
        f"--self-contained bundles {path.name} ({real}) and cannot find its licence: on a "
        "Debian-based builder dpkg names its package and /usr/share/doc/PACKAGE/copyright"
    )


_PYC: dict[tuple[Path, str, int], bytes] = {}  # this process's compiles, by source and name


def _compile(sources: list[tuple[Path, str]], work: Path) -> dict[str, bytes]:
    """Sourceless bytecode of each (source, name in the runtime), compiled in a child process of
    this interpreter with unchecked hashes: the same sources give the same bytes, and no
    build path is written into them. Once per process for each."""
    todo = [(s, rel) for s, rel in sources if (s, rel, s.stat().st_mtime_ns) not in _PYC]
    if todo:
        _PYC.update(
            {(s, rel, s.stat().st_mtime_ns): b for (s, rel), b in zip(todo, _compiled(todo, work))}
        )
    return {rel + "c": _PYC[(s, rel, s.stat().st_mtime_ns)] for s, rel in sources}


def _compiled(sources: list[tuple[Path, str]], work: Path) -> list[bytes]:
    """``_compile``'s child process: the bytecode of each, in order."""
    listing = work / "compile.txt"
    listing.write_text("".join(f"{s}\t{rel}\n" for s, rel in sources))
    script = (
        "import py_compile, sys\n"
        "mode = py_compile.PycInvalidationMode.UNCHECKED_HASH\n"
        "for line in open(sys.argv[1], encoding='utf-8'):\n"
        "    src, rel = line.rstrip('\\n').split('\\t')\n"
        "    py_compile.compile(src, cfile=sys.argv[2] + '/' + rel + 'c', dfile=rel,\n"
        "                       doraise=True, invalidation_mode=mode)\n"
    )
    out_dir = work / f"pyc-{len(_PYC)}"
    env = dict(os.environ, PYTHONHASHSEED="0")
    r = subprocess.run(
        [sys.executable, "-I", "-c", script, str(listing), str(out_dir)],
        capture_output=True,
        text=True,
        env=env,
    )
    if r.returncode != 0:
        raise BuildError(f"compiling the bundled runtime's bytecode failed:\n{r.stderr}")
    return [(out_dir / (rel + "c")).read_bytes() for _, rel in sources]


@functools.cache
def _stripped(path: Path) -> bytes:
    """A shared library without its debugging symbols (binutils' strip, when at hand; as it is
    where strip cannot read it)."""
    strip = shutil.which("strip")
    if strip is None:
        return path.read_bytes()
    with tempfile.TemporaryDirectory(prefix="tethersat-strip-") as tmp:
        out = Path(tmp) / path.name
        r = subprocess.run(
            [strip, "--strip-unneeded", "-o", str(out), str(path)], capture_output=True, text=True
        )
        return out.read_bytes() if r.returncode == 0 else path.read_bytes()


GLIBC_VERSION = re.compile(rb"GLIBC_(2\.\d+(?:\.\d+)?)\x00")


def oldest_glibc(blobs: list[bytes]) -> str:
    """The oldest glibc that has every symbol version the objects ask for (GLIBC_2.x)."""
    versions = {
        tuple(int(p) for p in m.decode().split("."))
        for b in blobs
        for m in GLIBC_VERSION.findall(b)
    }
    return ".".join(str(p) for p in max(versions)) if versions else "2.17"


def bundle(
    name: str, packages: list[str], scripts: tuple[Path, ...], path: tuple[str, ...], work: Path
) -> Bundle:
    """The runtime of FMU ``name``.

    Args:
        name: one of FMU_NAMES.
        packages: the site-packages packages to bundle (the FMU's required modules).
        scripts: every FMU's slave script (the standard library carried is their closure).
        path: the folders the scripts import tethersat and the glue from.
        work: a scratch folder.

    Returns:
        Bundle: its files, licences and what it carries.
    """
    info = interpreter()
    xy = info["xy"]
    lib = f"{RUNTIME}/lib"
    std = f"{lib}/python{xy}"
    sitep = f"{std}/site-packages"
    std_dynload = f"{std}/lib-dynload"
    entries: dict[str, bytes] = {}
    licences: dict[str, bytes] = {}
    objects: list[tuple[str, Path]] = []  # (entry, source) of every ELF object bundled

    sources, extensions = _stdlib_files(closure(scripts, path), info)
    stdlib = Path(info["stdlib"]).resolve()
    to_compile = [(s, f"{std}/{s.relative_to(stdlib).as_posix()}") for s in sources]
    own: tuple[Path, ...] = ()
    pkg_files = {}
    for pkg in packages:
        root, files, libs = _package_files(pkg)
        own += (root, *libs)
        pkg_files[pkg] = (root, files, libs)
        licences.update(_licences(pkg))
    for ext in extensions:
        if not _foreign(ext, own):  # else left out: it needs a system library not bundled
            objects.append((f"{std_dynload}/{ext.name}", ext))
    for pkg, (root, files, libs) in pkg_files.items():
        for f in files:
            rel = f"{sitep}/{pkg}/{f.relative_to(root).as_posix()}"
            if f.suffix == ".py":
                to_compile.append((f, rel))
            elif f.suffix == ".so" or ".so." in f.name:
                objects.append((rel, f))
            else:
                entries[rel] = f.read_bytes()
        for d in libs:
            for f in sorted(d.iterdir()):
                objects.append((f"{sitep}/{d.name}/{f.name}", f))
        dist = importlib.metadata.distribution(pkg)
        info_dir = Path(str(dist.locate_file(f"{pkg}-{dist.version}.dist-info")))
        if (info_dir / "METADATA").is_file():  # importlib.metadata.version(pkg) works
            entries[f"{sitep}/{info_dir.name}/METADATA"] = (info_dir / "METADATA").read_bytes()
    entries.update(_compile(to_compile, work))
    kernel = _kernel(name)
    if kernel is not None:
        objects.append(kernel)
    libpython = Path(info["libpython"])
    objects.append((f"{lib}/{libpython.name}", libpython))

    needed: dict[str, str] = {}
    for _, src in objects:
        needed.update({n: w for n, w in _needed(src).items() if n in BUNDLED_LIBS})
    preload = [n for n in BUNDLED_LIBS if n in needed]  # in dependency order
    for n in preload:
        objects.append((f"{lib}/{n}", Path(needed[n]).resolve()))
        licences.update([_system_licence(Path(needed[n]))])
    for rel, src in objects:  # a wheel's libraries come stripped (and strip would break
        # the alignment auditwheel's patching left); CPython's own may carry debug symbols
        ours = rel.startswith(std_dynload + "/") or src == libpython
        entries[rel] = _stripped(src) if ours else src.read_bytes()

    licences["python-LICENSE.txt"] = (stdlib / "LICENSE.txt").read_bytes()
    glibc = oldest_glibc([entries[rel] for rel, _ in objects])
    dirs = [d[len(RUNTIME) + 1 :] for d in (std, std_dynload, sitep)]  # relative to the _pth
    entries[f"{RUNTIME}/{PTH}"] = "".join(d + "\n" for d in dirs).encode()
    in_zip = sorted(entries)
    manifest = (
        "# tethersat's bundled runtime: what the FMU's C front checks before it loads it\n"
        f"python {info['version']}\n"
        f"libpython lib/{libpython.name}\n"
        f"program {PROGRAM}\n"
        f"glibc {glibc}\n"
        f"site {dirs[2]}\n"
        + "".join(f"preload lib/{n} {n}\n" for n in preload)
        + "".join(
            f"file {k[len(RUNTIME) + 1 :]} {len(entries[k])}\n"
            for k in in_zip
            if k.startswith(RUNTIME + "/")
        )
    )
    entries[f"{RUNTIME}/{MANIFEST}"] = manifest.encode()
    versions = tuple(f"{p} {importlib.metadata.version(p)}" for p in packages)
    return Bundle(entries, licences, str(info["version"]), versions, glibc)


def _kernel(name: str) -> tuple[str, Path] | None:
    """The kernel compiled ahead of time, for the FMU that runs it (TetherSat), where the
    frozen package's backend finds it (``backend.bundled_aot_path``); BuildError when it cannot be
    compiled here."""
    if name != "TetherSat":
        return None
    try:
        built = aot.build()
    except BuildError as exc:
        raise BuildError(f"--self-contained bundles the compiled kernel: {exc}") from exc
    if built is None:
        raise BuildError(
            "--self-contained bundles the kernel compiled ahead of time, which needs numba and "
            "setuptools at build time (pip install numba setuptools); TETHERSAT_KERNEL must not "
            "be python or jit"
        )
    return f"resources/tethersat/integrate/{Path(backend.aot_name()).as_posix()}", built
