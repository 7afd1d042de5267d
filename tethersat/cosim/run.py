"""`tethersat run`: a scenario through the master, then results.csv, plots, summary, report."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from ..analysis.figures import pitch_growth
from ..analysis.figures import summary as run_summary
from ..analysis.floquet import deviation_growth
from ..analysis.paper_figures import TEXT
from ..analysis.paper_figures import verdict as verdict_of_figure
from ..analysis.verdict import verdict
from ..errors import ParameterError, PhysicalEvent, number_text
from ..files.provenance import file_sha256, header_lines, provenance, scenario_file
from ..files.record import CSVSink, column_header
from ..fmu.models.atmosphere import density_model
from ..fmu.models.base import default_values
from ..fmu.tables import SPECS
from ..integrate.events import ENDED_BY, EventDetector
from ..integrate.simulation import Run, initial_state, simulate
from ..model.atmosphere import default_us76
from ..model.frame import state_scales_si
from ..model.nrlmsis import NRLMSIS
from ..model.reel import (
    MIN_LENGTH,
    REEL_PHASE,
    REEL_STATUS,
    SATURATED,
    STATION,
    bound_text,
    phase_text,
    saturated_text,
)
from ..model.schema import BY_NAME, DEFAULT_INTERNAL_STEP_S, MAX_TETHER_M, TETHER_OUTPUTS
from .master import Master, describe, variables
from .plots import coupling_plot, scenario_plots
from .report import write_report
from .scenario import Scenario, tether_params

# what a run records of its tether: every output of the tether model (the schema's)
TETHER_VARS = tuple(o.name for o in TETHER_OUTPUTS)
REEL_VARS = ("phase", "commanded_length", "reel_rate")  # of each Reel FMU in the system


class Progress:
    """A progress bar on stderr with rate and ETA (tqdm), shown only on a terminal; called as
    ``progress(k, n)`` after each of n units (steps, points, chunks) of work."""

    def __init__(self, enabled: bool, unit: str = "step", desc: str | None = None):
        self.enabled = enabled and sys.stderr.isatty()
        self.unit, self.desc = unit, desc
        self.bar: Any = None  # a tqdm bar while one is shown

    def __call__(self, k: int, n: int) -> None:
        """Report the progress of step k of n."""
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
        """End the progress line."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def record_list(sc: Scenario) -> list[str]:
    """What a run records: the scenario's record, the tether's state and outputs, and every
    plotted variable."""
    rec = list(sc.record)
    if sc.tether:
        rec += [f"{sc.tether}.{v}" for v in TETHER_VARS]
    for name in _reels(sc):
        rec += [f"{name}.{v}" for v in REEL_VARS]
    for pl in sc.plots:
        rec += pl.get("variables", [])
    return list(dict.fromkeys(rec))


def run_provenance(sc: Scenario, command: str | None = None) -> dict:
    """The provenance of a run of ``sc`` (tethersat.files.provenance): the scenario file's hash, and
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
    there as the run goes (results.csv: the ``preamble`` lines, then the header with units).

    Args:
        sc: the scenario.
        progress: print the progress on stderr.
        csv_path: where to stream results.csv, or None.
        preamble: the provenance lines that open results.csv.

    Returns:
        Result: the master's result (time [s], the recorded variables).
    """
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


def _reels(sc: Scenario) -> list[str]:
    """The Reel FMUs of the scenario, by instance name."""
    return [c.name for c in sc.system.components if sc.fmu_names.get(c.name) == "Reel"]


@dataclass(frozen=True)
class Held:
    """The span of a run flown at one unstretched length: its rows from ``start`` on, the
    length [m] (the mean over the span) and how it was held: 'fixed' (no reel moved it),
    'station-keeping' (a Reel's last phase) or 'held at the end' (the reel at rest)."""

    start: int
    length_m: float
    how: str


