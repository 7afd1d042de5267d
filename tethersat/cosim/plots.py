"""The figures of a scenario run and of a sweep (matplotlib, headless), in one style.

Every axis carries its unit, taken from the variable's unit and display unit in its FMU's
table (or model description); a panel whose signal never changes is not drawn (its caption says
so). The kinds a scenario's ``[[plots]]`` can ask for:

* ``time``: time histories, one panel a variable; ``relative_to = "equilibrium"`` (the paper's
  Fig. 2: x and y about the equilibrium) or ``"start"``; ``units = "si"`` or ``"display"`` (the
  default: deg for angles, km for x);
* ``phase``: the pitch phase plane theta - theta_s against d theta/dt / omega, coloured by
  time, start, end and equilibrium marked (Figs. 3-4);
* ``spectrum``: amplitude spectra of v - v(0) over 0 to ``max_frequency_omega`` (default 4)
  times omega, the elastic peak in a panel of its own, measured peaks labelled with their
  frequency, and the frequencies that apply to this case drawn: its libration and elastic
  modes (its own linear analysis), the orbital harmonics 1-3 (eccentric or inclined orbits)
  and the roll frequency 2 (out-of-plane variables of inclined orbits) (Figs. 6-7).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..analysis.figures import peaks_of, spectrum
from ..analysis.shape import mode_shape
from ..constants import PAPER_CRITICAL_LENGTH_M, PAPER_CRITICAL_MASS_KG
from ..files.record import split_key
from ..integrate.outputs import node_positions_m, pitch_rate
from ..integrate.simulation import Run
from ..model.params import SystemParams
from ..model.schema import DISPLAY_UNITS
from .master import variables
from .scenario import MAX_FREQUENCY_OMEGA, tether_params

# the one style of tethersat's figures
STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.0,
    "figure.constrained_layout.use": True,
    # Agg renders a long path in pieces of this many vertices: a phase plane that loops over
    # itself thousands of times then costs ~10 MB instead of ~100 MB while it is drawn
    "agg.path.chunksize": 2000,
}
FIGSIZE = (8.0, 5.0)
PLOT_SAMPLES = 20_000  # a figure 800 px wide shows no more; spectra keep a uniform grid
OUT_OF_PLANE = ("z", "w", "roll")  # the variables a roll mode shows in


def matplotlib_api() -> SimpleNamespace:
    """matplotlib without pyplot: each figure its own, drawn by Agg when saved; no backend
    chosen, no global figure list, so a notebook's or a script's own plots stay as they are."""
    # deferred: 0.4 s to import, for reports only
    import matplotlib.style
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def figure(**kw) -> Figure:
        fig = Figure(**kw)
        FigureCanvasAgg(fig)  # its own canvas: text extents before saving (declutter)
        return fig

    return SimpleNamespace(style=matplotlib.style, figure=figure)


def figure(mpl, nrows_hint: int = 1):
    """A matplotlib figure for a report's plot, sized for nrows_hint rows of axes."""
    h = FIGSIZE[1] if nrows_hint <= 3 else 1.8 * nrows_hint
    return mpl.figure(figsize=(FIGSIZE[0], h))


class VarInfo:
    """How a recorded variable is shown: its label, the unit it is drawn in and the factor
    from its SI value."""

    def __init__(self, ref: str, unit: str | None, display: str | None, units: str = "display"):
        self.ref = ref
        self.inst, _, self.name = ref.partition(".")
        self.factor = 1.0
        self.unit = unit
        if units == "display" and display in DISPLAY_UNITS and DISPLAY_UNITS[display][0] == unit:
            self.unit, self.factor = display, DISPLAY_UNITS[display][1]

    def label(self, what: str | None = None, short: bool = False) -> str:
        """The axis label of the variable, with its unit (short: without the component)."""
        name = self.name if short else self.ref
        unit = "-" if self.unit in (None, "1") else self.unit
        return f"{what or name} [{unit}]"


def var_info(sc, ref: str, units: str = "display") -> VarInfo:
    """The unit and display unit of ``instance.variable`` in the scenario."""

    inst, _, name = ref.partition(".")
    v = variables(sc.component(inst)).get(name)
    unit = getattr(v, "unit", None)
    return VarInfo(
        ref, unit, getattr(v, "display_unit", None) or getattr(v, "displayUnit", None), units
    )


