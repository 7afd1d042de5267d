"""`tethersat run`: a scenario through the master, then results.csv, plots, summary, report."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from ..analysis import pitch_growth
from ..analysis import summary as run_summary
from ..atmosphere import default_us76
from ..errors import PhysicalEvent
from ..events import EventDetector
from ..floquet import deviation_growth
from ..fmu.models import default_values, density_model
from ..fmu.tables import SPECS
from ..frame import state_scales_si
from ..nrlmsis import NRLMSIS
from ..provenance import file_sha256, header_lines, provenance, scenario_file
from ..record import CSVSink, column_header
from ..simulation import Run
from ..stability import equilibrium
from ..verdict import verdict
from .master import Master, describe, variables
from .plots import scenario_plots
from .report import write_report
from .scenario import Scenario, tether_params

TETHER_VARS = ("x", "y", "z", "u", "v", "w", "pitch", "roll", "tension", "altitude")


class Progress:
    """A progress bar on stderr with rate and ETA (tqdm), shown only on a terminal; called as
    ``progress(k, n)`` after each of n units (steps, points, chunks) of work."""

    def __init__(self, enabled: bool, unit: str = "step", desc: str | None = None):
        self.enabled = enabled and sys.stderr.isatty()
        self.unit, self.desc = unit, desc
        self.bar: Any = None  # a tqdm bar while one is shown

    def __call__(self, k: int, n: int) -> None:
        if not self.enabled:
            return
        if self.bar is None or self.bar.total != n:
            self.close()
            self.bar = tqdm(
                total=n,
                unit=self.unit,
                desc=self.desc,
                file=sys.stderr,
                dynamic_ncols=True,
                mininterval=0.2,
            )
        self.bar.update(k - self.bar.n)
        if k >= n:
            self.close()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def record_list(sc: Scenario) -> list[str]:
    """What a run records: the scenario's record, the tether's state and outputs, and every
    plotted variable."""
    rec = list(sc.record)
    if sc.tether:
        rec += [f"{sc.tether}.{v}" for v in TETHER_VARS]
    for pl in sc.plots:
        rec += pl.get("variables", [])
    return list(dict.fromkeys(rec))


def run_provenance(sc: Scenario, command: str | None = None) -> dict:
    """The provenance of a run of ``sc`` (tethersat.provenance): the scenario file's hash, and
    each component's FMU file, GUID and hash."""
    fmus = {}
    for c in sc.system.components:
        fmus[c.name] = {
            "fmu": Path(c.fmu).name,
            "guid": describe(Path(c.fmu)).guid,
            "sha256": file_sha256(c.fmu),
        }
    return provenance(command, scenario=scenario_file(sc.path), fmus=fmus)


def column_units(sc: Scenario, columns) -> list[str | None]:
    """The unit of each recorded ``instance.variable`` (its FMU's table or model
    description)."""
    out = []
    for col in columns:
        inst, _, name = col.partition(".")
        v = variables(sc.component(inst)).get(name)
        out.append(getattr(v, "unit", None))
    return out


def simulate_scenario(
    sc: Scenario, progress: bool = False, csv_path: Path | None = None, preamble=()
):
    """The scenario through the master; with ``csv_path``, every recorded row is written
    there as the run goes (results.csv: the ``preamble`` lines, then the header with units)."""
    master = Master(
        sc.system,
        sc.step_s,
        algorithm=sc.algorithm,
        record=record_list(sc),
        output_every=sc.output_every,
        order=sc.order,
    )
    if csv_path is None:
        return master.run(sc.stop_s, progress=Progress(progress, "step", sc.name))
    cols = master.columns()
    header = [column_header("time", "s")]
    header += [column_header(c, u) for c, u in zip(cols, column_units(sc, cols))]
    with CSVSink(csv_path, header, preamble) as csv:
        return master.run(sc.stop_s, progress=Progress(progress, "step", sc.name), sink=csv)