def held_length(sc: Scenario, res) -> Held | None:
    """The length the run holds at its end (``Held``), or None when it never holds one."""
    l = np.asarray(res[f"{sc.tether}.unstretched_length"])
    if np.ptp(l) == 0.0:
        return Held(0, float(l[0]), "fixed")
    reels = [r for r in _reels(sc) if f"{r}.phase" in res.data]
    if reels:  # a controller: its station-keeping phase, when the run ends in it
        phase = np.asarray(res[f"{reels[0]}.phase"])
        if phase[-1] != STATION:
            return None
        start = int(np.flatnonzero(phase != STATION)[-1]) + 1 if (phase != STATION).any() else 0
        return Held(start, float(l[start:].mean()), "station-keeping")
    still = np.flatnonzero(np.diff(l) != 0.0)  # open loop: the rows after the last change
    start = int(still[-1]) + 1
    return Held(start, float(l[-1]), "held at the end") if start < len(l) - 1 else None


def tether_run(sc: Scenario, res, held: Held | None = None, start: int = 0) -> Run | None:
    """The recorded TetherSat outputs as a core Run, rows from ``start`` on: its summary and
    its figures are the outputs the FMU computed (tension, length, pitch, ...), never
    recomputed; the states are scaled by the held length (the scenario's l_u without one),
    and the equilibrium is that length's."""
    if sc.tether is None or len(res.time_s) - start < 2:
        return None
    p, _ = tether_params(sc)
    if held is not None and held.length_m != p.length_m:
        p = p.with_(length_m=held.length_m)
    scales = state_scales_si(p.length_m, p.omega)
    rows = slice(start, None)
    st = np.column_stack([res[f"{sc.tether}.{v}"][rows] / s for v, s in zip("xyzuvw", scales)])
    lam = res[f"{sc.tether}.unstretched_length"][rows] / p.length_m
    _, eq = initial_state(p, scenario_atmosphere(sc, p), 0.0)  # a massive tether's: its shape
    samples = res.samples if start == 0 else None
    run = Run(p, res.time_s[rows], st, eq, samples=samples, lam=lam)
    run.out.update({o.key: res[f"{sc.tether}.{o.name}"][rows] for o in TETHER_OUTPUTS})
    return run


def core_twin(sc: Scenario, duration_s: float) -> Run:
    """The scenario's TetherSat case run by the core's simulate over ``duration_s`` [s] at the
    scenario's step: the states the FMU holds and does not output (a massive tether's nodes).
    It equals the co-simulation to 1e-9 of the pitch's range with the embedded US76
    (tests/test_scenarios.py); an Atmosphere or Orbit FMU's inputs move it a little."""
    p, dy0 = tether_params(sc)
    internal = sc.component(sc.tether).parameters.get("internal_step", DEFAULT_INTERNAL_STEP_S)
    return simulate(
        p, duration_s=max(duration_s, sc.step_s), output_step_s=sc.step_s, perturbation_m=dy0,
        internal_step_s=internal, atmosphere=scenario_atmosphere(sc, p),
    )  # fmt: skip


def tether_events(sc: Scenario, res, run: Run) -> None:
    """The run's events (tethersat.integrate.events) from the recorded outputs: rotation and slack
    from the tether's pitch and tension; the reel's saturation and length bounds from
    TetherSat's reel_status, each spell once; a Reel's phases from its phase output; and the
    physical event that ended the run from the ending FMU's ended_by output: into ``run``."""
    t = res.time_s
    det = EventDetector(2.0 * math.pi / run.params.omega)
    det.feed(t, res[f"{sc.tether}.pitch"], res[f"{sc.tether}.tension"])
    comp = sc.component(sc.tether).parameters
    status = np.asarray(res[f"{sc.tether}.reel_status"])
    reels = _reels(sc)
    asked = res.data.get(f"{reels[0]}.reel_rate") if reels else None
    for k in np.flatnonzero((status[1:] != status[:-1]) & (status[1:] != 0)) + 1:
        kind = REEL_STATUS[int(status[k])]
        if kind == SATURATED:  # over the step that ends at row k: from its start
            top = float(comp.get("max_reel_rate", BY_NAME["max_reel_rate_m_s"].default))
            rate = None if asked is None else float(asked[k - 1])
            det.add(kind, t[k - 1], saturated_text(rate, top, float(t[k - 1])))
        else:
            low = float(comp.get("min_length", BY_NAME["min_length_m"].default))
            bound = low if kind == MIN_LENGTH else MAX_TETHER_M
            det.add(kind, t[k], bound_text(kind, bound, float(t[k])))
    for r in reels:
        phase, l_c = res[f"{r}.phase"], res[f"{r}.commanded_length"]
        for k in np.flatnonzero(phase[1:] != phase[:-1]) + 1:
            det.add(REEL_PHASE, t[k], phase_text(int(phase[k]), float(t[k]), float(l_c[k])))
    ended = None
    if res.ended is not None:  # "fmi2DoStep from t = ... s: <why>; the run has ended ..."
        msg = res.ended.message
        why = msg.partition(" s: ")[2].partition("; the run has ended")[0] or msg
        code = res.ended.outputs.get("ended_by")
        kind = ENDED_BY.get(int(code), "ended") if code is not None and code == code else "ended"
        ended = PhysicalEvent(
            f"{why} ({res.ended.instance} ended it with fmi2Discard, fmi2Terminated)",
            kind=kind,
            time_s=res.ended.time_s,
            altitude_m=math.nan,
        )
    run.take_events(det, ended)


