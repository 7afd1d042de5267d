"""The self-contained build beside the plain one: each FMU's size, and its start in a C host.

    python benchmarks/bench_self_contained.py

Builds both kinds of the four FMUs into a temporary folder, then prints:
  * each FMU's size zipped and unzipped, and what a self-contained one's runtime is made of;
  * the time from fmi2Instantiate to the end of the first fmi2DoStep (10 s) in a C host
    (benchmarks/start_host.c), median of 5 fresh processes: cold (the first instance: the
    interpreter started, the modules imported) and warm (a second instance in that process).
    The plain build runs in the builder's python3 (first on PATH); the self-contained one with
    PATH=/usr/bin:/bin and no other variable;
  * the limit measured in the same run: python3 -I -c "import numpy", the start every FMU in
    Python pays before its own modules, in the same 5 fresh processes.
"""

import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import fmpy
from fmpy import read_model_description

from tethersat.fmu.build import build_fmus
from tethersat.fmu.tables import FMU_NAMES

HERE = Path(__file__).resolve().parent
RUNS = 5
PARTS = (  # what a runtime is made of, by where it sits: each file counted in the first match
    ("the compiled kernel", "_tethersat_kernel"),
    ("pymsis and its libraries", "/site-packages/pymsis"),
    ("numpy's OpenBLAS and gfortran", "/site-packages/numpy.libs/"),
    ("numpy", "/site-packages/numpy"),
    ("the standard library's extension modules", "/lib-dynload/"),
    ("libpython", "/lib/libpython"),
    ("the standard library (bytecode)", "/lib/python3"),
    ("system libraries (libstdc++, libgcc_s, libffi, zlib)", "/lib/lib"),
    ("runtime.txt, python3._pth", "/runtime/"),
)


def sizes(fmu: Path) -> tuple[int, int]:
    with zipfile.ZipFile(fmu) as z:
        return fmu.stat().st_size, sum(i.file_size for i in z.infolist())


def parts(fmu: Path) -> dict[str, int]:
    out = dict.fromkeys((p for p, _ in PARTS), 0)
    with zipfile.ZipFile(fmu) as z:
        for i in z.infolist():
            label = next((lb for lb, needle in PARTS if needle in i.filename), None)
            if label is not None:
                out[label] += i.file_size
    return out


def start(exe: Path, fmu: Path, env: dict, folder: Path) -> tuple[float, float]:
    d = folder / f"{fmu.parent.name}-{fmu.stem}"
    if not d.exists():
        with zipfile.ZipFile(fmu) as z:
            z.extractall(d)
    guid = read_model_description(str(fmu)).guid
    got = []
    for _ in range(RUNS):
        r = subprocess.run(
            [str(exe), str(d), fmu.stem, guid, "10"], capture_output=True, text=True, env=env
        )
        if r.returncode != 0:
            raise SystemExit(f"{fmu}: {r.stderr}")
        got.append([float(x) for x in r.stdout.split()])
    return statistics.median(g[0] for g in got), statistics.median(g[1] for g in got)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        exe = tmp / "start_host"
        headers = Path(fmpy.__file__).parent / "c-code"
        subprocess.run(
            ["gcc", "-O2", f"-I{headers}", str(HERE / "start_host.c"), "-o", str(exe), "-ldl"],
            check=True,
        )
        t0 = time.perf_counter()
        plain = build_fmus(tmp / "plain")
        t_plain = time.perf_counter() - t0
        t0 = time.perf_counter()
        sc = build_fmus(tmp / "self-contained", self_contained=True)
        t_sc = time.perf_counter() - t0
        print(f"build of the four: plain {t_plain:.1f} s, self-contained {t_sc:.1f} s")
        print("\nsize [MB]        plain zipped  unzipped   self-contained zipped  unzipped")
        for p, s in zip(plain, sc):
            (pz, pu), (sz, su) = sizes(p), sizes(s)
            print(f"{p.stem:12s} {pz / 1e6:12.2f} {pu / 1e6:9.2f} {sz / 1e6:24.2f} {su / 1e6:9.2f}")
        print("\nwhat the runtime holds, unzipped [MB]: " + ", ".join(FMU_NAMES))
        table = {s.stem: parts(s) for s in sc}
        for label, _ in PARTS:
            print(f"  {label:54s}" + "".join(f"{table[n][label] / 1e6:8.2f}" for n in FMU_NAMES))
        py = str(Path(sys.executable).parent)
        plain_env = {"PATH": f"{py}:/usr/bin:/bin"}
        bare_env = {"PATH": "/usr/bin:/bin"}
        print(
            f"\nfmi2Instantiate to the end of the first fmi2DoStep [s], median of {RUNS} processes"
        )
        print("             plain cold   warm    self-contained cold   warm")
        for p, s in zip(plain, sc):
            pc, pw = start(exe, p, plain_env, tmp)
            sc_c, sc_w = start(exe, s, bare_env, tmp)
            print(f"{p.stem:12s} {pc:10.3f} {pw:6.3f} {sc_c:25.3f} {sc_w:6.3f}")
        limit = []
        for _ in range(RUNS):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-I", "-c", "import numpy"], check=True)
            limit.append(time.perf_counter() - t0)
        print(
            f"limit: python3 -I -c 'import numpy' {statistics.median(limit):.3f} s "
            "(a whole process: its start, numpy's import, its exit)"
        )


if __name__ == "__main__":
    main()
