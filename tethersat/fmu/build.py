"""`tethersat build`: every FMU (tables.FMU_NAMES), built by pythonfmu and then completed.

What pythonfmu 0.7.0 leaves to us (docs/fmi-notes.md), done here after its build:

* ``modelDescription.xml`` rewritten from the variable tables (``tethersat.fmu.tables``, lxml):
  units and display units, bounds, descriptions, output dependencies, InitialUnknowns, author,
  copyright, license, DefaultExperiment, and a GUID derived from the content;
* the FMU's binary is our C front (``front/``, standard C in four parts), with the tables and
  the GUID written into it and no libpython linked (it finds the interpreter at run time);
  pythonfmu's library sits beside it as ``<id>_pythonfmu.so`` and gets only the calls the
  front lets through;
* the frozen Python model is renamed to a private package ``_tethersat_<FMU>_<guid>``, so that a
  Python host that imported any other ``tethersat`` still runs the FMU's own model; it holds only
  the modules the FMU imports (not the command line, master, report or sweeps);
* ``model.png`` (an icon drawn here), ``documentation/index.html``, ``resources/requirements.txt``
  with the numpy (and pymsis) ranges;
* a reproducible zip: fixed entry order, timestamps and permissions, so that building the same
  sources twice gives the same bytes and the same GUID.

pythonfmu runs as a subprocess: only ``fmu_src/`` imports it.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.metadata
import importlib.util
import io
import math
import os
import re
import shutil
import subprocess
import sys
import uuid
import zipfile
from importlib import resources
from pathlib import Path

from lxml import etree

from .. import __author__, __copyright__, __license__, __version__
from ..errors import BuildError
from ..files.scratch import scratch
from . import docs, runtime
from .tables import DEFAULT_EXPERIMENTS, DESCRIPTIONS, DISPLAY_UNITS, FMU_NAMES, SPECS, UNITS

ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # the earliest a zip can hold: no build time in the file
ENTRY_MODULE = "tethersat.fmu.models"  # what a slave imports; the FMU carries its closure


def sources_dir() -> Path:
    """Folder with the slave scripts: fmu_src/ beside the package in a source tree, installed
    as tethersat.fmu_src."""
    beside = package_dir().parent / "fmu_src"
    if (beside / "_slave_base.py").exists():
        return beside
    return Path(str(resources.files("tethersat.fmu_src")))


def package_dir() -> Path:
    """The installed tethersat package's folder (what an FMU freezes a copy of)."""
    return Path(str(resources.files("tethersat")))


