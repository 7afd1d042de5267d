"""Plots (matplotlib, headless) and the HTML report of a scenario run."""

from __future__ import annotations

import html
import json
from dataclasses import replace
from pathlib import Path

from ..analysis import spectrum
from ..simulation import Run, pitch_rate


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    # Agg renders a long path in pieces of this many vertices: a phase plane that loops over
    # itself thousands of times then costs ~10 MB instead of ~100 MB while it is drawn
    matplotlib.rcParams["agg.path.chunksize"] = 2000
    import matplotlib.pyplot as plt

    return plt


def _default_plots(sc):
    if sc.tether is None:
        return [{"kind": "time", "variables": list(sc.record)}] if sc.record else []
    t = sc.tether
    return [
        {"kind": "time", "variables": [f"{t}.pitch", f"{t}.roll", f"{t}.tension"]},
        {"kind": "phase"},
        {"kind": "spectrum", "variables": [f"{t}.pitch", f"{t}.z"]},
    ]


PLOT_SAMPLES = 20_000  # a figure 800 px wide shows no more; spectra keep a uniform grid


def _thinned(res, run):
    """The result and run at every k-th sample, k the smallest giving <= PLOT_SAMPLES."""
    k = -(-len(res.time_s) // PLOT_SAMPLES)
    if k <= 1:
        return res, run
    res = replace(res, time_s=res.time_s[::k], data={n: v[::k] for n, v in res.data.items()})
    if run is not None:
        run = Run(run.params, run.time_s[::k], run.states[::k], run.eq, samples=run.samples)
    return res, run


def plots(sc, res, run, lin, out: Path) -> list[tuple[str, str]]:
    """Write the PNGs; returns (file name, caption) pairs."""
    plt = _plt()
    res, run = _thinned(res, run)
    images = []
    for j, spec in enumerate(sc.plots or _default_plots(sc)):
        kind = spec["kind"]
        if len(res.time_s) < 8 or (kind == "phase" and run is None):
            continue
        fig = plt.figure(figsize=(8, 4.5), dpi=100)
        name = f"plot{j + 1}_{kind}.png"
        draw = {"time": _time_plot, "phase": _phase_plot}.get(kind, _spectrum_plot)
        caption = draw(fig, spec, res, run, lin)
        fig.suptitle(spec.get("title", f"{sc.name}: {caption}"), fontsize=9)
        fig.tight_layout()
        fig.savefig(out / name)
        plt.close(fig)
        images.append((name, caption))
    return images


def _time_plot(fig, spec, res, run, lin) -> str:
    vars_ = spec.get("variables", [])
    axes = fig.subplots(len(vars_), 1, sharex=True, squeeze=False)[:, 0]
    for a, v in zip(axes, vars_):
        a.plot(res.time_s / 3600.0, res[v], lw=0.8)
        a.set_ylabel(v, fontsize=8)
        a.grid(alpha=0.3)
    axes[-1].set_xlabel("time [h]")
    return "time histories: " + ", ".join(vars_)


def _phase_plot(fig, spec, res, run, lin) -> str:
    ax = fig.subplots()
    theta = run.out["pitch_rad"] - run.eq.pitch_rad
    ax.plot(theta, pitch_rate(run.params, run.t, run.states), lw=0.6)
    ax.set_xlabel("theta - theta_s [rad]")
    ax.set_ylabel("d theta / dt [omega]")
    ax.grid(alpha=0.3)
    return "pitch phase plane"


def _spectrum_plot(fig, spec, res, run, lin) -> str:
    omega = run.params.omega if run is not None else None
    t = res.time_s * omega if omega else res.time_s
    vars_ = spec.get("variables", [])
    marks = {"orbital 1": 1.0, "roll 2": 2.0}
    if lin is not None:
        marks["libration"] = lin["modes"]["libration"]["eigenvalue"][1]
        marks["elastic"] = lin["modes"]["elastic"]["eigenvalue"][1]
    axes = fig.subplots(len(vars_), 1, sharex=True, squeeze=False)[:, 0]
    for a, v in zip(axes, vars_):
        f, amp = spectrum(t, res[v] - res[v][0])
        a.semilogy(f, amp + 1e-30, lw=0.8)
        a.set_ylabel(f"|FFT| {v}", fontsize=8)
        a.grid(alpha=0.3)
        for fm in marks.values():
            a.axvline(fm, color="k", ls=":", lw=0.8)
    for label, fm in marks.items():  # labels once, on the top panel
        axes[0].text(
            fm,
            1.02,
            label,
            rotation=90,
            va="bottom",
            fontsize=7,
            transform=axes[0].get_xaxis_transform(),
        )
    axes[-1].set_xlim(0, 1.3 * max(marks.values()))
    axes[-1].set_xlabel("frequency [omega]" if omega else "frequency [rad/s]")
    return "spectra with the libration, elastic, orbital (and roll) frequencies"


def write_report(sc, res, summ, lin, images, out: Path) -> Path:
    rows = "".join(
        f"<tr><td>{html.escape(c.name)}</td><td>{html.escape(Path(c.fmu).name)}</td>"
        f"<td>{html.escape(', '.join(f'{k} = {v!r}' for k, v in c.parameters.items()))}</td></tr>"
        for c in sc.system.components
    )
    cons = "".join(f"<li><code>{html.escape(str(c))}</code></li>" for c in sc.system.connections)
    imgs = "".join(
        f'<figure><img src="{n}" alt="{html.escape(cap)}"><figcaption>'
        f"{html.escape(cap)}</figcaption></figure>"
        for n, cap in images
    )
    err = (
        f'<p style="color:#b00"><b>The run stopped early:</b> {html.escape(res.error)}. '
        f"Results up to t = {res.time_s[-1]:.1f} s are kept.</p>"
        if res.error
        else ""
    )
    verdict = ""
    if lin is not None:
        lib, ela = lin["modes"]["libration"], lin["modes"]["elastic"]
        verdict = (
            f"<p>Circular equatorial case of the same tether (Eq. 12): "
            f"<b>{'stable' if lin['stable'] else 'unstable'}</b>, Routh discriminant "
            f"R = {lin['routh_discriminant']:.4g}; libration sigma = "
            f"{lib['eigenvalue'][0]:.3g} {lib['eigenvalue'][1]:+.4g}i (zeta = "
            f"{lib['damping_ratio']:.3g}), elastic sigma = {ela['eigenvalue'][0]:.3g} "
            f"{ela['eigenvalue'][1]:+.4g}i (zeta = {ela['damping_ratio']:.3g}).</p>"
        )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(sc.name)}</title>
<style>body{{font-family:sans-serif;max-width:64em;margin:2em auto}}img{{max-width:100%}}
td,th{{border:1px solid #aaa;padding:2px 6px}}table{{border-collapse:collapse}}</style></head>
<body><h1>{html.escape(sc.name)}</h1><p>{html.escape(sc.description)}</p>{err}
<h2>Experiment</h2><p>stop {sc.stop_s:.6g} s, communication step {sc.step_s:g} s,
{sc.algorithm}, {res.samples or len(res.time_s)} samples.</p>
<h2>Components</h2><table><tr><th>instance</th><th>FMU</th><th>parameters</th></tr>{rows}</table>
<h2>Connections</h2><ul>{cons}</ul>
<h2>Linear stability</h2>{verdict or "<p>no TetherSat component</p>"}
<h2>Summary</h2><pre>{html.escape(json.dumps(summ, indent=2))}</pre>
<h2>Plots</h2>{imgs}
<h2>Scenario file</h2><pre>{html.escape(sc.text)}</pre>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path