def thinned(res, run):
    """The result and run at every k-th sample, k the smallest giving <= PLOT_SAMPLES."""
    k = -(-len(res.time_s) // PLOT_SAMPLES)
    if k <= 1:
        return res, run
    res = replace(res, time_s=res.time_s[::k], data={n: v[::k] for n, v in res.data.items()})
    if run is not None:
        run = Run(run.params, run.time_s[::k], run.states[::k], run.eq, samples=run.samples)
    return res, run


# the superscript minus and digits, as DejaVu Sans (matplotlib's font) draws them
SUPERSCRIPT = str.maketrans(
    "-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079"
)


def decade_label(value: float, _pos=None) -> str:
    """A log axis' decade as 10 with a superscript exponent in plain text ("10\u207b\u2076"):
    what mathtext's 10^{-6} shows, without its parser (~0.1 s a figure)."""
    if value <= 0.0 or not math.isfinite(value):
        return ""
    k = round(math.log10(value))
    if abs(value / 10.0**k - 1.0) > 1e-9:  # not a decade: the number as it is
        return f"{value:g}"
    return "10" + str(k).translate(SUPERSCRIPT)


def _moves(v: np.ndarray) -> bool:
    """Whether a signal carries information (it changes beyond rounding)."""
    v = np.asarray(v, dtype=float)
    return bool(
        np.isfinite(v).any()
        and np.nanmax(v) - np.nanmin(v) > 1e-12 * max(1.0, np.nanmax(np.abs(v)))
    )


def default_plots(sc) -> list[dict]:
    """The plots a scenario gets when it names none: the tether's pitch and roll, the phase plane,
    the spectrum."""
    if sc.tether is None:
        return [{"kind": "time", "variables": list(sc.record)}] if sc.record else []
    t = sc.tether
    reel = []
    if sc.reel is not None:  # deployment and retrieval: the length first, the phases marked
        names = ("unstretched_length", "length_rate", "pitch", "roll", "tension")
        reel = [{"kind": "time", "variables": [f"{t}.{n}" for n in names],
                 "phases": f"{sc.reel}.phase", "title": f"{sc.name}: the reel"}]  # fmt: skip
    massive = [{"kind": "shape"}] if tether_params(sc)[0].segments > 1 else []
    return reel + [
        {"kind": "time", "variables": [f"{t}.pitch", f"{t}.roll", f"{t}.tension"]},
        {"kind": "phase"},
        {"kind": "spectrum", "variables": [f"{t}.pitch", f"{t}.z"]},
        *massive,
    ]


def scenario_figures(sc, res, run, verdict, twin=None):
    """(index, kind, figure, caption) of each plot of the scenario that has something to
    show, in the scenario's order; the caller saves and closes each figure. ``twin`` is the
    core's run of the same case (tethersat.cosim.run.core_twin), for a massive tether's
    shape: the FMU outputs no nodes."""
    mpl = matplotlib_api()
    res, run = thinned(res, run)
    with mpl.style.context(STYLE):
        for j, spec in enumerate(sc.plots or default_plots(sc)):
            kind = spec["kind"]
            if len(res.time_s) < 8 or (kind in ("phase", "shape") and run is None):
                continue
            fig = figure(mpl, len(spec.get("variables", [])))
            if kind == "shape":
                caption = shape_plot(fig, sc, res, twin)
            else:
                draw = {"time": time_plot, "phase": phase_plot, "spectrum": spectrum_plot}[kind]
                caption = draw(fig, sc, spec, res, run, verdict)
            if caption is None:  # nothing to draw
                continue
            fig.suptitle(spec.get("title", f"{sc.name}: {caption.split(';')[0]}"))
            if any(hasattr(t, "xyann") for ax in fig.axes for t in ax.texts):  # annotations
                declutter(fig)  # after the title: the layout it fixes has room for it
            yield j, kind, fig, caption


def scenario_plots(sc, res, run, verdict, out: Path, twin=None) -> list[tuple[str, str]]:
    """Write the scenario's PNGs into ``out``; returns (file name, caption) pairs."""
    mpl = matplotlib_api()
    images = []
    with mpl.style.context(STYLE):
        for j, kind, fig, caption in scenario_figures(sc, res, run, verdict, twin):
            name = f"plot{j + 1}_{kind}.png"
            fig.savefig(out / name)
            images.append((name, caption))
    return images


COUPLING_SPACING = 3.0  # between the centres of two components' boxes [box half-widths 1]


def _coupling_label(system, cons) -> str:
    """The connections of one arrow, a line each: the output, the input where its name differs,
    the unit."""
    lines = []
    for c in cons:
        v = variables(system.component(c.src)).get(c.src_var)
        unit = getattr(v, "unit", None)
        name = c.src_var if c.src_var == c.dst_var else f"{c.src_var} \u2192 {c.dst_var}"
        lines.append(f"{name} [{'-' if unit in (None, '', '1') else unit}]")
    return "\n".join(lines)


def coupling_figure(system, title: str):
    """The components of a co-simulation (an SSP's or a scenario's) as boxes in their order,
    and one arrow for each component feeding another, labelled with what it carries: left to
    right above the boxes, right to left below, higher the farther apart. Returns the figure
    (Agg, no pyplot) and its caption; None without connections.

    Args:
        system: tethersat.cosim.master.System (its components and connections).
        title: the figure's title.
    """
    from matplotlib.patches import FancyBboxPatch  # deferred: reports only

    if not system.connections:
        return None
    names = [c.name for c in system.components]
    xc = {n: COUPLING_SPACING * k for k, n in enumerate(names)}
    pairs: dict[tuple[str, str], list] = {}
    for c in system.connections:
        pairs.setdefault((c.src, c.dst), []).append(c)
    mpl = matplotlib_api()
    with mpl.style.context(STYLE):
        fig = mpl.figure(figsize=(FIGSIZE[0], 1.0))  # its height once the arrows are known
        ax = fig.subplots()
        ax.set_axis_off()
        for n, comp in zip(names, system.components):
            ax.add_patch(FancyBboxPatch((xc[n] - 1.0, -0.5), 2.0, 1.0, fc="#e8eef6", ec="0.2",
                                        boxstyle="round,pad=0.02,rounding_size=0.15"))  # fmt: skip
            ax.text(xc[n], 0.0, f"{n}\n{Path(comp.fmu).name}", ha="center", va="center")
        top = bottom = 0.5
        for (a, b), cons in pairs.items():
            d = (xc[b] - xc[a]) / COUPLING_SPACING  # > 0: left to right, drawn above
            if a == b:  # a component feeding itself: a loop under its box
                side, inset, h = -1.0, -0.5, 0.55
            else:
                side = 1.0 if d > 0 else -1.0
                # adjacent boxes: from the inner halves of their tops; farther ones from
                # nearer their middles, so that no two arrows leave from one point
                inset = max(-0.6, 0.6 - 0.6 * (abs(d) - 1.0))
                h = 0.55 + 0.75 * (abs(d) - 1.0)  # the arc's rise above the box [data]
            x0, x1 = xc[a] + side * inset, xc[b] - side * inset
            rad = -2.0 * h / abs(x1 - x0)  # arc3: the apex rises half as far as its control
            y0 = 0.5 * side
            ax.annotate("", xy=(x1, y0), xytext=(x0, y0),
                        arrowprops={"arrowstyle": "-|>", "color": "0.25", "lw": 1.2,
                                    "shrinkA": 0, "shrinkB": 0,
                                    "connectionstyle": f"arc3,rad={rad}"})  # fmt: skip
            label = _coupling_label(system, cons)
            ax.text((x0 + x1) / 2, y0 + side * h, label, ha="center", va="center", fontsize=8,
                    bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.7"})  # fmt: skip
            lines = label.count("\n") + 1
            top = max(top, y0 + h + 0.12 * lines + 0.2) if side > 0 else top
            bottom = max(bottom, -(y0 - h) + 0.12 * lines + 0.2) if side < 0 else bottom
        x_lo, x_hi = -1.3, xc[names[-1]] + 1.3
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(-bottom, top)
        ax.set_aspect("equal")
        fig.set_size_inches(FIGSIZE[0], FIGSIZE[0] * (top + bottom) / (x_hi - x_lo) + 0.45)
        fig.suptitle(title)
    caption = (
        f"the {len(names)} components ({', '.join(names)}) and their "
        f"{len(system.connections)} connections: each arrow an output feeding an input, "
        "with its unit"
    )
    return fig, caption


def coupling_plot(sc, out: Path) -> tuple[str, str] | None:
    """Write the scenario's coupling diagram (``coupling_figure``) as coupling.png into
    ``out``; (file name, caption), None without connections."""
    made = coupling_figure(sc.system, f"{sc.name}: the co-simulation's components and connections")
    if made is None:
        return None
    fig, caption = made
    mpl = matplotlib_api()
    with mpl.style.context(STYLE):
        fig.savefig(out / "coupling.png")
    return "coupling.png", caption


def _orbit_axis(ax, run):
    """A top axis in orbits beside the bottom one in hours."""
    if run is None:
        return
    T_h = 2.0 * math.pi / run.params.omega / 3600.0
    top = ax.secondary_xaxis("top", functions=(lambda h: h / T_h, lambda n: n * T_h))
    top.set_xlabel("orbits")


def _reference(spec, sc, run, info: VarInfo, values) -> float:
    """The value subtracted from a time history: the equilibrium's or the start's [SI]."""
    rel = spec.get("relative_to")
    if rel == "equilibrium" and run is not None and info.inst == sc.tether:
        eq = run.eq
        L = run.params.length_m
        known = {"x": eq.x * L, "y": eq.y * L, "z": eq.z * L, "pitch": eq.pitch_rad}
        known["tension"] = eq.tension_N
        if info.name in known:
            return known[info.name]
    if rel in ("equilibrium", "start"):
        return float(values[0])
    return 0.0


def _panels(sc, spec, res) -> tuple[list[VarInfo], list[str]]:
    """The plot's variables that change (one panel each), and those that never do."""
    infos = [
        var_info(sc, v, spec.get("units", "display"))
        for v in spec.get("variables", [])
        if v in res.data
    ]
    shown = [i for i in infos if _moves(res[i.ref])]
    return shown, [i.ref for i in infos if i not in shown]


def time_plot(fig, sc, spec, res, run, verdict) -> str | None:
    """Draw a time plot of the spec's variables into fig; its caption, None when nothing to draw."""
    shown, flat = _panels(sc, spec, res)
    if not shown:
        return None
    axes = fig.subplots(len(shown), 1, sharex=True, squeeze=False)[:, 0]
    rel = spec.get("relative_to")
    for a, info in zip(axes, shown):
        ref = _reference(spec, sc, run, info, res[info.ref])
        a.plot(res.time_s / 3600.0, (res[info.ref] - ref) * info.factor)
        what = info.name if info.inst == sc.tether else info.ref
        if rel:
            what += " - " + ("equilibrium" if rel == "equilibrium" else "start")
        label = info.label(what)
        # a panel of a tall figure is shorter than a long label: its unit on a line of its own
        a.set_ylabel(label.replace(" [", "\n[", 1) if len(shown) > 3 and len(label) > 16 else label)
    axes[-1].set_xlabel("time [h]")
    _orbit_axis(axes[0], run)
    fig.align_ylabels(axes)
    marked = _shade_phases(axes, res, spec.get("phases"))
    caption = "time histories of " + ", ".join(i.ref for i in shown)
    if marked:
        caption += "; the controller's phases shaded (" + ", ".join(marked) + ")"
    if rel:
        caption += f" about the {'equilibrium' if rel == 'equilibrium' else 'start'}"
    if flat:
        caption += "; " + ", ".join(flat) + " constant throughout (not drawn)"
    return caption


PHASE_SHADES = {1: ("ramp", "#d8e8f8"), 2: ("paused", "#f8dcd0"), 3: ("station-keeping", "#e0f0d8")}


def _shade_phases(axes, res, ref) -> list[str]:
    """Shade each spell of the phase variable ``ref`` (the Reel's phase) on every panel, the
    phases named in the first panel's legend (a name inside a short spell would run past it);
    the phases shown, in order."""
    if not ref or ref not in res.data:
        return []
    phase = np.rint(np.asarray(res[ref], dtype=float)).astype(int)
    t_h = res.time_s / 3600.0
    edges = np.flatnonzero(np.diff(phase)) + 1
    starts, ends = np.concatenate([[0], edges]), np.concatenate([edges, [len(phase) - 1]])
    seen: list[str] = []
    for a0, a1 in zip(starts, ends):
        name, color = PHASE_SHADES.get(int(phase[a0]), (f"phase {phase[a0]}", "#eeeeee"))
        for k, ax in enumerate(axes):
            label = name if k == 0 and name not in seen else None
            ax.axvspan(t_h[a0], t_h[a1], color=color, lw=0, zorder=0, label=label)
        if name not in seen:
            seen.append(name)
    if seen:
        axes[0].legend(loc="best", fontsize="small", framealpha=0.8)
    return seen


PHASE_BANDS = 256  # the phase plane's colours along the path


def phase_plot(fig, sc, spec, res, run, verdict) -> str:
    """Draw the phase plane (Figs. 3-4) into fig; its caption."""
    from matplotlib.collections import LineCollection  # deferred: reports only

    units = spec.get("units", "display")
    info = var_info(sc, f"{sc.tether}.pitch", units)
    ax = fig.subplots()
    theta = (run.out["pitch_rad"] - run.eq.pitch_rad) * info.factor
    # d theta / d(omega t) is an angle per radian of orbit: drawn in theta's own unit
    rate = pitch_rate(run.params, run.t, run.states) * info.factor
    orbits = run.t / (2.0 * math.pi)
    pts = np.column_stack([theta, rate])
    # coloured by time in PHASE_BANDS pieces of the path, each one colour: the eye sees no
    # steps between them, and a piece per sample (~6,000 here) is 70 ms of matplotlib a figure
    edges = np.unique(np.linspace(0, len(pts) - 1, PHASE_BANDS + 1).round().astype(int))
    lc = LineCollection([pts[a : b + 1] for a, b in zip(edges[:-1], edges[1:])], cmap="viridis")
    lc.set_array(0.5 * (orbits[edges[:-1]] + orbits[edges[1:]]))
    lc.set_linewidth(0.8)
    ax.add_collection(lc)
    ax.autoscale()
    ax.set_aspect("equal", adjustable="datalim")
    fig.colorbar(lc, ax=ax, label="time [orbits]")
    # the start hollow and on top: visible where the run starts at the equilibrium itself
    start = ax.plot(theta[0], rate[0], "o", mfc="none", mec="tab:green", mew=2, ms=11,
                    label="start", zorder=6)  # fmt: skip
    end = ax.plot(theta[-1], rate[-1], "s", color="tab:red", ms=7, label="end", zorder=5)
    eq = ax.plot(0.0, 0.0, "+", color="k", ms=12, mew=2, label="equilibrium", zorder=4)
    ax.legend(handles=[*start, *end, *eq], loc="upper right")
    ax.set_xlabel(info.label("theta - theta_s"))
    ax.set_ylabel(info.label("d theta / d(omega t)"))
    return "pitch phase plane, coloured by time"


SHAPE_TIMES = 5  # the instants a shape plot draws, the run's start and end among them


def shape_plot(fig, sc, res, twin) -> str | None:
    """Draw a massive tether's nodes in the orbit plane and across it at SHAPE_TIMES instants
    into fig; its caption, None without a twin or for the paper's tether. The FMU gives the
    subsatellite's state only: the nodes are the core's simulate of the same case (``twin``,
    the in-process twin of the scenario test), and the caption says how far its subsatellite
    is from the FMU's."""
    if twin is None or twin.params.segments == 1:
        return None
    p = twin.params
    rows = np.unique(np.linspace(0, len(twin.time_s) - 1, SHAPE_TIMES).round().astype(int))
    t = twin.time_s[rows]
    nodes = node_positions_m(p, t, twin.states[rows]).reshape(len(rows), -1, 3) / 1e3
    ax_in, ax_out = fig.subplots(1, 2, sharey=True)
    colours = mpl_colours(len(rows))
    T = 2.0 * math.pi / p.omega
    for k, c in zip(range(len(rows)), colours):
        label = f"orbit {t[k] / T:.2f}"
        ax_in.plot(nodes[k, :, 1], nodes[k, :, 0], "o-", ms=2.5, lw=1, color=c, label=label)
        ax_out.plot(nodes[k, :, 2], nodes[k, :, 0], "o-", ms=2.5, lw=1, color=c)
    ax_in.invert_yaxis()  # x points down, to the Earth: the subsatellite below the orbiter
    ax_in.set_xlabel("y, along track [km]")
    ax_out.set_xlabel("z, across the orbit plane [km]")
    ax_in.set_ylabel("x, below the orbiter [km]")
    ax_in.set_aspect("equal", adjustable="datalim")
    ax_out.legend(*ax_in.get_legend_handles_labels(), loc="best", fontsize="small")
    # the twin's subsatellite against the FMU's at the same instants
    fmu = np.column_stack([np.interp(t, res.time_s, res[f"{sc.tether}.{v}"]) for v in "xyz"])
    gap = float(np.abs(fmu - nodes[:, -1, :] * 1e3).max())
    agree = "equals the FMU's" if gap == 0.0 else f"is within {gap:.3g} m of the FMU's"
    return (
        f"the tether's {p.segments} segments in the orbit plane and across it at "
        f"{len(rows)} instants; the nodes from the core's simulate of this case, whose "
        f"subsatellite {agree} there"
    )


STRING_MODES_DRAWN = 3  # the string modes drawn in each plane, beside pitch or roll


def shape_modes_figure(shape, basis, title: str | None = None):
    """A massive tether's static shape and its slowest modes (``tethersat linear --plot``):
    its bow off the chord and its tension along it, then pitch and the first string modes in
    the orbit plane and roll and the first ones across it, each node's motion across the
    tether. Returns the figure (Agg, no pyplot) and its caption.

    Args:
        shape: tethersat.analysis.shape.Shape.
        basis: its tethersat.analysis.shape.ModalBasis.
        title: the figure's title (by default the length and the number of segments).
    """
    p = shape.params
    if title is None:
        title = f"{p.length_m / 1e3:g} km, {p.segments} segments: the static shape and the modes"
    L = p.length_m
    chord = shape.nodes[-1] / np.linalg.norm(shape.nodes[-1])
    along_km = shape.nodes @ chord * L / 1e3
    # in the orbit plane, off the chord: > 0 toward +y (against the orbital velocity)
    bow_m = (shape.nodes[:, 1] * chord[0] - shape.nodes[:, 0] * chord[1]) * L
    mpl = matplotlib_api()
    with mpl.style.context(STYLE):
        fig = mpl.figure(figsize=(FIGSIZE[0], 6.5))
        (ax_bow, ax_t), (ax_in, ax_out) = fig.subplots(2, 2, sharex=True)
        ax_bow.plot(along_km, bow_m, "o-", ms=2.5, color="C0")
        ax_bow.axhline(0.0, color="0.5", lw=0.8, ls="--", label="the chord")
        ax_bow.set_ylabel("off the chord, in plane [m]")
        ax_bow.legend(loc="best", fontsize="small")
        mid_km = (along_km[1:] + along_km[:-1]) / 2
        ax_t.plot(mid_km, shape.tension_N, "o-", ms=2.5, color="C1")
        ax_t.set_ylabel("tension [N]")
        shown = []
        for ax, first, prefix in ((ax_in, "pitch", "string-inplane"),
                                  (ax_out, "roll", "string-outofplane")):  # fmt: skip
            kinds = [first] + [f"{prefix}-{r}" for r in range(1, STRING_MODES_DRAWN + 1)]
            for k, kind in enumerate(kinds):
                made = mode_shape(shape, basis, kind)
                if made is None:
                    continue
                motion, f = made
                ax.plot(along_km, motion, "o-", ms=2, color=f"C{k}", label=f"{kind}: {f:.3g} omega")
                shown.append(kind)
            ax.axhline(0.0, color="0.6", lw=0.6)
            # above the curves (each within +-1), where none runs
            ax.set_ylim(-1.15, 2.3)
            ax.set_yticks([-1.0, -0.5, 0.0, 0.5, 1.0])
            ax.legend(loc="upper center", fontsize="x-small")
            ax.set_xlabel("along the chord, from the orbiter [km]")
        ax_in.set_ylabel("in-plane motion across the tether [-]")
        ax_out.set_ylabel("motion out of the plane [-]")
        fig.suptitle(title)
    caption = (
        f"the static shape of {p.segments} segments of {L / 1e3:g} km, "
        f"{p.tether_density_kg_m * 1e3:g} kg/km"
        + (f", {p.tether_diameter_m * 1e3:g} mm" if p.tether_diameter_m else "")
        + f", under {p.mass_kg:g} kg (largest bow {shape.max_deflection_m:.4g} m), and its "
        f"modes {', '.join(shown)}: each node's motion across the tether, the largest +1"
    )
    return fig, caption


def mpl_colours(n: int) -> list:
    """n colours along viridis, early to late."""
    from matplotlib import colormaps  # deferred: reports only

    return [colormaps["viridis"](v) for v in np.linspace(0.0, 0.9, n)]


def _marks(sc, run, verdict, info: VarInfo) -> list[tuple[float, str]]:
    """(frequency [omega], label) of what applies to this variable in this case."""
    marks: list[tuple[float, str]] = []
    p = run.params if run is not None else None
    if verdict is not None:  # the orbit flown's frequencies (Floquet on inclined orbits)
        w = verdict.params.omega
        marks.append((verdict.libration_frequency_rad_s / w, "libration"))
        marks.append((verdict.elastic_frequency_rad_s / w, "elastic"))
    if p is not None and (p.eccentricity or p.inclination_rad):
        marks += [(1.0, "1 (orbit)"), (2.0, "2"), (3.0, "3")]
    if p is not None and p.inclination_rad and info.name in OUT_OF_PLANE:
        marks.append((2.0, "roll"))
    return marks


def _merged(marks, span: float) -> list[tuple[float, str]]:
    """Marks closer than 3 % of the axis span share one line and one label (no overlap)."""
    out: list[tuple[float, str]] = []
    for f, lab in sorted(marks):
        if out and f - out[-1][0] < 0.03 * span:
            out[-1] = (out[-1][0], f"{out[-1][1]}, {lab}")
        else:
            out.append((f, lab))
    return out


def spectrum_plot(fig, sc, spec, res, run, verdict) -> str | None:
    """Draw the spectrum (Figs. 2, 6, 7) into fig; its caption, None when the run is too short."""
    from matplotlib.ticker import FuncFormatter, NullLocator  # deferred: reports only

    shown, flat = _panels(sc, spec, res)
    if not shown:
        return None
    omega = run.params.omega if run is not None else None
    t = res.time_s * omega if omega else res.time_s
    fmax = float(spec.get("max_frequency_omega", MAX_FREQUENCY_OMEGA))
    f_el = verdict.elastic_frequency_rad_s / verdict.params.omega if verdict else math.inf
    sigs = [(res[i.ref] - res[i.ref][0]) * i.factor for i in shown]
    spectra = [spectrum(t, sig) for sig in sigs]
    if not ((spectra[0][0] > 0.1) & (spectra[0][0] < fmax)).any():
        return None  # a run too short to resolve any frequency in range
    # six decades below each panel's highest peak in range: the rest is window leakage
    floors = [amp[(f > 0.1) & (f < fmax)].max() * 1e-6 for f, amp in spectra]
    # the elastic peak beyond the range gets a panel of its own, where it stands above the floor
    # a decimated long run may not resolve the elastic band at all: drawn without it
    nyquist = min(float(f[-1]) for f, _ in spectra)
    inset = (
        f_el > fmax
        and math.isfinite(f_el)
        and 1.1 * f_el < nyquist
        and any(
            amp[(f > 0.9 * f_el) & (f < 1.1 * f_el)].max() > 10.0 * fl
            for (f, amp), fl in zip(spectra, floors)
        )
    )
    grid = fig.add_gridspec(len(shown), 2 if inset else 1, width_ratios=[4, 1] if inset else [1])
    axes: list[tuple[Any, Any]] = []
    for r, info in enumerate(shown):
        ax = fig.add_subplot(grid[r, 0], sharex=axes[0][0] if axes else None)
        axe = fig.add_subplot(grid[r, 1], sharey=ax) if inset else None
        axes.append((ax, axe))
        (f, amp), floor = spectra[r], floors[r]
        near = f <= 1.02 * fmax  # draw what the axes show: the spectrum runs to Nyquist
        ax.semilogy(f[near], np.maximum(amp[near], floor))
        # six decades and more: the decades alone; minor ticks there would be ~80 tick
        # objects a panel, most of a figure's drawing time, and a comb the eye cannot read
        ax.yaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_major_formatter(FuncFormatter(decade_label))
        ax.set_xlim(0.0, fmax)
        ax.set_ylim(bottom=floor)
        what = info.name if info.inst == sc.tether else info.ref
        ax.set_ylabel(info.label(f"{what} - {what}(0)"), fontsize=9)
        marks = _merged(_marks(sc, run, verdict, info), fmax)
        panels = [(ax, 0.0, fmax)]
        if axe is not None:
            panels.append((axe, 0.8 * f_el, 1.2 * f_el))
        texts = []
        for fm, lab in marks:  # this case's frequencies: labels at the foot, peaks stay clear
            for a, lo, hi in panels:
                if lo <= fm <= hi:
                    a.axvline(fm, color="0.3", ls=":", lw=0.9)
                    texts.append(
                        a.text(
                            fm,
                            0.03,
                            f"{lab} ",
                            rotation=90,
                            va="bottom",
                            ha="right",
                            fontsize=7,
                            color="0.25",
                            transform=a.get_xaxis_transform(),
                        )
                    )
        T = float(t[-1] - t[0])  # the peaks of the spectrum drawn, not computed again
        peaks = peaks_of(f, amp, T, n_peaks=4, min_freq=0.3)
        if axe is not None:  # the elastic peak: the largest within 10 % of its frequency
            peaks += [
                pk
                for pk in peaks_of(f, amp, T, n_peaks=1, min_freq=0.9 * f_el)
                if pk[0] < 1.1 * f_el
            ]
        top = floor
        for fp, ap in peaks:
            for a, lo, hi in panels:
                if lo < fp < hi:
                    top = max(top, ap)
                    a.plot(fp, ap, "v", color="tab:red", ms=4)
                    texts.append(
                        a.annotate(
                            f"{fp:.3g}",
                            (fp, ap),
                            xytext=(0, 4),
                            textcoords="offset points",
                            ha="center",
                            va="bottom",
                            fontsize=7,
                            color="tab:red",
                        )
                    )
        # head room above the highest peak for its label (three decades on a log axis)
        ax.set_ylim(floor, max(top, amp[f <= fmax].max()) * 1e3 ** (1 / 3) * 3)
        if axe is not None:
            win = (f >= 0.78 * f_el) & (f <= 1.22 * f_el)
            axe.semilogy(f[win], np.maximum(amp[win], floor))
            axe.yaxis.set_minor_locator(NullLocator())
            axe.set_xlim(0.8 * f_el, 1.2 * f_el)
            axe.tick_params(labelleft=False)
        for tx in texts:
            tx.set_in_layout(False)
    axes[-1][0].set_xlabel("frequency [omega]" if omega else "frequency [rad/s]")
    if inset:
        axes[-1][1].set_xlabel("elastic [omega]")
    for ax, axe in axes[:-1]:
        ax.tick_params(labelbottom=False)
        if axe is not None:
            axe.tick_params(labelbottom=False)
    caption = (
        "amplitude spectra (Hann window) of "
        + ", ".join(i.ref for i in shown)
        + "; measured peaks in red with their frequency, this case's frequencies dotted"
    )
    if math.isfinite(f_el) and 1.1 * f_el >= nyquist:
        caption += (
            f"; the elastic mode ({f_el:.3g} omega) lies above the record's Nyquist frequency "
            f"({nyquist:.3g} omega, the kept samples of a long run): not resolved, not drawn"
        )
    elif math.isfinite(f_el) and f_el > fmax and not inset:
        caption += f"; the elastic mode ({f_el:.3g} omega) is not excited above the leakage"
    if flat:
        caption += "; " + ", ".join(flat) + " constant throughout (not drawn)"
    return caption


def _bbox(fig, t):
    return t.get_window_extent(fig.canvas.get_renderer())


def declutter(fig) -> None:
    """Lift each annotation (a measured peak's label) until it overlaps no other text of its
    axes: labels never cover each other. The layout is kept as this draw made it (the
    annotations are out of it): saving does not lay the figure out a second time."""
    fig.draw_without_rendering()  # the layout, without rasterizing
    fig.set_layout_engine("none")
    for ax in fig.axes:
        placed = [_bbox(fig, t) for t in ax.texts if not hasattr(t, "xyann")]
        for t in [t for t in ax.texts if hasattr(t, "xyann")]:
            for _ in range(40):
                b = _bbox(fig, t)
                if not any(b.overlaps(p) for p in placed):
                    break
                dx, dy = t.xyann
                t.xyann = (dx, dy + 0.75 * b.height * 72.0 / fig.dpi)
            placed.append(_bbox(fig, t))


def overlapping_texts(fig) -> list[tuple[str, str]]:
    """Pairs of texts in one axes whose boxes overlap (what ``declutter`` prevents), and
    pairs of the figure's axis labels that do (a long label of a short panel runs into the
    next one's), and a y label taller than its panel (``(label, "its panel")``); the tests
    check every figure with it."""
    fig.draw_without_rendering()  # the layout, without rasterizing
    labels = [a.yaxis.label for a in fig.axes] + [a.xaxis.label for a in fig.axes]
    pairs = []
    for a in fig.axes:
        box, panel = _bbox(fig, a.yaxis.label), a.get_window_extent(fig.canvas.get_renderer())
        if a.get_ylabel() and (box.y0 < panel.y0 - 1.0 or box.y1 > panel.y1 + 1.0):
            pairs.append((a.get_ylabel(), "its panel"))
    for group in [list(ax.texts) for ax in fig.axes] + [labels]:
        ts = [t for t in group if t.get_visible() and t.get_text().strip()]
        boxes = [_bbox(fig, t) for t in ts]
        for i in range(len(ts)):
            for j in range(i + 1, len(ts)):
                if boxes[i].overlaps(boxes[j]):
                    pairs.append((ts[i].get_text(), ts[j].get_text()))
    return pairs


# --- sweeps -----------------------------------------------------------------------------------


STABLE_WHEN_POSITIVE = ("routh_discriminant",)
METRIC_DISPLAY = {"critical_length_m": ("km", 1e-3)}  # metric -> (unit drawn, factor from SI)


def metric_label(m: str) -> str:
    """A sweep metric's axis label with its unit."""
    name, unit = split_key(m)
    names = {
        "growth_rate": "growth rate",
        "routh_discriminant": "Routh discriminant R",
        "delta_z": "max |z - z(0)|",
        "delta_y_ratio": "Delta y_e ratio",
        "critical_length": "critical tether length (the libration turns unstable)",
    }
    unit = METRIC_DISPLAY.get(m, (unit, 1.0))[0]
    return f"{names.get(name, name)} [{unit or '-'}]"


def _region_labels(ax, xs, ys, stable_mask):
    """'stable' and 'unstable' written inside each region, where it is widest."""
    from scipy.ndimage import distance_transform_edt  # deferred: 0.3 s, sweep plots only

    for mask, text in ((stable_mask, "stable"), (~stable_mask, "unstable")):
        if not mask.any():
            continue
        d = distance_transform_edt(np.pad(mask, 1))[1:-1, 1:-1]
        j, i = np.unravel_index(np.argmax(d), d.shape)
        ax.text(
            xs[i],
            ys[j],
            text,
            ha="center",
            va="center",
            fontsize=12,
            weight="bold",
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8},
        )


PAPER_MARK = (
    f"the paper: R = 0 at {PAPER_CRITICAL_LENGTH_M / 1e3:g} km for {PAPER_CRITICAL_MASS_KG:g} kg "
    "(Fig. 3, US76)"
)


def _paper_axes(sweep) -> tuple[str, str] | None:
    """The grid keys of the tether's length and mass when the sweep's case is the paper's but
    for them and the air (the critical length is the circular equatorial one whatever the
    orbit): then its plots mark the paper's critical length; else None."""
    t = sweep.scenario.tether
    if t is None:
        return None
    keys = (f"{t}.l_u", f"{t}.m")
    varied = set(sweep.grid) | {k for case in sweep.cases for k in case if k != "case"}
    if any(k.partition(".")[0] == t and k not in keys for k in varied):
        return None
    p = tether_params(sweep.scenario)[0]
    if p.with_(eccentricity=0.0, inclination_rad=0.0) != SystemParams(
        length_m=p.length_m, mass_kg=p.mass_kg
    ):
        return None
    return keys


def sweep_plots(sweep, records: list[dict], out: Path) -> list[Path]:
    """One PNG a metric (``sweep_figures``)."""
    mpl = matplotlib_api()
    paths = []
    with mpl.style.context(STYLE):
        for m, fig in sweep_figures(sweep, records):
            p = out / f"sweep_{m}.png"
            fig.savefig(p)
            paths.append(p)
    return paths


def sweep_figures(sweep, records: list[dict]):
    """(metric, figure) for each metric: a map over two axes (symmetric-log colour, the R = 0
    boundary, the stable and unstable sides named) or lines over the first axis."""
    import matplotlib  # deferred: 0.5 s to import, for reports only

    mpl = matplotlib_api()
    axes_ = list(sweep.grid)
    kind = sweep.plot or (
        "map" if len(axes_) == 2 and all(len(v) >= 10 for v in sweep.grid.values()) else "lines"
    )
    infos = {a: var_info(sweep.scenario, a) for a in axes_}
    with mpl.style.context(STYLE):
        for m in sweep.metrics:
            fig = figure(mpl)
            ax = fig.subplots()
            if kind == "map" and len(axes_) == 2:
                ix, iy = infos[axes_[0]], infos[axes_[1]]
                xs = np.asarray(sweep.grid[axes_[0]]) * ix.factor
                ys = np.asarray(sweep.grid[axes_[1]]) * iy.factor
                Z = np.array([r[m] for r in records]).reshape(len(xs), len(ys)).T
                M = float(np.nanmax(np.abs(Z))) or 1.0
                both = np.nanmin(Z) < 0.0 < np.nanmax(Z)
                if both:  # both signs over decades: a symmetric log scale, linear near zero
                    pos, neg = float(np.nanmax(Z)), -float(np.nanmin(Z))
                    lin = max(1e-3 * min(pos, neg), 1e-9 * M)  # the smaller side still shows
                    norm = matplotlib.colors.SymLogNorm(linthresh=lin, vmin=-M, vmax=M)
                    # red where the configuration is unstable: R > 0 is stable, a growth rate
                    # > 0 unstable
                    cmap = "RdBu" if m in STABLE_WHEN_POSITIVE else "RdBu_r"
                else:
                    norm, cmap = None, "viridis"
                im = ax.pcolormesh(xs, ys, Z, shading="auto", norm=norm, cmap=cmap)
                cb = fig.colorbar(im, ax=ax, label=metric_label(m))
                if both:  # at most four decades a side, both halves ticked, and zero
                    hi, lo = int(np.floor(np.log10(M))), int(np.ceil(np.log10(lin))) + 1
                    step = max(1, -(-(hi - lo + 1) // 4))
                    ticks = [10.0**d for d in range(hi, lo - 1, -step)]
                    cb.set_ticks([-t for t in ticks] + [0.0] + ticks[::-1])
                    cb.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.0e"))
                    cb.ax.yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
                R = None
                if "routh_discriminant" in sweep.metrics:
                    R = np.array([r["routh_discriminant"] for r in records])
                    R = R.reshape(len(xs), len(ys)).T
                    stable = R > 0.0
                elif m == "growth_rate_1_s":
                    stable = Z < 0.0
                else:
                    stable = None
                if R is not None and (R > 0).any() and (R < 0).any():
                    cs = ax.contour(xs, ys, R, levels=[0.0], colors="k", linewidths=1.5)
                    ax.clabel(cs, fmt={0.0: "R = 0"}, fontsize=8)
                if stable is not None:
                    _region_labels(ax, xs, ys, stable)
                if R is not None and _paper_axes(sweep) == tuple(axes_):
                    ax.plot(PAPER_CRITICAL_LENGTH_M * ix.factor, PAPER_CRITICAL_MASS_KG * iy.factor,
                            "k*", ms=12, label=PAPER_MARK)  # fmt: skip
                    ax.legend(loc="upper right")
                ax.set_xlabel(ix.label(short=False))
                ax.set_ylabel(iy.label(short=False))
            else:
                x = axes_[0]
                others = axes_[1:]
                ix = infos[x]
                others += ["case"] if sweep.cases else []
                groups: dict[tuple, list] = {}
                for r in records:
                    groups.setdefault(tuple(r[o] for o in others), []).append((r[x], r[m]))
                mf = METRIC_DISPLAY.get(m, ("", 1.0))[1]
                for g, pts in groups.items():
                    pts.sort()
                    label = ", ".join(
                        str(v)
                        if o == "case"
                        else f"{o} = {v * infos[o].factor:g} {infos[o].unit or ''}".strip()
                        for o, v in zip(others, g)
                    )
                    ax.plot(
                        [p[0] * ix.factor for p in pts],
                        [p[1] * mf for p in pts],
                        "o-",
                        ms=3,
                        label=label or None,
                    )
                paper = _paper_axes(sweep)
                marked = m == "critical_length_m" and paper is not None and x == paper[1]
                if marked:
                    ax.plot(PAPER_CRITICAL_MASS_KG * ix.factor, PAPER_CRITICAL_LENGTH_M * mf,
                            "k*", ms=12, ls="none", label=PAPER_MARK)  # fmt: skip
                if m == "delta_z_m" and any(r[m] > 0 for r in records):
                    ax.set_yscale("log")
                ax.set_xlabel(ix.label())
                ax.set_ylabel(metric_label(m))
                if others or marked:
                    ax.legend()
            ax.set_title(f"{sweep.scenario.name}: {metric_label(m)}")
            yield m, fig
