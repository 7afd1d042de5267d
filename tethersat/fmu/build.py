"""`tethersat build`: the three FMUs, built by pythonfmu and then completed.

pythonfmu 0.7.0 writes a modelDescription.xml without units, bounds, output dependencies or
InitialUnknowns (FMI-NOTES.md). After its build we rewrite the XML from the variable tables of
:mod:`tethersat.fmu.interface` (lxml) and add documentation/index.html, so that
``fmpy.validation.validate_fmu`` finds no problem. pythonfmu runs as a subprocess: only
``fmu_src/`` imports it.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from importlib import resources
from pathlib import Path

from lxml import etree

from ..errors import TetherSatError
from . import docs
from .interface import SPECS

FMU_NAMES = ("TetherSat", "Orbit", "Atmosphere")

# unit name -> SI base-unit exponents (FMI 2.0 BaseUnit attributes)
UNITS = {
    "1": {}, "kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "N": {"kg": 1, "m": 1, "s": -2},
    "m2": {"m": 2}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "m/s": {"m": 1, "s": -1},
    "kg/m3": {"kg": 1, "m": -3}, "kg/m4": {"kg": 1, "m": -4},
}

# Python dependencies of the frozen tethersat inside each FMU (resources/requirements.txt)
REQUIREMENTS = "numpy>=1.23\nscipy>=1.9\n"


class BuildError(TetherSatError):
    """pythonfmu failed, or the FMU could not be completed."""


def sources_dir() -> Path:
    """Folder with the slave scripts: fmu_src/ beside the package in a source tree, installed
    as tethersat.fmu_src."""
    beside = package_dir().parent / "fmu_src"
    if (beside / "_slave_base.py").exists():
        return beside
    return Path(str(resources.files("tethersat.fmu_src")))


def package_dir() -> Path:
    return Path(str(resources.files("tethersat")))


def source_files() -> list[Path]:
    """Every file an FMU is built from: to decide whether a built FMU is out of date."""
    pkg = package_dir()
    files = [p for p in pkg.rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    return files + [p for p in sources_dir().glob("*.py")]


def _stage(tmp: Path, name: str) -> Path:
    """A clean folder with the slave script, the glue and a frozen copy of tethersat."""
    stage = tmp / "stage"
    stage.mkdir()
    src = sources_dir()
    shutil.copy2(src / f"{name}.py", stage)
    shutil.copy2(src / "_slave_base.py", stage)
    shutil.copytree(package_dir(), stage / "tethersat",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "fmu_src"))
    (stage / "requirements.txt").write_text(REQUIREMENTS)
    return stage


def complete_model_description(xml: bytes, name: str) -> bytes:
    """Add units, bounds, descriptions, output dependencies and InitialUnknowns."""
    spec = {v.name: v for v in SPECS[name]}
    root = etree.fromstring(xml, etree.XMLParser(remove_blank_text=True))
    cs = root.find("CoSimulation")
    cs.set("canGetAndSetFMUstate", "true")
    cs.set("canSerializeFMUstate", "true")
    used = sorted({v.unit for v in spec.values() if v.unit})
    ud = etree.Element("UnitDefinitions")
    for u in used:
        unit = etree.SubElement(ud, "Unit", name=u)
        etree.SubElement(unit, "BaseUnit", **{k: str(e) for k, e in UNITS[u].items()})
    cs.addnext(ud)
    index = {}
    for k, sv in enumerate(root.find("ModelVariables"), start=1):
        var = spec[sv.get("name")]
        index[var.name] = k
        sv.set("description", var.description)
        typed = sv[0]
        if var.unit:
            typed.set("unit", var.unit)
        for attr in ("min", "max"):
            bound = getattr(var, attr)
            if bound is not None and var.type in ("Real", "Integer"):
                typed.set(attr, repr(int(bound) if var.type == "Integer" else float(bound)))
    ms = root.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    outputs = [v for v in spec.values() if v.causality == "output"]
    if outputs:
        o = etree.SubElement(ms, "Outputs")
        for v in outputs:
            etree.SubElement(o, "Unknown", index=str(index[v.name]),
                             dependencies=" ".join(str(index[d]) for d in v.depends))
        iu = etree.SubElement(ms, "InitialUnknowns")
        for v in outputs:    # initial values depend on every parameter and input: no attribute
            etree.SubElement(iu, "Unknown", index=str(index[v.name]))
    return etree.tostring(root, pretty_print=True, xml_declaration=True, encoding="UTF-8")


SHIM = "libtethersat_pyshim.so"


def python_shim(tmp: Path) -> Path:
    """Compile the libpython shim (pyshim.c) against this interpreter's libpython."""
    import sysconfig
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise BuildError("this Python has no shared libpython (built without --enable-shared): "
                         "the FMUs would load only in Python hosts")
    soname = sysconfig.get_config_var("INSTSONAME")            # libpython3.X.so.1.0
    libdir = sysconfig.get_config_var("LIBDIR")
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        raise BuildError("no C compiler (gcc or $CC) to build the libpython shim")
    src = Path(str(resources.files("tethersat.fmu").joinpath("pyshim.c")))
    out = tmp / SHIM
    cmd = [cc, "-shared", "-fPIC", "-O2", f'-DTETHERSAT_LIBPYTHON="{soname}"', str(src), "-o",
           str(out), f"-L{libdir}", "-Wl,--no-as-needed", f"-l:{soname}", f"-Wl,-rpath,{libdir}",
           "-ldl"]   # --no-as-needed: the shim uses no libpython symbol, yet must pull it in
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise BuildError(f"compiling the libpython shim failed: {' '.join(cmd)}\n{r.stderr}")
    return out