def frozen_modules() -> list[str]:
    """The tethersat modules an FMU runs: the import closure of the FMU models (relative and
    absolute imports of tethersat, also those inside functions), read from the sources."""
    pkg = package_dir()
    todo, seen = [ENTRY_MODULE], set()
    while todo:
        mod = todo.pop()
        if mod in seen:
            continue
        seen.add(mod)
        rel = mod.split(".")[1:]
        path = pkg.joinpath(*rel).with_suffix(".py")
        is_pkg = not path.exists()
        if is_pkg:
            path = pkg.joinpath(*rel, "__init__.py")
        parents = mod.split(".")
        for i in range(1, len(parents)):  # the packages on the way are imported too
            todo.append(".".join(parents[:i]))
        base = parents if is_pkg else parents[:-1]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    stem = base[: len(base) - node.level + 1]
                    target = ".".join(stem + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                names = [target] + [f"{target}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for n in names:
                if n == "tethersat" or n.startswith("tethersat."):
                    rel_n = n.split(".")[1:]
                    if (
                        pkg.joinpath(*rel_n).with_suffix(".py").exists()
                        or pkg.joinpath(*rel_n, "__init__.py").exists()
                    ):
                        todo.append(n)
    return sorted(seen)


def _module_file(mod: str) -> Path:
    rel = mod.split(".")[1:]
    path = package_dir().joinpath(*rel).with_suffix(".py")
    return path if path.exists() else package_dir().joinpath(*rel, "__init__.py")


def source_files() -> list[Path]:
    """Every file an FMU is built from: to decide whether a built FMU is out of date."""
    pkg = package_dir()
    files = [p for p in pkg.rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    return files + [p for p in sources_dir().glob("*.py")]


def min_python() -> tuple[int, int]:
    """The oldest CPython the FMUs run in: tethersat's own Requires-Python."""
    try:
        spec = importlib.metadata.metadata("tethersat")["Requires-Python"] or ""
    except importlib.metadata.PackageNotFoundError:
        raise BuildError("tethersat is not installed (pip install .)") from None
    m = re.fullmatch(r"\s*>=\s*3\.(\d+)\s*", spec)
    if m is None:
        raise BuildError(f"tethersat's Requires-Python {spec!r} is not of the form '>=3.N'")
    return 3, int(m.group(1))


def _pins(name: str) -> tuple[list[str], list[str]]:
    """The FMU's required and optional pins, as tethersat itself requires them: numpy (and
    pymsis for the Atmosphere FMU's NRLMSIS); numba, optional, for TetherSat. No scipy: no FMU
    imports it at run time (docs/fmi-notes.md, "pythonfmu's exit")."""
    try:
        reqs = importlib.metadata.requires("tethersat") or []
    except importlib.metadata.PackageNotFoundError:
        raise BuildError(
            "tethersat is not installed (pip install .): its requirements are what the FMUs need"
        ) from None

    def pin(pattern):
        return [
            r.split(";")[0].strip().split("#")[0].strip()
            for r in reqs
            if re.match(pattern, r) and "extra ==" not in r
        ]

    required = pin(r"numpy\b" + ("|pymsis" if name == "Atmosphere" else ""))
    # without it every run takes the Python backend (tethersat.integrate.backend)
    optional = pin(r"numba\b") if name == "TetherSat" else []
    return required, optional


def required_modules(name: str) -> list[str]:
    """The modules the front imports at fmi2Instantiate to tell a receiver what is missing."""
    return [re.split(r"[^A-Za-z0-9_]", p, maxsplit=1)[0].lower() for p in _pins(name)[0]]


def requirements(name: str) -> str:
    """resources/requirements.txt: what the Python the FMU runs in must have."""
    required, optional = _pins(name)
    major, minor = min_python()
    return (
        f"# Install into the CPython {major}.{minor}+ the FMU runs in (the host's "
        "Python, else $TETHERSAT_PYTHON, else python3 on PATH):\n"
        "#   python3 -m pip install -r requirements.txt\n"
        + "".join(p + "\n" for p in required)
        + "".join(
            f"{p}  # optional: the compiled kernel (the same results to ~1e-9, 50x faster)\n"
            for p in optional
        )
    )


def _stage(tmp: Path, name: str) -> Path:
    """A clean folder with the slave script, the glue and the modules the FMU runs."""
    stage = tmp / "stage"
    stage.mkdir()
    src = sources_dir()
    shutil.copy2(src / f"{name}.py", stage)
    shutil.copy2(src / "_slave_base.py", stage)
    for mod in frozen_modules():
        f = _module_file(mod)
        dest = stage / "tethersat" / f.relative_to(package_dir())
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(f, dest)
    shutil.copytree(
        package_dir() / "model" / "data",
        stage / "tethersat" / "model" / "data",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    (stage / "requirements.txt").write_text(requirements(name))
    return stage


# --- modelDescription.xml -----------------------------------------------------------------


def complete_model_description(
    xml: bytes, name: str, guid: str, carried: runtime.Bundle | None = None
) -> bytes:
    """pythonfmu's model description with units, display units, bounds, descriptions, output
    dependencies, InitialUnknowns, provenance, DefaultExperiment and the given GUID; for a
    self-contained build (``carried``: its runtime, ``build_kind``) needsExecutionTool
    false and the build named in the description."""
    spec = {v.name: v for v in SPECS[name]}
    root = etree.fromstring(xml, etree.XMLParser(remove_blank_text=True))
    root.set("guid", guid)
    root.attrib.pop("generationDateAndTime", None)  # reproducible: no build time
    pfmu = importlib.metadata.version("pythonfmu")
    root.set("generationTool", f"tethersat {__version__} (pythonfmu {pfmu})")
    root.set("description", DESCRIPTIONS[name] + " " + build_kind(carried))
    root.set("author", __author__)
    root.set("copyright", __copyright__)
    root.set("license", __license__)
    root.set("version", __version__)
    cs = root.find("CoSimulation")
    cs.set("canGetAndSetFMUstate", "true")
    cs.set("canSerializeFMUstate", "true")
    cs.set("needsExecutionTool", "true" if carried is None else "false")  # a Python, or nothing
    for old in root.findall("UnitDefinitions") + root.findall("DefaultExperiment"):
        root.remove(old)
    used = sorted({v.unit for v in spec.values() if v.unit})
    ud = etree.Element("UnitDefinitions")
    for u in used:
        unit = etree.SubElement(ud, "Unit", name=u)
        etree.SubElement(unit, "BaseUnit", **{k: str(e) for k, e in UNITS[u].items()})
        for dname, (of, factor) in DISPLAY_UNITS.items():
            if of == u:
                etree.SubElement(unit, "DisplayUnit", name=dname, factor=repr(factor))
    cs.addnext(ud)
    start, stop, step = DEFAULT_EXPERIMENTS[name]
    etree.SubElement(
        root, "DefaultExperiment", startTime=repr(start), stopTime=repr(stop), stepSize=repr(step)
    )
    mv = root.find("ModelVariables")
    mv.addprevious(root.find("DefaultExperiment"))  # the schema's order: before variables
    index = {}
    for k, sv in enumerate(mv, start=1):
        var = spec[sv.get("name")]
        index[var.name] = k
        sv.set("description", var.description)
        typed = sv[0]
        if var.unit:
            typed.set("unit", var.unit)
        if var.display_unit:
            typed.set("displayUnit", var.display_unit)
        for attr in ("min", "max"):
            bound = getattr(var, attr)
            if bound is not None and var.type in ("Real", "Integer"):
                if attr == "min" and var.min_open:  # FMI's min is inclusive: the next value
                    bound = bound + 1 if var.type == "Integer" else math.nextafter(bound, math.inf)
                typed.set(attr, repr(int(bound) if var.type == "Integer" else float(bound)))
    ms = root.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    outputs = [v for v in spec.values() if v.causality == "output"]
    if outputs:
        o = etree.SubElement(ms, "Outputs")
        for v in outputs:
            etree.SubElement(
                o,
                "Unknown",
                index=str(index[v.name]),
                dependencies=" ".join(str(index[d]) for d in v.depends),
            )
        iu = etree.SubElement(ms, "InitialUnknowns")
        for v in outputs:  # initial values depend on every parameter and input: no attribute
            etree.SubElement(iu, "Unknown", index=str(index[v.name]))
    return etree.tostring(root, pretty_print=True, xml_declaration=True, encoding="UTF-8")


def build_kind(carried: runtime.Bundle | None) -> str:
    """The sentence that says which build an FMU is and what its receiver needs (the model
    description, documentation/index.html)."""
    if carried is not None:
        return (
            f"Self-contained build: carries {carried.what} in resources/runtime/; the receiver "
            f"needs nothing but Linux x86_64 with glibc {carried.glibc} or newer."
        )
    return (
        f"Plain build: runs in the receiver's CPython 3.{min_python()[1]}+ with "
        "resources/requirements.txt installed."
    )


def content_guid(name: str, parts: dict[str, bytes]) -> str:
    """A GUID from the content: the same sources give the same GUID, any change a new one."""
    h = hashlib.sha256()
    for key in sorted(parts):
        h.update(key.encode() + b"\0" + hashlib.sha256(parts[key]).digest())
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"urn:tethersat:{name}:{h.hexdigest()}")) + "}"


def private_package(name: str, guid: str) -> str:
    """The name the FMU's frozen tethersat is imported under."""
    return f"_tethersat_{name}_{guid.strip('{}').replace('-', '')[:16]}"


_IMPORT = re.compile(r"^(\s*(?:from|import)\s+)(tethersat|_slave_base)\b", re.M)


def privatize(source: str, package: str) -> str:
    """A slave script's imports of tethersat and of the glue, under the private package."""
    return _IMPORT.sub(
        lambda m: m.group(1) + (package if m.group(2) == "tethersat" else f"{package}._slave_base"),
        source,
    )


# --- the C front --------------------------------------------------------------------------

_C_TYPE = {"Real": "T_REAL", "Integer": "T_INTEGER", "Boolean": "T_BOOLEAN", "String": "T_STRING"}
_C_CAUS = {"parameter": "C_PARAMETER", "input": "C_INPUT", "output": "C_OUTPUT"}
_C_VARI = {"fixed": "V_FIXED", "tunable": "V_TUNABLE", "continuous": "V_CONTINUOUS"}


def _c_str(s: str | None) -> str:
    return "NULL" if s is None else '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def front_header(name: str, guid: str, md_xml: bytes, self_contained: bool = False) -> str:
    """front_model.h: identity, the library names and every variable as the front checks it."""
    spec = {v.name: v for v in SPECS[name]}
    rows = []
    for sv in etree.fromstring(md_xml).find("ModelVariables"):
        v = spec[sv.get("name")]
        lo, hi = v.min, v.max
        rows.append(
            f"    {{{int(sv.get('valueReference'))}u, {_C_TYPE[v.type]}, "
            f"{_C_CAUS[v.causality]}, {_C_VARI[v.variability]}, {_c_str(v.name)}, "
            f"{_c_str(v.unit)}, {int(lo is not None)}, {int(hi is not None)}, "
            f"{int(v.min_open)}, {repr(float(lo or 0.0))}, {repr(float(hi or 0.0))}}},"
        )
    return (
        f"#define TS_MODEL_IDENTIFIER {_c_str(name)}\n#define TS_GUID {_c_str(guid)}\n"
        f"#define TS_INNER {_c_str(name + '_pythonfmu.so')}\n"
        f"#define TS_SLAVE_MODULE {_c_str(name)}\n"
        f"#define TS_PY_MIN_MINOR {min_python()[1]}\n"
        f"#define TS_SELF_CONTAINED {int(self_contained)}\n"
        f"#define TS_RUNTIME {_c_str(runtime.RUNTIME[len('resources/') :])}\n"
        f"#define TS_NVARS {len(rows)}\n"
        "#ifdef TS_DEFINE_TABLES  /* in one part of the front (instances.c) */\n"
        "const char *const TS_REQUIRES[] = {"
        + "".join(_c_str(m) + ", " for m in required_modules(name))
        + "NULL};\nconst TsVar TS_VARS[] = {\n"
        + "\n".join(rows)
        + "\n};\n#else\nextern const char *const TS_REQUIRES[];\nextern const TsVar TS_VARS[];\n"
        "#endif\n"
    )


FRONT_PARTS = ("front.h", "python.c", "pythonfmu.c", "instances.c", "fmi2.c")
# standard C, every warning an error: the front builds with any C11 compiler
C_FLAGS = ("-std=c11", "-Wall", "-Wextra", "-pedantic", "-Werror")


def _front_sources() -> dict[str, bytes]:
    """The C front's parts (tethersat/fmu/front/) by name."""
    folder = resources.files("tethersat.fmu").joinpath("front")
    return {name: folder.joinpath(name).read_bytes() for name in FRONT_PARTS}


def compile_front(
    tmp: Path, name: str, guid: str, md_xml: bytes, self_contained: bool = False
) -> bytes:
    """The FMU's binary: the front's parts with front_model.h. It links no libpython: it finds
    the interpreter at run time (front/python.c), so one binary serves every CPython 3.10+."""
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        raise BuildError("no C compiler (gcc or $CC) to build the FMU's C front")
    spec = importlib.util.find_spec("fmpy")  # fmpy ships the FMI 2.0 headers; not imported
    if spec is None or not spec.submodule_search_locations:
        raise BuildError("fmpy is not installed: its FMI 2.0 headers are needed")
    headers = Path(list(spec.submodule_search_locations)[0]) / "c-code"
    work = tmp / "front"
    work.mkdir()
    for part, text in _front_sources().items():
        (work / part).write_bytes(text)
    (work / "front_model.h").write_text(front_header(name, guid, md_xml, self_contained))
    # relative source names and no debug information: the same inputs give the same bytes
    cmd = [
        cc,
        "-shared",
        "-fPIC",
        "-O2",
        *C_FLAGS,
        "-fvisibility=hidden",
        "-I.",
        f"-I{headers}",
        *(part for part in FRONT_PARTS if part.endswith(".c")),
        "-o",
        f"{name}.so",
        "-ldl",
        "-lpthread",
        "-lm",
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
    if r.returncode != 0:
        raise BuildError(f"compiling the FMU's C front failed: {' '.join(cmd)}\n{r.stderr}")
    return (work / f"{name}.so").read_bytes()


# --- the icon -----------------------------------------------------------------------------


def icon_png() -> bytes:
    """model.png: the orbiter, the tether and the subsatellite above the Earth's limb."""
    # deferred: 0.4 s, the icon at build only; no pyplot, so no backend is chosen for the
    # process (a notebook's plots stay inline)
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle, Wedge

    fig = Figure(figsize=(1.28, 1.28), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    ax.add_patch(Rectangle((0, 0), 1, 1, color="#0b1d3a"))
    ax.add_patch(Wedge((0.5, -1.35), 1.6, 60, 120, color="#2a6fb0"))  # the Earth
    ax.add_patch(Wedge((0.5, -1.35), 1.66, 60, 120, width=0.06, color="#9cc9ef", alpha=0.5))
    ax.add_patch(Rectangle((0.36, 0.80), 0.28, 0.09, color="#e8e8e8"))  # the orbiter
    ax.add_patch(Rectangle((0.27, 0.83), 0.09, 0.03, color="#c0c0c0"))
    ax.add_patch(Rectangle((0.64, 0.83), 0.09, 0.03, color="#c0c0c0"))
    ax.plot([0.5, 0.58], [0.80, 0.36], color="#f2c14e", lw=1.6)  # the tether
    ax.add_patch(Circle((0.585, 0.33), 0.05, color="#e8553e"))  # the subsatellite
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    return buf.getvalue()


# --- assembly -----------------------------------------------------------------------------


def _entry(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    info.create_system = 3  # unix, whatever the builder's system
    return info


def assemble(
    built: Path, name: str, tmp: Path, carried: runtime.Bundle | None = None
) -> dict[str, bytes]:
    """The entries of the finished FMU from pythonfmu's, with ``carried``'s runtime when the
    build is self-contained."""
    with zipfile.ZipFile(built) as z:
        raw = {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}
    inner = raw[f"binaries/linux64/{name}.so"]
    res = {k: v for k, v in raw.items() if k.startswith("resources/")}
    if carried is not None:
        res.update(carried.entries)
    placeholder = "{00000000-0000-0000-0000-000000000000}"
    md = complete_model_description(raw["modelDescription.xml"], name, placeholder, carried)
    guid = content_guid(
        name,
        {
            "modelDescription.xml": md,
            **{f"front/{part}": text for part, text in _front_sources().items()},
            "build.py": Path(__file__).read_bytes(),
            "binaries/inner": inner,
            **res,
        },
    )
    md = md.replace(placeholder.encode(), guid.encode())
    pkg = private_package(name, guid)
    out: dict[str, bytes] = {"modelDescription.xml": md}
    for k, v in res.items():
        rel = k[len("resources/") :]
        if rel.startswith("tethersat/"):
            k = f"resources/{pkg}/{rel[len('tethersat/') :]}"
        elif rel == "_slave_base.py":
            k = f"resources/{pkg}/_slave_base.py"
            v = privatize(v.decode(), pkg).encode()
        elif rel == f"{name}.py":
            v = privatize(v.decode(), pkg).encode()
        out[k] = v
    out[f"binaries/linux64/{name}.so"] = compile_front(tmp, name, guid, md, carried is not None)
    out[f"binaries/linux64/{name}_pythonfmu.so"] = inner
    out["model.png"] = icon_png()
    out["documentation/index.html"] = docs.index_html(
        name, guid, pkg, min_python()[1], build_kind(carried), carried is not None
    ).encode()
    for file, text in (carried.licences if carried is not None else {}).items():
        out[f"documentation/licenses/{file}"] = text
    return out


def write_zip(target: Path, entries: dict[str, bytes]) -> None:
    """A reproducible zip: modelDescription.xml first, then the entries by name."""
    order = ["modelDescription.xml"] + sorted(k for k in entries if k != "modelDescription.xml")
    tmp = target.with_name(target.name + ".part")
    with zipfile.ZipFile(tmp, "w") as z:
        for k in order:
            # a runtime's 60 MB at level 6: 3 times faster than 9, 0.7 % larger
            level = 6 if k.startswith(runtime.RUNTIME + "/") else 9
            z.writestr(_entry(k), entries[k], compresslevel=level)
    tmp.replace(target)


def build_fmu(name: str, out_dir: Path, self_contained: bool = False) -> Path:
    """Build FMU ``name`` (one of ``FMU_NAMES``) into ``out_dir``/NAME.fmu and return its path:
    pythonfmu's build of the slave, then the model description completed from the tables,
    the C front compiled with the GUID and the variables, the documentation and the icon.
    Reproducible: the same sources give the same GUID and bytes. BuildError says what failed
    (Linux x86_64 only; needs gcc).

    Args:
        name: one of FMU_NAMES.
        out_dir: the folder it is written into.
        self_contained: carry the runtime it needs (``tethersat.fmu.runtime``): CPython, numpy
            (pymsis for the Atmosphere) and the compiled kernel, so that the receiver needs no
            Python at all.

    Returns:
        Path: the FMU.
    """
    if name not in FMU_NAMES:
        raise BuildError(f"NAME must be one of {', '.join(FMU_NAMES)}, got {name!r}")
    if not sys.platform.startswith("linux"):
        raise BuildError("the FMUs' C front is built for Linux x86_64 only (docs/fmus.md)")
    out_dir.mkdir(parents=True, exist_ok=True)
    with scratch("build") as tmp:
        stage = _stage(tmp, name)
        dest = tmp / "out"
        cmd = [
            sys.executable,
            "-m",
            "pythonfmu",
            "build",
            "-f",
            str(stage / f"{name}.py"),
            "-d",
            str(dest),
            "--handle-state",
            "--serialize-state",
            str(stage / "_slave_base.py"),
            str(stage / "tethersat"),
            str(stage / "requirements.txt"),
        ]
        env = dict(os.environ, PYTHONPATH=str(stage))
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=stage, env=env)
        built = dest / f"{name}.fmu"
        if r.returncode != 0 or not built.exists():
            raise BuildError(f"pythonfmu build of {name} failed:\n{r.stdout}{r.stderr}")
        carried = None
        if self_contained:
            work = tmp / "runtime"
            work.mkdir()
            scripts = tuple(sources_dir() / f"{n}.py" for n in FMU_NAMES)
            path = (str(sources_dir()), str(package_dir().parent))
            carried = runtime.bundle(name, required_modules(name), scripts, path, work)
        target = out_dir / f"{name}.fmu"
        write_zip(target, assemble(built, name, tmp, carried))
    return target


def carries_runtime(fmu: Path) -> bool:
    """Whether an FMU file is a self-contained build (it carries resources/runtime/)."""
    with zipfile.ZipFile(fmu) as z:
        return f"{runtime.RUNTIME}/{runtime.MANIFEST}" in z.namelist()


def build_fmus(out_dir: Path, names=FMU_NAMES, self_contained: bool = False) -> list[Path]:
    """Build the named FMUs (default: all four) into ``out_dir``; their paths, in order. What
    ``tethersat build`` does.

    Args:
        out_dir: the folder the FMUs are written into.
        names: which FMUs (FMU_NAMES).
        self_contained: each FMU carries its runtime (``build_fmu``).

    Returns:
        list: the FMUs' paths.
    """
    return [build_fmu(n, Path(out_dir), self_contained) for n in names]
