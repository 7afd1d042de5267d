"""MkDocs hooks for the documentation site (mkdocs.yml): the example notebooks from examples/,
and the parts of pages that are facts of the code, written from their one source.

A page marks a generated part with a comment, which renders as nothing on GitHub:

- ``<!-- tethersat:variables NAME -->``: FMU NAME's variables (``tethersat.fmu.docs``);
- ``<!-- tethersat:receiving -->``: "Receiving these FMUs", the FMUs' own documentation's text;
- ``<!-- tethersat:host-rules -->``: what a host may and may not do, and what the FMU answers;
- ``<!-- tethersat:parameters -->``: the parameter schema, every entry and where it appears.
"""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

from tethersat.errors import interval_text, number_text
from tethersat.fmu.build import min_python
from tethersat.fmu.docs import (
    host_rules_markdown,
    receiving_markdown,
    self_contained_markdown,
    variables_markdown,
)
from tethersat.model.schema import PARAMS

ROOT = Path(__file__).resolve().parents[1]
MARK = re.compile(r"<!-- tethersat:([\w-]+)(?: (\w+))? -->")


def parameters_markdown() -> str:
    """The schema as a table: core name, unit, default, range, the FMUs' names, the option."""
    rows = [
        "| core name | unit | default | range | FMU variables | option | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in PARAMS:
        rng = "" if p.min is None and p.max is None else interval_text(p.min, p.max, p.min_open)
        fmus = ", ".join(f"{fmu}.`{name}` ({caus})" for fmu, (name, caus) in p.fmu.items())
        opt = f"`{p.cli}`" + (f" [{p.cli_unit}]" if p.cli_unit else "") if p.cli else ""
        default = number_text(p.default) if not isinstance(p.default, str) else p.default
        rows.append(
            f"| `{p.name}`{' (system)' if p.system else ''} | {p.unit or ''} | {default} | "
            f"{rng} | {fmus} | {opt} | {p.description} |"
        )
    return "\n".join(rows)


def expand(markdown: str) -> str:
    """The page with each marker followed by the part it names (the marker stays)."""

    def part(m: re.Match) -> str:
        kind, arg = m.group(1), m.group(2)
        if kind == "variables" and arg:
            # the table inside <details> is Markdown: md_in_html reads it so marked
            text = variables_markdown(arg).replace("<details>", '<details markdown="1">', 1)
        elif kind == "receiving":
            text = receiving_markdown(min_python()[1])
        elif kind == "self-contained":
            text = self_contained_markdown()
        elif kind == "host-rules":
            text = host_rules_markdown()
        elif kind == "parameters":
            text = parameters_markdown()
        else:
            raise ValueError(f"unknown generated part {m.group(0)}")
        return f"{m.group(0)}\n\n{text}\n"

    return MARK.sub(part, markdown)


@event_priority(100)  # before mkdocs-jupyter's, which takes the notebooks from the file list
def on_files(files, config):
    """The notebooks of examples/ as pages examples/NAME.ipynb of the site."""
    for nb in sorted((ROOT / "examples").glob("*.ipynb")):
        files.append(
            File(
                f"examples/{nb.name}",
                src_dir=str(ROOT),
                dest_dir=config["site_dir"],
                use_directory_urls=config["use_directory_urls"],
            )
        )
    return files


def on_page_markdown(markdown, page, config, files):
    return expand(markdown)
