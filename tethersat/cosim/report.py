"""The HTML report of a scenario run: is the configuration safe, and why.

It opens with the verdict for the scenario's own orbit (tethersat.analysis.verdict: eigenvalues
on the circular equatorial orbit, Floquet on any other): stable, unstable or neutral, the
growing mode, the mechanism (the density gradient at the subsatellite against the drag's
damping), the e-folding time, the critical length on this orbit and the paper's, the run's
deviation from the periodic motion against the prediction, and the run's events. Then the plots,
the summary and the parameters as tables with units, the connections, and the provenance.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

from ..files.provenance import header_lines
from ..files.record import key_header, split_key
from ..model.schema import DISPLAY_UNITS
from .master import variables

CSS = """
body{font-family:system-ui,sans-serif;max-width:60em;margin:1.5em auto;padding:0 1em;
line-height:1.4;color:#222}
h1{font-size:1.6em;margin-bottom:.2em}h2{font-size:1.25em;margin-top:1.6em;
border-bottom:1px solid #ccc}
img{max-width:100%;height:auto}figure{margin:1em 0}figcaption{font-size:.9em;color:#444}
table{border-collapse:collapse;max-width:100%;font-size:.92em}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:left;vertical-align:top;
overflow-wrap:break-word}
th,td.unit{white-space:nowrap}
td.num{font-variant-numeric:tabular-nums}
pre,code{overflow-wrap:anywhere;white-space:pre-wrap}
pre{background:#f6f6f6;padding:.6em;max-width:100%;box-sizing:border-box}
.verdict{border:2px solid;border-radius:6px;padding:.3em 1em;margin:1em 0}
.verdict.stable{border-color:#2a7a2a;background:#f1f8f1}
.verdict.unstable{border-color:#b22;background:#fcf1f1}
.verdict .big{font-size:1.2em;font-weight:bold}
.error{color:#b00}
"""


def fmt(v, digits: int = 4) -> str:
    """A number as a reader wants it: ``digits`` significant digits, thousands separated,
    exponents only below 1e-3 and from 1e7 on."""
    if isinstance(v, bool) or v is None:
        return str(v).lower() if isinstance(v, bool) else "-"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "infinite" if math.isinf(v) else "-"
        if v == 0.0:
            return "0"
        v = float(f"{v:.{digits - 1}e}")  # rounded to its significant digits
        e = math.floor(math.log10(abs(v)))
        if -3 <= e < 7:
            return f"{v:,.{max(0, digits - 1 - e)}f}"
        return f"{v:.{digits - 1}e}"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x, digits) for x in v)
    return str(v)


def _e(s) -> str:
    return html.escape(str(s))


def _table(head, rows) -> str:
    th = "".join(f"<th>{_e(h)}</th>" for h in head)
    body = "".join(
        "<tr>" + "".join(f'<td class="{c}">{v}</td>' for c, v in row) + "</tr>" for row in rows
    )
    return f"<table><tr>{th}</tr>{body}</table>"


def _flatten(d: dict, prefix: str = "", unit: str | None = None):
    """(dotted key, value, unit) of a nested summary; a key's unit is its suffix's, or its
    parent's (tension_N.min is in N)."""
    for k, v in d.items():
        name, u = split_key(k)
        u = u or unit
        if isinstance(v, dict):
            yield from _flatten(v, f"{prefix}{k}.", u)
        else:
            yield f"{prefix}{k}", v, u


def summary_table(summ: dict) -> str:
    """The run's summary as an HTML table."""
    rows = []
    for key, v, unit in _flatten({k: v for k, v in summ.items() if k != "provenance"}):
        if key.endswith("neglects") or key.endswith("analysis"):
            continue  # prose, in the verdict
        rows.append(
            [("", f"<code>{_e(key)}</code>"), ("num", _e(fmt(v))), ("unit", _e(unit or "-"))]
        )
    return _table(["key", "value", "unit"], rows)


def _display(value, unit, display) -> str:
    if (
        display in DISPLAY_UNITS
        and DISPLAY_UNITS[display][0] == unit
        and isinstance(value, (int, float))
        and not isinstance(value, bool)
    ):
        return f"{fmt(float(value) * DISPLAY_UNITS[display][1])} {display}"
    return ""


def parameter_table(sc) -> str:
    """Every parameter the scenario sets, with its SI unit, its display value and meaning."""

    rows = []
    for c in sc.system.components:
        vars_ = variables(c)
        for name, value in c.parameters.items():
            v = vars_.get(name)
            unit = getattr(v, "unit", None)
            display = getattr(v, "display_unit", None) or getattr(v, "displayUnit", None)
            shown = fmt(value, 6)
            rows.append(
                [
                    ("", _e(c.name)),
                    ("", f"<code>{_e(name)}</code>"),
                    ("num", _e(shown)),
                    ("unit", _e(unit or "-")),
                    ("num unit", _e(_display(value, unit, display))),
                    ("", _e(getattr(v, "description", "") or "")),
                ]
            )
    head = ["instance", "parameter", "value", "unit", "display", "meaning"]
    return _table(head, rows) + (
        "<p>Parameters not listed keep their FMU's default (its documentation).</p>"
    )


def provenance_table(prov: dict) -> str:
    """The run's provenance as an HTML table."""
    rows = []
    for line in header_lines(prov):
        k, _, v = line.partition(": ")
        rows.append([("", f"<code>{_e(k)}</code>"), ("", f"<code>{_e(v)}</code>")])
    return _table(["key", "value"], rows)


def _f(v) -> str:  # numbers in prose: three significant digits
    return fmt(v, 3)


def _mode_words(mode: str | None) -> str:
    words = {
        "pitch": "the libration (pitch, in the orbit plane)",
        "roll": "the roll (out of the orbit plane)",
        "elastic": "the tether's elastic stretching",
    }
    if mode and mode not in words and "-" in mode:  # a massive tether's string modes
        kind, n = mode.rsplit("-", 1)
        where = {
            "string-inplane": "string mode in the orbit plane",
            "string-outofplane": "string mode out of the orbit plane",
            "elastic": "elastic mode",
        }.get(kind, kind)
        return f"the tether's {where} {n} ({mode})"
    return words.get(mode or "", "the motion")


def verdict_html(ver, summ: dict) -> str:
    """The answer to "is this configuration safe, and why", for the orbit the case flies (and,
    when a reel moves the tether, for the length the run holds at its end)."""
    none = (summ.get("stability") or {}).get("no_verdict")
    if ver is None:
        if none:
            return f"<p>No stability verdict: {_e(none)}.</p>"
        return "<p>No TetherSat component: no stability verdict.</p>"
    p = ver.params
    T = ver.orbit_period_s
    la = ver.linear
    L_km, m = p.length_m / 1e3, p.mass_kg
    kind = ver.classification
    cls = {"stable": "stable", "neutral": "stable"}.get(kind, "unstable")
    what = _mode_words(ver.mode)
    if kind == "not computed":
        head = f"NOT COMPUTED: {ver.not_computed}."
        why = ""
    elif kind == "no periodic motion":
        head = (
            f"NO PERIODIC MOTION to analyse on this orbit: {ver.no_periodic_motion}. The run "
            "below shows what the motion does."
        )
        why = ""
    elif kind == "neutral":
        head = (
            "NEUTRAL: "
            + ("without aerodynamics (aero = false) " if not p.aero else "")
            + "a disturbance neither grows nor decays (growth rate zero within the analysis's "
            "resolution)."
        )
        why = ""
    elif kind == "stable":
        head = (
            f"STABLE: a disturbance of {what} decays by a factor e every "
            f"{_f(ver.e_folding_s)} s ({_f(ver.e_folding_s / T)} orbits)."
        )
        why = "the drag's damping removes energy faster than the density gradient feeds it"
    else:
        head = (
            f"UNSTABLE: {what} grows by a factor e every {_f(ver.e_folding_s)} s "
            f"({_f(ver.e_folding_s / T)} orbits)."
        )
        why = "the density gradient feeds the libration faster than the drag's damping removes it"
    items = []
    if p.aero:
        text = (
            f"<b>Why.</b> At the subsatellite ({_f(ver.node_altitude_m / 1e3)} km at the node) "
            f"the density falls by a factor e every {_f(ver.scale_height_m / 1e3)} km "
            f"(lambda = {_f(1.0 / ver.scale_height_m)} 1/m). As the tether swings, the "
            f"subsatellite dips into denser and rises into thinner air, so the drag changes "
            f"with the swing (the lambda term of Eq. 13c)"
        )
        text += f"; {why}." if why else "."
        text += (
            " Drag damps the swing; the tether's stiffness decides which wins: "
            f"{_e(ver.stiffness)} (EA = {_e(fmt(p.ea_N))} N here; a flown Kevlar tether's EA "
            "is of order 1e5-1e6 N, the paper's 2e4 N is soft)."
            if ver.stiffness
            else ""
        )
        if ver.mode == "roll" and kind == "unstable":
            text += (
                " Here the roll is pumped by the density's variation twice per orbit (the "
                "oblate Earth's rise toward the poles) at twice its own frequency: a parametric "
                "resonance."
            )
        items.append(text)
    fl = ver.floquet
    orbit = "this orbit" if not ver.circular_equatorial else "the circular equatorial orbit"
    if ver.critical_length_m is not None:
        crit = ver.critical_length_m / 1e3
        margin = ver.margin_m / 1e3 if ver.margin_m is not None else 0.0
        side = (
            f"this {_f(L_km)} km tether is {_f(margin)} km shorter: a margin of "
            f"{_f(100 * margin / crit)} %"
            if margin > 0
            else f"this {_f(L_km)} km tether is {_f(-margin)} km too long"
        )
        items.append(
            f"<b>Critical length on {orbit}.</b> For a {_f(m)} kg subsatellite the libration "
            f"is stable on tethers shorter than {_f(crit)} km; {side}."
        )
    elif ver.critical_length_why:  # the search stopped short: not "no critical length"
        items.append(
            f"<b>Critical length on {orbit}.</b> Not found: {_e(ver.critical_length_why)}."
        )
    elif p.aero:
        items.append(
            f"<b>Critical length on {orbit}.</b> The libration's growth rate keeps one sign "
            f"over every length a {_f(m)} kg subsatellite allows (20 km to the longest with an "
            "equilibrium): no critical length."
        )
    if not ver.circular_equatorial and ver.equatorial_critical_length_m is not None:
        items.append(
            f"<b>The paper's critical length</b> (R = 0, circular equatorial orbit, Eqs. 10-13) "
            f"is {_f(ver.equatorial_critical_length_m / 1e3)} km for this mass."
            if la is not None
            else f"<b>The critical length on the circular equatorial orbit</b> with this "
            f"tether (its shape's pitch pair) is {_f(ver.equatorial_critical_length_m / 1e3)} km "
            "for this mass."
        )
    if ver.shape is not None:
        sh = ver.shape
        items.append(
            f"<b>The tether.</b> {p.segments} segments of {_f(p.tether_density_kg_m * 1e3)} "
            f"kg/km ({_f(p.tether_density_kg_m * p.length_m)} kg) and "
            f"{_f(p.tether_diameter_m * 1e3)} mm. At rest on the circular equatorial orbit it "
            f"bows by {_f(sh.max_deflection_m)} m from its chord; the pitch is "
            f"{_f(math.degrees(sh.pitch_top_rad))} deg at the orbiter and "
            f"{_f(math.degrees(sh.pitch_bottom_rad))} deg at the subsatellite, and the tension "
            f"{_f(sh.tension_N[0])} N at the orbiter against {_f(sh.tension_N[-1])} N at the "
            "subsatellite."
        )
    text = f"<b>Analysis.</b> The {_e(ver.case)}, in the {_e(ver.atmosphere)} atmosphere."
    if fl is not None:
        text += (
            f" The periodic motion swings by {_f(math.degrees(fl.periodic_pitch_amplitude_rad))}"
            f" deg in pitch and {_f(math.degrees(fl.periodic_roll_amplitude_rad))} deg in roll "
            f"about its mean; the largest Floquet multiplier has |mu| = "
            f"{fl.multiplier_abs:.6f} per orbit ({_e(fl.mode)} mode). The circular analysis "
            f"frozen at the node would say {_f(ver.equatorial_growth_rate_1_s)} 1/s"
            + (f" (R = {_f(la.routh)})" if la is not None else "")
            + ": not this orbit's answer."
        )
    elif la is not None:
        text += f" Routh discriminant R = {_f(la.routh)} ({'> 0' if la.routh > 0 else '<= 0'})."
    else:
        pitch = next(m for m in ver.modes if m.kind == "pitch")
        text += (
            f" {len(ver.modes)} mode pairs; the pitch pair's growth rate is "
            f"{_f(pitch.growth_rate_1_s)} 1/s at {_f(pitch.frequency_omega)} omega."
        )
    items.append(text)
    meas = summ.get("measured")
    if meas is not None and ver.growth_rate_1_s:
        dev = meas.get("floquet_deviation")
        if dev is not None:
            g = dev["growth_rate_1_s"]
            amps = dev["period_modal_amplitude"]
            items.append(
                f"<b>Simulated.</b> The run's deviation from the periodic motion, once per "
                f"orbit along the growing mode, goes from {_f(amps[1])} (orbit 1) to "
                f"{_f(amps[-1])} (orbit {len(amps) - 1}): a fitted growth rate of {_f(g)} 1/s "
                f"against the Floquet prediction of {_f(ver.growth_rate_1_s)} 1/s (ratio "
                f"{_f(g / ver.growth_rate_1_s)})."
            )
        else:
            amps = meas["orbit_max_pitch_dev_rad"]
            g = meas["growth_rate_1_s"]
            items.append(
                f"<b>Simulated.</b> The largest pitch deviation in each orbit goes from "
                f"{_f(math.degrees(amps[1]))} deg (orbit 2) to {_f(math.degrees(amps[-1]))} deg "
                f"(orbit {len(amps)}): a fitted growth rate of {_f(g)} 1/s against the "
                f"prediction of {_f(ver.growth_rate_1_s)} 1/s (ratio "
                f"{_f(g / ver.growth_rate_1_s)})."
            )
    events = summ.get("events") or []
    if events:
        firsts: dict[str, dict] = {}  # the first event of each kind, in time order
        for ev in events:
            firsts.setdefault(ev["kind"], ev)
        counts = summ.get("event_counts", {})
        text = " ".join(
            _e(ev["detail"][0].upper() + ev["detail"][1:])
            + (f" ({counts[k]} times in all)" if counts.get(k, 1) > 1 else "")
            + "."
            for k, ev in firsts.items()
            if k not in ("floor", "ceiling", "ended")
        )
        items.append(f"<b>Events.</b> {text}")
    ended = summ.get("ended_by")
    if ended is not None:
        items.append(
            f"<b>End.</b> {_e(ended['detail'][0].upper() + ended['detail'][1:])}. This is the "
            "physics the case leads to, not a software failure: the results up to then stand."
        )
    st = summ.get("stability") or {}
    if st.get("held", "fixed") != "fixed":
        which = (
            "the mean unstretched length over that span"
            if st["held"] == "station-keeping"
            else "the unstretched length after the reel's last move"
        )
        items.insert(
            0,
            f"<b>Length.</b> The reel moved the tether: this verdict is for the "
            f"{_f(L_km)} km it holds at the end of the run ({_e(st['held'])}, {which}), as a "
            "tether of that fixed length.",
        )
    left_out = summ.get("measured_left_out")
    if left_out:
        items.append(f"<b>Simulated.</b> Not compared with the prediction: {_e(left_out)}.")
    lis = "".join(f"<li>{i}</li>" for i in items)
    return f'<div class="verdict {cls}"><p class="big">{_e(head)}</p><ul>{lis}</ul></div>'


def paper_html(cmp: dict | None) -> str:
    """The paper's figure this scenario's case is: its caption, its words and our verdict
    (summary.json's paper_figure), or nothing."""
    if not cmp:
        return ""
    return (
        f"<h2>The paper's Fig. {_e(cmp['figure'])}</h2>"
        f"<p><i>{_e(cmp['caption'])}</i></p>"
        f"<blockquote>The paper: &ldquo;{_e(cmp['statement'])}&rdquo;</blockquote>"
        f"<p><b>This run:</b> {_e(cmp['verdict'])} The paper's own image is not available: the "
        "comparison is with its words and numbers; docs/reproduction.md draws the figure from "
        "the core's runs.</p>"
    )


def _figures(images) -> str:
    return "".join(
        f'<figure><img src="{n}" alt="{_e(cap)}" width="800"><figcaption>{_e(cap)}'
        f"</figcaption></figure>"
        for n, cap in images
    )


def write_report(sc, res, summ, ver, images, out: Path, coupling=None) -> Path:
    """Write report.html into out (the verdict, the summary, the plots, the connections and
    their diagram ``coupling``, a (file name, caption) pair or None, the provenance); return
    its path."""
    cons = "".join(f"<li><code>{_e(c)}</code></li>" for c in sc.system.connections)
    imgs = _figures(images)
    err = (
        f'<p class="error"><b>The run stopped early:</b> {_e(res.error)}. '
        f"Results up to t = {res.time_s[-1]:.1f} s are kept.</p>"
        if res.error
        else ""
    )
    T = ver.orbit_period_s if ver is not None else None
    span = f" ({fmt(sc.stop_s / T)} orbits)" if T else ""
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_e(sc.name)}: tethersat report</title><style>{CSS}</style></head>
<body><h1>{_e(sc.name)}</h1><p>{_e(sc.description)}</p>{err}
<h2>Verdict</h2>{verdict_html(ver, summ)}{paper_html(summ.get("paper_figure"))}
<h2>Plots</h2>{imgs or "<p>no plots (too few samples)</p>"}
<h2>Summary</h2>{summary_table(summ)}
<h2>Experiment</h2><p>Stop time {fmt(sc.stop_s)} s{span}, communication step {fmt(sc.step_s)} s,
{_e(sc.algorithm)}, {fmt(res.samples or len(res.time_s))} samples
(results.csv; its header gives every column's unit).</p>
<h2>Parameters</h2>{parameter_table(sc)}
<h2>Connections</h2>{_figures([coupling] if coupling else [])}<ul>{cons or "<li>none</li>"}</ul>
<h2>Provenance</h2>{provenance_table(summ.get("provenance", {}))}
<h2>Scenario file</h2><pre>{_e(sc.text)}</pre>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path


MAX_TABLE_ROWS = 500  # a sweep's table in the report; sweep.csv holds every point


def write_sweep_report(sweep, doc: dict, axis_units, images: list[str], out: Path) -> Path:
    """report.html of a sweep: what was swept and over what, the figures, the table of every
    point (up to MAX_TABLE_ROWS) with units, and the provenance."""
    pts = doc["points"]
    keys = list(pts[0]) if pts else []
    units = doc["units"]  # of the keys that have one
    axes = "".join(
        f"<li><code>{_e(k)}</code>: {len(v)} values, {_e(fmt(min(v)))} to {_e(fmt(max(v)))}"
        f"{' ' + _e(u) if u and u != '1' else ''}</li>"
        for (k, v), u in zip(sweep.grid.items(), axis_units)
    )
    cases = "".join(f"<li>case <code>{_e(c['case'])}</code></li>" for c in sweep.cases)
    metrics = ", ".join(f"<code>{_e(m)}</code>" for m in sweep.metrics)
    imgs = "".join(
        f'<figure><img src="{_e(n)}" alt="{_e(n)}" width="800"></figure>' for n in images
    )
    rows = [
        [("num" if isinstance(p[k], (int, float)) else "", _e(fmt(p[k]))) for k in keys]
        for p in pts[:MAX_TABLE_ROWS]
    ]
    head = [key_header(k) if k in units else k for k in keys]  # as sweep.csv's header
    more = (
        f"<p>The first {MAX_TABLE_ROWS:,} of {len(pts):,} points; sweep.csv and sweep.json "
        "hold them all.</p>"
        if len(pts) > MAX_TABLE_ROWS
        else ""
    )
    name = sweep.scenario.name
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_e(name)}: tethersat sweep report</title><style>{CSS}</style></head>
<body><h1>{_e(name)}</h1><p>{_e(sweep.scenario.description)}</p>
<h2>Sweep</h2><p>{len(pts):,} grid points, {_e(sweep.mode)} mode; figures of merit
{metrics}. The grid is the product of:</p><ul>{axes}{cases}</ul>
<h2>Plots</h2>{imgs or "<p>no plots</p>"}
<h2>Points</h2>{more}{_table(head, rows)}
<h2>Provenance</h2>{provenance_table(doc["provenance"])}
<h2>Sweep file</h2><pre>{_e(sweep.scenario.text)}</pre>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path
