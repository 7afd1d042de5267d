"""Every image of the documentation, made by one command (docs/development.md):

    python tools/docs_figures.py

- The paper's Figs. 2-9 and docs/reproduction.md: `tethersat reproduce --markdown
  docs/reproduction.md --figures docs/figures` (tethersat.analysis.paper_figures).
- The guides' pictures in docs/figures/guides/: each is the file a command its page shows
  writes, run as a reader runs it, in a folder like a clone's (the repository's scenarios and
  sweeps, FMUs built in build/). Each is re-encoded to 64 colours (``small_png``) and listed in
  that folder's figures.json with the page, the commands, the file they wrote, its hash, and
  the hash of the sources it was drawn from.

tests/test_docs.py checks that every image a page shows is one of these, current for its
sources; tests/test_docs_commands.py runs the pages' commands and checks that each wrote the
file named here, of the size shown. ``--only guides`` or ``--only paper`` makes one half.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shlex
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from tethersat.analysis.paper_figures import MANIFEST, MAX_PNG_BYTES, small_png, sources_sha256

ROOT = Path(__file__).resolve().parents[1]
GUIDES = ROOT / "docs" / "figures" / "guides"
MADE_BY = "python3 tools/docs_figures.py"
# what the guides' pictures are drawn from, beside the scenario and sweep files their commands
# name: the physics, the co-simulation and its plots, the FMUs' slaves
SOURCES = (
    "tethersat/model",
    "tethersat/integrate",
    "tethersat/analysis",
    "tethersat/cosim",
    "tethersat/constants.py",
    "tethersat/limits.py",
    "fmu_src",
)


@dataclass(frozen=True)
class GuideFigure:
    """One guide's picture: the file a command of its page writes."""

    file: str
    """Its name in docs/figures/guides/."""
    page: str
    """The page that shows it, under docs/."""
    commands: tuple[str, ...]
    """The commands the page shows, run in this order in a reader's folder."""
    output: str
    """The file the commands write, relative to that folder."""


FIGURES = (
    GuideFigure(
        "getting-started-default.png",
        "getting-started.md",
        ("tethersat run scenarios/default.toml",),
        "results/default/plot1_time.png",
    ),
    *(
        GuideFigure(
            f"deployment-{name.replace('_', '-')}.png",
            "deployment.md",
            (f"tethersat run scenarios/{name}.toml",),
            f"results/{name}/plot1_time.png",
        )
        for name in ("deployment", "retrieval", "retrieval_uncontrolled")
    ),
    GuideFigure(
        "sweeps-stability-map.png",
        "sweeps.md",
        ("tethersat sweep sweeps/stability_map.toml",),
        "results/sweep_stability_map/sweep_growth_rate_1_s.png",
    ),
    GuideFigure(
        "sweeps-critical-length.png",
        "sweeps.md",
        ("tethersat sweep sweeps/critical_length.toml",),
        "results/sweep_critical_length/sweep_critical_length_m.png",
    ),
    GuideFigure(
        "fmus-coupling.png",
        "fmus.md",
        (
            "tethersat export-ssp scenarios/default.toml -o default.ssp",
            "tethersat run default.ssp --out results/default-ssp",
        ),
        "results/default-ssp/coupling.png",
    ),
    GuideFigure(
        "model-massive-tether.png",
        "model.md",
        (
            "tethersat linear --length-km 100 --mass-kg 500 --segments 20 "
            "--tether-density-kg-m 1.4e-3 --tether-diameter-m 2e-3 --plot shape.png",
        ),
        "shape.png",
    ),
)


def guides_sha256() -> str:
    """The SHA-256 of the guides' pictures' sources: SOURCES and every scenario or sweep file
    their commands name."""
    named = sorted({w for f in FIGURES for c in f.commands for w in shlex.split(c)
                    if w.endswith(".toml")})  # fmt: skip
    return sources_sha256(ROOT, SOURCES + tuple(named))


def reader_folder(where: Path, build: Path | None = None) -> Path:
    """A folder as a reader's clone is: the repository's scenarios and sweeps, and as build/
    ``build`` (by default the repository's build/, where a run builds the FMUs it needs);
    tests/conftest.py's reader_folder is this one with the test session's FMUs."""
    for name in ("scenarios", "sweeps"):
        (where / name).symlink_to(ROOT / name)
    if build is None:
        build = ROOT / "build"
        build.mkdir(exist_ok=True)
    (where / "build").symlink_to(build)
    return where


def run(command: str, cwd: Path) -> None:
    """One documented command, as a reader types it; a failure stops everything."""
    args = shlex.split(command)
    print(f"  {command}", flush=True)
    r = subprocess.run([sys.executable, "-m", "tethersat", *args[1:]], cwd=cwd,
                       capture_output=True, text=True)  # fmt: skip
    if r.returncode != 0:
        sys.exit(f"{command} exited {r.returncode}:\n{r.stderr[-3000:]}")


def make_guides() -> None:
    """Run the guides' commands and write their pictures and figures.json."""
    GUIDES.mkdir(parents=True, exist_ok=True)
    files = {}
    with tempfile.TemporaryDirectory(prefix="tethersat-docs-") as tmp:
        reader = reader_folder(Path(tmp))
        done: set[str] = set()
        for f in FIGURES:
            for c in f.commands:
                if c not in done:
                    run(c, reader)
                    done.add(c)
            if not (reader / f.output).is_file():
                sys.exit(f"{f.file}: {' && '.join(f.commands)} wrote no {f.output}")
            png = small_png((reader / f.output).read_bytes())
            if len(png) >= MAX_PNG_BYTES:
                sys.exit(f"{f.file}: {len(png)} bytes, over the documentation's {MAX_PNG_BYTES}")
            (GUIDES / f.file).write_bytes(png)
            files[f.file] = hashlib.sha256(png).hexdigest()
    for old in GUIDES.glob("*.png"):  # a picture no guide shows any more
        if old.name not in files:
            old.unlink()
    manifest = {
        "made_by": MADE_BY,
        "inputs_sha256": guides_sha256(),
        "files": files,
        "figures": [asdict(f) for f in FIGURES],
    }
    (GUIDES / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    print(f"wrote {len(files)} pictures to {GUIDES.relative_to(ROOT)}")


def make_paper() -> None:
    """The paper's figures and the reproduction page (`tethersat reproduce`)."""
    run("tethersat reproduce --markdown docs/reproduction.md --figures docs/figures", ROOT)
    print("wrote docs/reproduction.md and docs/figures")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", choices=("guides", "paper"), default=None,
                    help="make one half: the guides' pictures or the paper's figures")  # fmt: skip
    a = ap.parse_args(argv)
    if a.only != "paper":
        make_guides()
    if a.only != "guides":
        make_paper()
    return 0


if __name__ == "__main__":
    sys.exit(main())
