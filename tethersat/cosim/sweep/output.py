"""A sweep's outputs: its provenance, its document (sweep.json) and the files it writes."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from ...files.provenance import header_lines, provenance, scenario_file
from ...files.record import column_header, split_key, unit_key
from ...integrate import backend
from ...model.atmosphere import default_us76
from ..plots import sweep_plots
from ..report import write_sweep_report
from ..run import column_units, run_provenance
from .spec import Sweep


def sweep_provenance(
    sweep: Sweep, command: str | None = None, workers=None, scheduler=None
) -> dict:
    """Where a sweep came from, as a run's provenance (tethersat.files.provenance): the version,
    date, command and Python, the sweep file and its hash, the mode and the grid's size, then
    what computed it: the kernel backend (batched) or each component's FMU with its GUID and
    hash (fmu mode), and the Dask cluster when there was one."""
    if sweep.mode == "fmu":
        prov = run_provenance(sweep.scenario, command)
    else:
        prov = provenance(command, scenario=scenario_file(sweep.path))
        prov["kernel"] = "compiled" if backend.functions(default_us76()).compiled else "python"
    prov["mode"] = sweep.mode
    prov["points"] = len(sweep.points())
    if scheduler is not None:
        prov["dask"] = f"scheduler {scheduler}"
    elif workers is not None or sweep.mode == "fmu":
        prov["dask"] = f"LocalCluster of {workers or 2} workers"
    return prov


def _columns(sweep: Sweep) -> list[tuple[str, str | None]]:
    """(record key, unit) of every column: the grid axes (their FMU variable's unit), the
    case's label, the metrics (the unit their key ends in)."""
    units = column_units(sweep.scenario, list(sweep.grid))
    cols: list[tuple[str, str | None]] = list(zip(sweep.grid, units))
    cols += [("case", None)] if sweep.cases else []
    return cols + [(m, split_key(m)[1]) for m in sweep.metrics]


def sweep_document(sweep: Sweep, records: list[dict], prov: dict) -> dict:
    """sweep.json: the provenance, each key's unit, and one record per grid point whose keys
    carry their units as runs' summary.json keys do (``tether.l_u_m``, ``delta_z_m``)."""
    cols = _columns(sweep)
    keys = {k: unit_key(split_key(k)[0] if k in sweep.metrics else k, u) for k, u in cols}
    return {
        "provenance": prov,
        "units": {keys[k]: u for k, u in cols if u is not None},
        "points": [{keys[k]: r[k] for k, _ in cols} for r in records],
    }


def write_outputs(
    sweep: Sweep, records: list[dict], out: Path, prov: dict | None = None
) -> tuple[list[Path], dict]:
    """sweep.csv (the provenance as ``# key: value`` lines, then every column's header with
    its unit in brackets, as results.csv), sweep.json (``sweep_document``), a plot per metric
    and report.html; the files written, and sweep.json's content.

    Args:
        sweep: the sweep.
        records: one record per grid point (``run_batched``, ``run_fmu``).
        out: the output folder.
        prov: the provenance (``sweep_provenance``), or None.

    Returns:
        tuple: (the files written, sweep.json's content).
    """

    out.mkdir(parents=True, exist_ok=True)
    prov = prov if prov is not None else sweep_provenance(sweep)
    cols = _columns(sweep)
    with open(out / "sweep.csv", "w", newline="") as fh:
        fh.writelines(f"# {line}\n" for line in header_lines(prov))
        w = csv.writer(fh)
        w.writerow(
            [column_header(split_key(k)[0] if k in sweep.metrics else k, u) for k, u in cols]
        )
        for r in records:
            w.writerow([r[k] if isinstance(r[k], str) else repr(r[k]) for k, _ in cols])
    doc = sweep_document(sweep, records, prov)
    (out / "sweep.json").write_text(json.dumps(doc, indent=1) + "\n")
    images = sweep_plots(sweep, records, out)
    axis_units = [u for _, u in cols[: len(sweep.grid)]]
    report = write_sweep_report(sweep, doc, axis_units, [p.name for p in images], out)
    return [out / "sweep.csv", out / "sweep.json", *images, report], doc