def _patchelf(*args) -> None:
    exe = shutil.which("patchelf") or str(Path(sys.executable).parent / "patchelf")
    r = subprocess.run([exe, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise BuildError(f"patchelf {' '.join(args)} failed: {r.stderr}")


def _rewrite(fmu: Path, name: str, shim: Path | None) -> None:
    tmp = fmu.with_suffix(".tmp")
    binary = f"binaries/linux64/{name}.so"
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = complete_model_description(data, name)
            elif item.filename == binary and shim is not None:
                so = fmu.parent / f"{name}.so"
                so.write_bytes(data)
                _patchelf("--add-needed", SHIM, str(so))
                _patchelf("--set-rpath", "$ORIGIN", str(so))
                data = so.read_bytes()
            zout.writestr(item, data)
        if shim is not None:
            zout.write(shim, f"binaries/linux64/{SHIM}")
        zout.writestr("documentation/index.html", docs.index_html(name))
    tmp.replace(fmu)


def build_fmu(name: str, out_dir: Path) -> Path:
    if name not in FMU_NAMES:
        raise BuildError(f"NAME must be one of {', '.join(FMU_NAMES)}, got {name!r}")
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="tethersat_build_") as tmpd:
        tmp = Path(tmpd)
        stage = _stage(tmp, name)
        dest = tmp / "out"
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(stage / f"{name}.py"),
               "-d", str(dest), "--handle-state", "--serialize-state",
               str(stage / "_slave_base.py"), str(stage / "tethersat"),
               str(stage / "requirements.txt")]
        env = dict(os.environ, PYTHONPATH=str(stage))
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=stage, env=env)
        built = dest / f"{name}.fmu"
        if r.returncode != 0 or not built.exists():
            raise BuildError(f"pythonfmu build of {name} failed:\n{r.stdout}{r.stderr}")
        shim = python_shim(tmp) if sys.platform.startswith("linux") else None
        _rewrite(built, name, shim)
        target = out_dir / f"{name}.fmu"
        shutil.move(str(built), target)
    return target


def build_fmus(out_dir: Path, names=FMU_NAMES) -> list[Path]:
    return [build_fmu(n, Path(out_dir)) for n in names]