def scenario_atmosphere(sc: Scenario, p):
    """The density model the scenario's tether flies through, for its verdict: the Atmosphere
    FMU feeding its rho (US76, exponential, or NRLMSIS where and when the orbit starts, with an
    Orbit's raan), else the US76 TetherSat embeds."""

    tether = sc.component(sc.tether).parameters if sc.tether else {}
    src = next(
        (
            c.src
            for c in sc.system.connections
            if c.dst == sc.tether and c.dst_var == "rho" and sc.fmu_names.get(c.src) == "Atmosphere"
        ),
        None,
    )
    if src is None or not tether.get("external_atmosphere", False):
        return default_us76()
    model = density_model({**default_values(SPECS["Atmosphere"]), **sc.component(src).parameters})
    if not isinstance(model, NRLMSIS):
        return model
    orbit = next((c for c in sc.system.components if sc.fmu_names.get(c.name) == "Orbit"), None)
    raan = float(orbit.parameters.get("raan", 0.0)) if orbit is not None else 0.0
    return model.start_column(p, raan)


def tether_run(sc: Scenario, res) -> Run | None:
    """The recorded TetherSat outputs as a core Run (for the summary and the phase plane)."""
    if sc.tether is None or len(res.time_s) < 2:
        return None
    p, _ = tether_params(sc)
    scales = state_scales_si(p.length_m, p.omega)
    st = np.column_stack([res[f"{sc.tether}.{v}"] / s for v, s in zip("xyzuvw", scales)])
    return Run(p, res.time_s, st, equilibrium(p, scenario_atmosphere(sc, p)), samples=res.samples)


def tether_events(sc: Scenario, res, run: Run) -> None:
    """The run's events (tethersat.events) from the recorded tether outputs, and the one that
    ended it when an FMU did (fmi2Discard with fmi2Terminated): into ``run``."""
    det = EventDetector(2.0 * math.pi / run.params.omega)
    det.feed(res.time_s, res[f"{sc.tether}.pitch"], res[f"{sc.tether}.tension"])
    ended = None
    if res.ended is not None:  # "fmi2DoStep from t = ... s: <why>; the run has ended ..."
        msg = res.ended.message
        why = msg.partition(" s: ")[2].partition("; the run has ended")[0] or msg
        kind = "floor" if "floor" in why else "ended"
        ended = PhysicalEvent(
            f"{why} ({res.ended.instance} ended it with fmi2Discard, fmi2Terminated)",
            kind=kind,
            time_s=res.ended.time_s,
            altitude_m=math.nan,
        )
    run.take_events(det, ended)


def run_scenario(
    sc: Scenario, out: Path, progress: bool = True, command: str | None = None
) -> dict:
    """Run, write everything into ``out``; returns the summary (with ``error`` on failure):
    the run's figures, the stability verdict for its orbit (``stability``), the measured pitch
    growth (``measured``) and the provenance, the same as results.csv's opening lines."""
    out.mkdir(parents=True, exist_ok=True)
    prov = run_provenance(sc, command)
    res = simulate_scenario(sc, progress, out / "results.csv", header_lines(prov))
    run = tether_run(sc, res)
    if run is not None:
        tether_events(sc, res, run)
    summ = run_summary(run) if run is not None else {}
    if res.error:
        summ["error"] = res.error
    ver = None
    if run is not None:
        ver = verdict(run.params, scenario_atmosphere(sc, run.params))
        summ["stability"] = ver.as_dict()
        growth = pitch_growth(run)
        if growth is not None:
            summ["measured"] = growth
            if ver.floquet is not None:
                dev = deviation_growth(ver.floquet, run.time_s, run.states)
                if dev is not None:
                    summ["measured"]["floquet_deviation"] = dev
    summ["provenance"] = prov
    (out / "summary.json").write_text(json.dumps(summ, indent=2) + "\n")

    images = scenario_plots(sc, res, run, ver, out)
    write_report(sc, res, summ, ver, images, out)
    return summ