def paper_comparison(number: str, run: Run) -> dict:
    """The paper's Fig. ``number`` against this run: its caption, its words and our verdict
    (tethersat.analysis.paper_figures), for summary.json and the report."""
    caption, statement, _ = TEXT[number]
    out = {"figure": number, "caption": caption, "statement": statement}
    try:
        out["verdict"] = verdict_of_figure(number, run)
    except (ParameterError, ValueError, IndexError, ZeroDivisionError) as exc:
        out["verdict"] = f"not compared: the run is too short or too flat for it ({exc})"
    return out


def run_scenario(
    sc: Scenario, out: Path, progress: bool = True, command: str | None = None
) -> dict:
    """Run, write everything into ``out``; returns the summary (with ``error`` on failure):
    the run's figures, the stability verdict for its orbit (``stability``), the measured pitch
    growth (``measured``) and the provenance, the same as results.csv's opening lines.

    Args:
        sc: the scenario.
        out: the output folder (claimed by the caller).
        progress: print the progress on stderr.
        command: the command line, for the provenance.

    Returns:
        dict: the summary (summary.json).
    """
    out.mkdir(parents=True, exist_ok=True)
    prov = run_provenance(sc, command)
    res = simulate_scenario(sc, progress, out / "results.csv", header_lines(prov))
    held = held_length(sc, res) if sc.tether is not None and len(res.time_s) >= 2 else None
    run = tether_run(sc, res, held)
    if run is not None:
        tether_events(sc, res, run)
    summ = run_summary(run) if run is not None else {}
    if res.error:
        summ["error"] = res.error
    ver = None
    if run is not None and held is None:
        summ["stability"] = {
            "held_length_m": None,
            "no_verdict": "the run holds no single length at its end (its reel still moves): "
            "the verdict is for no single length",
        }
    elif run is not None and held is not None:
        ver = verdict(run.params, scenario_atmosphere(sc, run.params))
        summ["stability"] = {**ver.as_dict(), "held_length_m": held.length_m, "held": held.how}
        span = run if held.start == 0 else tether_run(sc, res, held, held.start)
        growth = pitch_growth(span) if span is not None else None
        if growth is None:
            orbits = (res.time_s[-1] - res.time_s[held.start]) / ver.orbit_period_s
            summ["measured_left_out"] = (
                f"the run holds {number_text(round(held.length_m))} m ({held.how}) for "
                f"{orbits:.3g} orbits; the fit of its growth needs at least 3"
            )
        else:
            summ["measured"] = growth
            # a massive tether's Floquet modes are over its 6N states, the FMU outputs the
            # subsatellite's six: no modal projection of the run
            if (
                ver.floquet is not None
                and span is not None
                and span.states.shape[1] == len(ver.floquet.state0)
            ):
                dev = deviation_growth(ver.floquet, span.time_s, span.states)
                if dev is not None:
                    summ["measured"]["floquet_deviation"] = dev
    if sc.paper_figure is not None and run is not None:
        summ["paper_figure"] = paper_comparison(sc.paper_figure, run)
    summ["provenance"] = prov
    (out / "summary.json").write_text(json.dumps(summ, indent=2) + "\n")

    twin = None  # a massive tether's nodes, which the FMU does not output: the core's run
    if run is not None and run.params.segments > 1 and len(res.time_s) >= 2:
        twin = core_twin(sc, float(res.time_s[-1]))
    images = scenario_plots(sc, res, run, ver, out, twin)
    write_report(sc, res, summ, ver, images, out, coupling_plot(sc, out))
    return summ
