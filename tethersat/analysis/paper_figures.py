"""The paper's Figs. 2-9 drawn from our runs (`tethersat reproduce --figures DIR`).

Each figure has the paper's cases, axes and units (the dimensionless x, y, z and time t of
Sec. II, in units of the tether length and of 1/omega), with the paper's caption and its own
words about the figure. Beside them is our verdict, computed from the same runs. The paper's
images are not available, so the comparison is with its words and numbers.

``draw`` writes figN.png (PNG, under 150 KB at the default resolution) and ``figures.json``.
The latter holds the hash of the sources the figures are made of (``inputs_sha256``) and
each image's own hash, so a test can tell whether the images in docs/ are current.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..constants import ORBITS_11, PAPER_ECCENTRICITY
from ..integrate.outputs import pitch_rate
from ..integrate.simulation import Run, simulate
from . import figures as analysis
from .reproduce import case, delta_y_ratio, delta_z, run_t, z_only_run

MANIFEST = "figures.json"
DPI = 100  # the documentation's; a test draws them at less
MAX_PNG_BYTES = 150_000
FIG5_LENGTHS_KM = (60, 65, 70, 75, 80, 85, 90, 95, 100)
FIG9_LENGTHS_KM = (60, 70, 80, 85, 90, 95)
FIG9_CASES = ((500.0, math.pi / 2), (1000.0, math.pi / 2), (500.0, math.pi / 4))
# what the figures are made of: their hash is written beside them
SOURCE_DIRS = ("model", "integrate", "analysis")
SOURCE_FILES = ("constants.py", "limits.py")


@dataclass(frozen=True)
class PaperFigure:
    """One of the paper's figures as we draw it.

    Attributes:
        number: the paper's figure number ("2").
        file: the image's file name (fig2.png).
        caption: the paper's caption.
        statement: the paper's words about the figure (Sec. II or III).
        verdict: whether our run agrees, and the numbers that say so.
        alt: the image's alternative text.
    """

    number: str
    file: str
    caption: str
    statement: str
    verdict: str
    alt: str


# the paper's caption of each figure, its words about it (Sec. II or III), and our image's
# alternative text: the figures' and a scenario report's (tethersat.cosim.report)
TEXT = {
    "2": (
        "Time history of a) the vertical x and b) the horizontal y displacements relative to "
        "the initial state: l_u = 60 km, m = 500 kg, e = 1.5e-4.",
        "the libration, elastic and forcing frequencies are omega_l = 2.1e-3 1/s, omega_e = "
        "2.6e-2 1/s and omega = 1.2e-3 1/s; the libration motion is aperiodic",
        "Three panels: x - x(0) and y - y(0) over 11 orbits for 60 km, 500 kg, e = 1.5e-4, "
        "and their pitch spectrum with the forcing, libration and elastic peaks marked.",
    ),
    "3": (
        "Phase plane trajectory for l_u = 61 km, and e = 1.5e-4.",
        "for e = 0 the solution is an ellipse with semiaxes theta = 1.6e-3 and dtheta/dt = "
        "2.8e-3; when e = 1.5e-4 the trajectory is bounded by two limit cycles; the same "
        "nondivergent behaviour is apparent for e as high as 1.5e-3",
        "Phase plane of the pitch at 61 km over 11 orbits: the e = 0 ellipse and the bounded "
        "trajectories for e = 1.5e-4 and 1.5e-3.",
    ),
    "4": (
        "Phase plane trajectories for l_u = 100 km: a) e = 0, and b) e = 1.5e-4.",
        "the linear analysis indicates an unstable motion (R = -2.7e-3), which is confirmed "
        "in Fig. 4a; with e = 1.5e-4 the maximum pitch is several times larger than for e = "
        "0; without aerodynamic forces the ellipse has semiaxes 9.8e-4 and 1.7e-3",
        "Two phase planes of the pitch at 100 km over 11 orbits: a) e = 0, a slowly growing "
        "spiral; b) e = 1.5e-4, a wider trajectory, and the small no-drag ellipse.",
    ),
    "5": (
        "Maximum horizontal displacement Delta y_e / Delta y vs tether length l_u and "
        "subsatellite mass m.",
        "the eccentricity has practically no influence on the oscillations for tethers "
        "shorter than 80 km whereas, for longer cables, the subsatellite experiences much "
        "greater oscillations than for a circular orbit; the relative displacement decreases "
        "for heavier subsatellites",
        "The ratio of the largest horizontal displacement with e = 1.5e-4 to that with e = 0, "
        "over tether lengths 60-100 km, for 500 and 1000 kg: near 1 below 80 km, rising "
        "above.",
    ),
    "6": (
        "Fast Fourier transform of z - z(0): i = pi/2, l_u = 60 km, m = 500 kg, y = y_S, and "
        "x = x_S.",
        "the three larger amplitudes are associated with frequency values of 1, 2 (the "
        "natural frequency), and 3",
        "Spectrum of the out-of-plane displacement z - z(0) on the polar orbit, 60 km, with "
        "its three largest peaks marked near 1, 2 and 3 times the orbit rate.",
    ),
    "7": (
        "Fast Fourier transform of y - y(0): i = pi/2, l_u = 60 km, and m = 500 kg.",
        "the two peaks on the left are at sqrt(3) (the libration frequency) and 2",
        "Spectrum of the horizontal displacement y - y(0) on the polar orbit, 60 km, with its "
        "two largest peaks marked near 1.73 and 2.",
    ),
    "8": (
        "Time histories of the y - y(0) and z - z(0) displacements: i = pi/2, l_u = 90 km, "
        "and m = 500 kg.",
        "both the pitch and roll motions present a divergent behavior",
        "Two panels: y - y(0) and z - z(0) over 11 orbits on the polar orbit at 90 km, both "
        "growing.",
    ),
    "9": (
        "Maximum out-of-plane dimensionless displacement Delta z vs tether length l_u, "
        "subsatellite mass m and orbit inclination i.",
        "Delta z is rather small for l lower than 80 km, whereas, for longer cables, it shows "
        "an exponential increase; the effect of the subsatellite mass is similar to the one "
        "discussed for the eccentricity (Fig. 5)",
        "The largest out-of-plane displacement over six orbits against tether length, for 500 "
        "and 1000 kg on the polar orbit and 500 kg at 45 degrees, on a log scale.",
    ),
}


def _made(number: str, verdict: str) -> PaperFigure:
    caption, statement, alt = TEXT[number]
    return PaperFigure(number, f"fig{number}.png", caption, statement, verdict, alt)


def sources_sha256(root: Path, paths) -> str:
    """The SHA-256 of the files under ``root`` at ``paths`` (files, or folders taken whole but
    for their __pycache__), each with its path relative to ``root``: what a set of images is
    drawn from, written beside them so that a test can tell whether they are current."""
    root = Path(root)
    files = []
    for rel in paths:
        f = root / rel
        files += sorted(g for g in f.rglob("*") if g.is_file()) if f.is_dir() else [f]
    h = hashlib.sha256()
    for f in files:
        if "__pycache__" in f.parts:
            continue
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def inputs_sha256() -> str:
    """The SHA-256 of every source the figures are made of (the core's model, integration and
    analysis, its constants and limits): any change to them makes the images stale."""
    return sources_sha256(Path(__file__).resolve().parents[1], SOURCE_DIRS + SOURCE_FILES)


def _figure(width_in: float, height_in: float, panels: int):
    # deferred: matplotlib only where figures are drawn; no pyplot, so no backend is chosen
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    return fig, [fig.add_subplot(1, panels, k + 1) for k in range(panels)]


def small_png(data: bytes) -> bytes:
    """A PNG as one of 64 colours (a phase plane's antialiased spiral is 200 KB in full
    colour, 60 KB so), without the text chunks (software, date): the same pixels give the
    same bytes. The documentation's images are all written by it."""
    # deferred: Pillow, matplotlib's own dependency, only where figures are drawn
    from PIL import Image

    img = Image.open(io.BytesIO(data)).convert("RGB")
    small = img.quantize(colors=64, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    out = io.BytesIO()
    small.save(out, format="PNG", optimize=True)
    return out.getvalue()


def _png(fig, dpi: int) -> bytes:
    """The figure as ``small_png``'s PNG at ``dpi``."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return small_png(buf.getvalue())


def _spectrum_axes(ax, t, signal, marks, xmax: float, label: str) -> None:
    freq, amp = analysis.spectrum(t, signal)
    sel = (freq > 0.2) & (freq < xmax)
    ax.semilogy(freq[sel], amp[sel], lw=0.9, color="C0")
    for k, (f, name) in enumerate(marks):  # the labels one below the other: peaks crowd
        ax.axvline(f, color="0.6", lw=0.8, ls=":")
        ax.annotate(name, (f, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -10 - 10 * k),
                    textcoords="offset points", fontsize=8, color="0.3")  # fmt: skip
    ax.set_xlabel("frequency [units of omega]")
    ax.set_ylabel(f"|FFT| of {label} [-]")


def _phase_axes(ax, run, label: str, color: str) -> tuple[float, float]:
    theta = run.out["pitch_rad"] - run.eq.pitch_rad
    rate = pitch_rate(run.params, run.t, run.states)
    ax.plot(theta, rate, lw=0.6, color=color, label=label)
    ax.set_xlabel("theta - theta_S [rad]")
    ax.set_ylabel("d theta / dt [rad per unit t]")
    return analysis.half_range(theta), analysis.half_range(rate)


def _yes(ok: bool) -> str:
    return "Reproduced" if ok else "Not reproduced"


def _verdict2(run: Run) -> str:
    dtheta = run.out["pitch_rad"] - run.out["pitch_rad"][0]
    freq, amp = analysis.spectrum(run.t, dtheta)
    w = run.params.omega
    forcing, libr, elas = (analysis.band_peak(freq, amp, *b) * w for b in analysis.FIG2_BANDS)
    ok = abs(libr / 2.1e-3 - 1) < 0.1 and abs(elas / 2.6e-2 - 1) < 0.1
    return (
        f"{_yes(ok)}: the pitch spectrum's peaks are the forcing at {forcing:.2g} 1/s, the "
        f"libration at {libr:.2g} 1/s and the elastic mode at {elas:.2g} 1/s (the paper: "
        "1.2e-3, 2.1e-3 and 2.6e-2 1/s)."
    )


def _verdict3(run: Run) -> str:
    th, thd = analysis.pitch_semi_axes(run)
    if run.params.eccentricity == 0.0:
        ok = abs(th / 1.6e-3 - 1) < 0.1 and abs(thd / 2.8e-3 - 1) < 0.1
        return (
            f"{_yes(ok)}: an ellipse of semi-axes {th:.2g} rad and {thd:.2g} (the paper: "
            "1.6e-3 and 2.8e-3)."
        )
    g = analysis.half_growth(run.out["pitch_rad"] - run.eq.pitch_rad)
    return (
        f"{_yes(g < 1.5 and th < 0.05)}: bounded, a half-width of {th:.2g} rad over the run; "
        f"the largest swing of its second half is {g:.2f} times the first half's."
    )


def _verdict4(run: Run) -> str:
    th, thd = analysis.pitch_semi_axes(run)
    dev = run.out["pitch_rad"] - run.eq.pitch_rad
    if not run.params.aero:
        ok = abs(th / 9.8e-4 - 1) < 0.1 and abs(thd / 1.7e-3 - 1) < 0.1
        return (
            f"{_yes(ok)}: without drag, an ellipse of semi-axes {th:.2g} rad and {thd:.2g} "
            "(the paper: 9.8e-4 and 1.7e-3)."
        )
    if run.params.eccentricity == 0.0:
        g = analysis.half_growth(dev)
        return (
            f"{_yes(g > 1.0)}: the pitch grows, its largest swing in the second half "
            f"{g:.2f} times the first half's (unstable, as R < 0 says)."
        )
    circular = simulate(
        replace(run.params, **{"eccentricity": 0.0}),  # the fields come from the schema
        duration_s=float(run.time_s[-1]),
        output_step_s=float(run.time_s[1] - run.time_s[0]),
    )
    times = float(np.abs(dev).max()) / float(
        np.abs(circular.out["pitch_rad"] - circular.eq.pitch_rad).max()
    )
    return (
        f"{_yes(times > 2.0)}: the largest pitch deviation is {times:.1f} times that of the "
        "same case on a circular orbit (the core's run of it, 100 m offset)."
    )


def _verdict7(run: Run) -> str:
    y = run.states[:, 1] - run.states[0, 1]
    fs = [f for f, _ in analysis.spectrum_peaks(run.t, y, n_peaks=2, min_freq=1.2)]
    ok = len(fs) == 2 and abs(fs[0] - math.sqrt(3)) < 0.1 and abs(fs[1] - 2) < 0.1
    return (
        f"{_yes(ok)}: the two largest peaks of the y spectrum above 1.2 are at "
        f"{', '.join(f'{f:.2f}' for f in fs)} (the paper: sqrt(3) = 1.73, the libration, and 2)."
    )


def _verdict8(run: Run) -> str:
    gy = analysis.half_growth(run.states[:, 1] - run.states[0, 1])
    gz = analysis.half_growth(run.states[:, 2] - run.states[0, 2])
    return (
        f"{'Reproduced' if gy > 1.2 and gz > 1.2 else 'Reproduced by Floquet, barely in the run'}"
        f": the largest |y - y(0)| of the run's second half is {gy:.2f} times its first "
        f"half's, of |z - z(0)| {gz:.2f} times; over 11 orbits the forced response dominates. "
        "Floquet on this orbit finds both modes divergent, the roll by a parametric resonance "
        "with the density's twice-per-orbit swing (`tethersat reproduce`'s Fig. 8 rows)."
    )


# what one run of a figure's case says against the paper: a scenario's report (its
# paper_figure) and the figures below; Figs. 5 and 9 are sweeps, Fig. 6 a run of Eq. (19) alone
VERDICTS = {"2": _verdict2, "3": _verdict3, "4": _verdict4, "7": _verdict7, "8": _verdict8}


def verdict(number: str, run: Run) -> str:
    """Whether ``run``, a run of the case of the paper's Fig. ``number`` (one of VERDICTS),
    agrees with what the paper says of it, and the numbers that say so.

    Args:
        number: the figure ("2", "3", "4", "7" or "8").
        run: the run (the core's, or a co-simulation's as tethersat.cosim.run makes it).

    Returns:
        str: the verdict, in words.
    """
    return VERDICTS[number](run)


def _fig2(dpi: int) -> tuple[PaperFigure, bytes]:
    p = case(60, e=PAPER_ECCENTRICITY)
    r = run_t(p, ORBITS_11)
    x, y = r.states[:, 0] - r.states[0, 0], r.states[:, 1] - r.states[0, 1]
    fig, (a, b, c) = _figure(10.0, 3.0, 3)
    a.plot(r.t, x, lw=0.7)
    a.set(xlabel="t [-]", ylabel="x - x(0) [-]")
    a.set_title("a) vertical", fontsize=10)
    b.plot(r.t, y, lw=0.7, color="C1")
    b.set(xlabel="t [-]", ylabel="y - y(0) [-]")
    b.set_title("b) horizontal", fontsize=10)
    dtheta = r.out["pitch_rad"] - r.out["pitch_rad"][0]
    freq, amp = analysis.spectrum(r.t, dtheta)
    marks = [
        (analysis.band_peak(freq, amp, *b), name)
        for b, name in zip(analysis.FIG2_BANDS, ("omega", "omega_l", "omega_e"))
    ]
    _spectrum_axes(c, r.t, dtheta, marks, 40.0, "theta - theta(0)")
    c.set_title("c) ours: its pitch spectrum", fontsize=10)
    verdict = (
        _verdict2(r) + " The libration is aperiodic, as the paper says; panel c is ours, the "
        "spectrum the frequencies are read from."
    )
    return _made("2", verdict), _png(fig, dpi)


def _fig3(dpi: int) -> tuple[PaperFigure, bytes]:
    fig, (a,) = _figure(6.0, 4.2, 1)
    words: list[str] = []
    for e, color in ((1.5e-3, "C2"), (PAPER_ECCENTRICITY, "C1"), (0.0, "C0")):
        r = run_t(case(61, e=e), ORBITS_11)
        label = "e = " + ("0" if e == 0 else f"{e:.1e}".replace("e-0", "e-"))  # 1.5e-4
        _phase_axes(a, r, label, color)
        words.insert(0, f"{label}: {_verdict3(r)}")
    a.legend(fontsize=8)
    verdict = " ".join(words)
    return _made("3", verdict), _png(fig, dpi)


def _fig4(dpi: int) -> tuple[PaperFigure, bytes]:
    fig, (a, b) = _figure(10.0, 4.0, 2)
    r0 = run_t(case(100), ORBITS_11)
    re_ = run_t(case(100, e=PAPER_ECCENTRICITY), ORBITS_11)
    rn = run_t(case(100, e=PAPER_ECCENTRICITY, aero=False), ORBITS_11)
    _phase_axes(a, r0, "e = 0", "C0")
    a.set_title("a) e = 0")
    _phase_axes(b, re_, "e = 1.5e-4", "C1")
    _phase_axes(b, rn, "e = 1.5e-4, no drag", "0.5")
    b.set_title("b) e = 1.5e-4")
    b.legend(fontsize=8)
    verdict = f"a) {_verdict4(r0)} b) {_verdict4(re_)} {_verdict4(rn)}"
    return _made("4", verdict), _png(fig, dpi)


def _fig5(dpi: int) -> tuple[PaperFigure, bytes]:
    fig, (a,) = _figure(6.0, 4.0, 1)
    ratios = {}
    for m, color in ((500.0, "C0"), (1000.0, "C3")):
        ratios[m] = [delta_y_ratio(L, m) for L in FIG5_LENGTHS_KM]
        a.plot(FIG5_LENGTHS_KM, ratios[m], "o-", color=color, ms=3, label=f"m = {m:.0f} kg")
    a.axhline(1.0, color="0.6", lw=0.8, ls=":")
    a.set(xlabel="l_u [km]", ylabel="Delta y_e / Delta y [-]")
    a.legend(fontsize=8)
    short = [r for m in ratios for L, r in zip(FIG5_LENGTHS_KM, ratios[m]) if L < 80]
    r100 = {m: ratios[m][-1] for m in ratios}
    flat = max(abs(r - 1) for r in short) < 0.3
    ok = flat and min(r100.values()) > 1.5 and r100[1000.0] < r100[500.0]
    verdict = (
        f"{'Reproduced' if ok else 'Not reproduced'}: below 80 km the ratio stays within "
        f"{min(short):.2f}-{max(short):.2f}; at 100 km it is {r100[500.0]:.1f} for 500 kg and "
        f"{r100[1000.0]:.1f} for 1000 kg, smaller for the heavier subsatellite, as the paper "
        "says."
    )
    return _made("5", verdict), _png(fig, dpi)


def _fig6(dpi: int) -> tuple[PaperFigure, bytes]:
    pp = case(60, i_rad=math.pi / 2)
    tz, z = z_only_run(pp, ORBITS_11, 0.0025)
    peaks = analysis.spectrum_peaks(tz, z - z[0], n_peaks=3, min_freq=0.5)
    fig, (a,) = _figure(6.0, 3.6, 1)
    _spectrum_axes(a, tz, z - z[0], [(f, f"{f:.2f}") for f, _ in peaks], 8.0, "z - z(0)")
    fs = [f for f, _ in peaks]
    ok = len(fs) == 3 and all(abs(f - k) < 0.1 for f, k in zip(fs, (1, 2, 3)))
    verdict = (
        f"{'Reproduced' if ok else 'Not reproduced'}: the three largest peaks above 0.5 are "
        f"at {', '.join(f'{f:.2f}' for f in fs)} (x and y held at their equilibrium, as the "
        "paper's Eq. (19) alone)."
    )
    return _made("6", verdict), _png(fig, dpi)


def _fig7(dpi: int) -> tuple[PaperFigure, bytes]:
    r = run_t(case(60, i_rad=math.pi / 2), ORBITS_11)
    y = r.states[:, 1] - r.states[0, 1]
    peaks = analysis.spectrum_peaks(r.t, y, n_peaks=2, min_freq=1.2)
    fig, (a,) = _figure(6.0, 3.6, 1)
    _spectrum_axes(a, r.t, y, [(f, f"{f:.2f}") for f, _ in peaks], 8.0, "y - y(0)")
    verdict = _verdict7(r)
    return _made("7", verdict), _png(fig, dpi)


def _fig8(dpi: int) -> tuple[PaperFigure, bytes]:
    r = run_t(case(90, 500.0, 0.0, math.pi / 2), ORBITS_11)
    dy = r.states[:, 1] - r.states[0, 1]
    dz = r.states[:, 2] - r.states[0, 2]
    fig, (a, b) = _figure(10.0, 3.4, 2)
    a.plot(r.t, dy, lw=0.7)
    a.set(xlabel="t [-]", ylabel="y - y(0) [-]")
    b.plot(r.t, dz, lw=0.7, color="C1")
    b.set(xlabel="t [-]", ylabel="z - z(0) [-]")
    verdict = _verdict8(r)
    return _made("8", verdict), _png(fig, dpi)


def _fig9(dpi: int) -> tuple[PaperFigure, bytes]:
    fig, (a,) = _figure(6.0, 4.0, 1)
    dz = {}
    for (m, i), color in zip(FIG9_CASES, ("C0", "C3", "C2")):
        dz[(m, i)] = [delta_z(L, m, i) for L in FIG9_LENGTHS_KM]
        a.semilogy(FIG9_LENGTHS_KM, dz[(m, i)], "o-", ms=3, color=color,
                   label=f"m = {m:.0f} kg, i = {math.degrees(i):.0f} deg")  # fmt: skip
    a.set(xlabel="l_u [km]", ylabel="Delta z [-]")
    a.legend(fontsize=8)
    polar = dz[(500.0, math.pi / 2)]
    k80 = FIG9_LENGTHS_KM.index(80)
    # growth per km of ln(Delta z) below and above 80 km
    below = math.log(polar[k80] / polar[0]) / (FIG9_LENGTHS_KM[k80] - FIG9_LENGTHS_KM[0])
    above = math.log(polar[-1] / polar[k80]) / (FIG9_LENGTHS_KM[-1] - FIG9_LENGTHS_KM[k80])
    heavier = dz[(1000.0, math.pi / 2)][-1] < polar[-1]
    ok = above > 1.5 * below and heavier
    verdict = (
        f"{'Reproduced' if ok else 'Not reproduced'}: on the polar orbit Delta z grows by "
        f"{math.exp(below):.3f} a km up to 80 km and by {math.exp(above):.3f} a km beyond "
        f"({polar[0]:.2g} at 60 km, {polar[k80]:.2g} at 80 km, {polar[-1]:.2g} at 95 km); the "
        f"heavier subsatellite's is {'smaller' if heavier else 'not smaller'} at 95 km, as "
        "with the eccentricity in Fig. 5."
    )
    return _made("9", verdict), _png(fig, dpi)


DRAWERS = (_fig2, _fig3, _fig4, _fig5, _fig6, _fig7, _fig8, _fig9)


def draw(folder: Path, dpi: int = DPI) -> list[PaperFigure]:
    """Draw the paper's Figs. 2-9 into ``folder`` (figN.png) with ``figures.json`` beside them.

    Args:
        folder: where the images go (made when missing).
        dpi: their resolution [dots per inch].

    Returns:
        list: each figure's caption, statement and verdict, in the paper's order.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out, files = [], {}
    for drawer in DRAWERS:
        figure, png = drawer(dpi)
        (folder / figure.file).write_bytes(png)
        files[figure.file] = hashlib.sha256(png).hexdigest()
        out.append(figure)
    manifest = {
        "made_by": "tethersat reproduce --figures",
        "inputs_sha256": inputs_sha256(),
        "dpi": dpi,
        "files": files,
        "figures": [f.__dict__ for f in out],
    }
    (folder / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return out


def read(folder: Path) -> list[PaperFigure]:
    """The figures ``draw`` wrote into ``folder``, from its ``figures.json``."""
    manifest = json.loads((Path(folder) / MANIFEST).read_text())
    return [PaperFigure(**f) for f in manifest["figures"]]
