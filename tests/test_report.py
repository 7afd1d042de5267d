"""What a reader sees: the stability verdict for a scenario's own orbit, the report, the units and
provenance of the files, and the figures (units on every axis, labels that never overlap, only
panels that carry information, the frequencies that apply to the case)."""

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from tethersat.analysis.figures import pitch_growth
from tethersat.analysis.floquet import critical_length_flown_m
from tethersat.analysis.stability import critical_length_m, linear_analysis
from tethersat.analysis.verdict import verdict
from tethersat.constants import WGS84_A_M, WGS84_B_M
from tethersat.cosim.master import Result
from tethersat.cosim.plots import (
    PAPER_MARK,
    coupling_figure,
    decade_label,
    overlapping_texts,
    scenario_figures,
    shape_modes_figure,
    sweep_figures,
)
from tethersat.cosim.run import run_scenario
from tethersat.cosim.scenario import load
from tethersat.cosim.sweep.batched import run_batched
from tethersat.cosim.sweep.spec import load_sweep
from tethersat.files.provenance import header_lines
from tethersat.files.record import read_results, split_key
from tethersat.integrate.simulation import simulate
from tethersat.model.params import SystemParams

ROOT = Path(__file__).resolve().parents[1]
TSS2 = SystemParams(length_m=100e3, mass_kg=500.0)


def test_the_equatorial_verdict_is_its_linear_analysis_and_the_nonlinear_run_grows_at_its_rate(
    us76,
):
    v = verdict(TSS2, us76)
    la = linear_analysis(TSS2, us76)
    assert v.analysis == "eigenvalues" and v.floquet is None and v.mode == "pitch"
    assert v.linear.routh == la.routh and v.classification == "unstable" and not v.stable
    # the figures of the issue: e-folding ~40,000 s (7.6 orbits), critical length 63.2 km
    assert v.e_folding_s == pytest.approx(1.0 / la.growth_rate_1_s, rel=1e-12)
    assert v.e_folding_s == pytest.approx(40_578, rel=1e-3)
    assert v.e_folding_s / v.orbit_period_s == pytest.approx(7.643, rel=1e-3)
    # one critical length: the orbit flown's is the paper's R = 0 on this orbit
    assert v.critical_length_m == pytest.approx(63_238, rel=1e-3)
    assert v.critical_length_m == v.equatorial_critical_length_m == critical_length_m(TSS2, us76)
    assert v.margin_m == pytest.approx(v.critical_length_m - 100e3, rel=1e-12)
    # at the critical length R changes sign, on either side of it
    for dL, stable in ((-200.0, True), (200.0, False)):
        q = TSS2.with_(length_m=v.critical_length_m + dL)
        assert linear_analysis(q, us76).stable is stable
    # the scale height against a central difference of the density
    h = v.node_altitude_m
    dlnrho = (math.log(us76.density(h + 50.0)) - math.log(us76.density(h - 50.0))) / 100.0
    assert v.scale_height_m == pytest.approx(-1.0 / dlnrho, rel=1e-3)
    # the nonlinear run: the per-orbit pitch maximum grows at the libration's rate (Eq. 12)
    g = pitch_growth(simulate(TSS2, orbits=11, output_step_s=10.0))
    assert g["growth_rate_1_s"] == pytest.approx(v.growth_rate_1_s, rel=5e-3)
    assert np.all(np.diff(g["orbit_max_pitch_dev_rad"]) > 0.0)


def test_a_polar_verdict_is_the_floquet_answer_for_the_orbit_flown(us76):
    p = TSS2.with_(inclination_rad=math.pi / 2)
    v = verdict(p, us76)
    assert v.analysis == "floquet" and v.floquet is not None
    assert v.growth_rate_1_s == v.floquet.growth_rate_1_s and v.mode == "pitch"
    # the circular analysis frozen at the node says 2.7 times faster growth: not used
    assert v.linear.growth_rate_1_s > 2.0 * v.growth_rate_1_s > 0.0
    assert v.e_folding_s / v.orbit_period_s == pytest.approx(20.34, rel=1e-3)
    # the critical length of this orbit (Floquet, the libration) and the paper's, both named
    assert v.critical_length_m == pytest.approx(critical_length_flown_m(p, us76), rel=1e-12)
    assert v.critical_length_m == pytest.approx(65_124, rel=1e-3)
    assert v.equatorial_critical_length_m == critical_length_m(p, us76)
    d = v.as_dict()
    assert d["critical_length_m"] == v.critical_length_m
    assert d["equatorial_critical_length_m"] == pytest.approx(63_238, rel=1e-3)
    assert d["floquet"]["mode"] == "pitch" and d["analysis"] == "floquet"
    # over the poles the subsatellite is higher by the ellipsoid's a - b
    assert v.highest_altitude_m - v.node_altitude_m == pytest.approx(WGS84_A_M - WGS84_B_M)
    ratio = us76.density(v.node_altitude_m) / us76.density(v.highest_altitude_m)
    assert v.density_ratio == pytest.approx(ratio, rel=1e-12) and v.density_ratio > 10.0


def test_a_stable_configuration_says_so_with_its_margin(us76):
    v = verdict(TSS2.with_(length_m=40e3), us76)
    assert v.classification == "stable" and v.stable and v.growth_rate_1_s < 0.0
    assert v.margin_m > 20e3


def test_without_drag_the_verdict_is_neutral_not_unstable(us76):
    for p in (TSS2.with_(aero=False), TSS2.with_(aero=False, inclination_rad=math.pi / 2)):
        v = verdict(p, us76)
        assert v.classification == "neutral" and v.stable
        assert v.e_folding_s == math.inf
        assert abs(v.growth_rate_1_s * v.orbit_period_s) < 1e-9


def test_a_case_without_periodic_motion_gives_its_reason_never_a_number(us76):
    v = verdict(TSS2.with_(mass_kg=100.0, inclination_rad=math.pi / 2), us76)
    assert v.classification == "no periodic motion" and not v.stable
    assert v.growth_rate_1_s is None and v.e_folding_s is None and v.mode is None
    assert "no periodic motion" in v.no_periodic_motion
    assert v.as_dict()["growth_rate_1_s"] is None


@pytest.mark.parametrize(
    "p, head",
    [
        (TSS2, "UNSTABLE: the libration (pitch, in the orbit plane) grows by a factor e every"),
        (TSS2.with_(length_m=40e3), "STABLE: a disturbance of the libration"),
        (TSS2.with_(aero=False), "NEUTRAL: without aerodynamics (aero = false)"),
        (TSS2.with_(mass_kg=100.0, inclination_rad=math.pi / 2), "NO PERIODIC MOTION"),
        (TSS2.with_(length_m=40e3, inclination_rad=math.pi / 2), "UNSTABLE: the roll"),
    ],
)
def test_each_verdict_sentence_says_what_the_analysis_found(us76, p, head):
    from tethersat.cosim.report import verdict_html

    page = verdict_html(verdict(p, us76), {})
    assert head in page
    if p.inclination_rad:
        assert "Floquet analysis of the periodic motion on the orbit flown" in page
    else:
        assert "eigenvalue analysis of the circular equatorial orbit" in page


def _leaf_keys(d, unit=None, prefix=""):
    for k, v in d.items():
        u = split_key(k)[1] or unit
        if isinstance(v, dict):
            yield from _leaf_keys(v, u, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", u


# counts, flags, dimensionless groups and prose: the keys that carry no unit suffix
UNITLESS = {
    "figure",  # paper_figure: the paper's figure number, its caption and words, our verdict
    "caption",
    "statement",
    "verdict",
    "samples",
    "stable",
    "classification",
    "analysis_text",
    "mode",
    "multiplier_abs",
    "multipliers",
    "multiplier_modes",
    "newton_iterations",
    "equatorial_routh_discriminant",
    "period_modal_amplitude",
    "no_periodic_motion",
    "kind",
    "orbit",
    "detail",
    "events",
    "rotation",
    "rotation_end",
    "slack",
    "floor",
    "routh_discriminant",
    "density_ratio_node_to_highest",
    "neglects",
    "analysis",
    "atmosphere",
    "held",
    "no_verdict",
    "critical_length_not_found",
    "measured_left_out",
    "not_computed",
    "elastic_from",
    "critical_ea_text",
    "reel_saturated",
    "reel_min_length",
    "reel_max_length",
    "reel_phase",
}


def test_a_run_report_answers_is_it_safe_and_why_and_its_files_carry_units_and_provenance(
    build_dir, tmp_path
):
    path = ROOT / "scenarios" / "fig4_circular.toml"
    sc = load(path, build_dir)
    sc.stop_s = 4 * 2 * math.pi / TSS2.omega  # four orbits: growth measured over three
    summ = run_scenario(sc, tmp_path, progress=False, command="tethersat run fig4_circular.toml")
    page = (tmp_path / "report.html").read_text()
    # the verdict in numbers a reader can check against the paper's Fig. 4a
    for needle in (
        "UNSTABLE",
        "40,600 s (7.64 orbits)",
        "is stable on tethers shorter than 63.2 km",
        "36.8 km too long",
        "lambda = ",
        "<b>Simulated.</b>",
    ):
        assert needle in page, needle
    st, me = summ["stability"], summ["measured"]
    assert me["growth_rate_1_s"] == pytest.approx(st["growth_rate_1_s"], rel=2e-2)
    # every key of summary.json carries its unit, or is a count, flag or dimensionless group
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == summ
    for key, unit in _leaf_keys({k: v for k, v in summ.items() if k != "provenance"}):
        assert unit is not None or key.rpartition(".")[2] in UNITLESS, key
    # the provenance: this version, the command, the files' hashes and the FMUs' GUIDs
    prov = summ["provenance"]
    assert prov["command"] == "tethersat run fig4_circular.toml"
    assert prov["scenario"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    fmu = build_dir / "TetherSat.fmu"
    assert prov["fmus"]["tether"]["guid"] == read_model_description(str(fmu)).guid
    assert prov["fmus"]["tether"]["sha256"] == hashlib.sha256(fmu.read_bytes()).hexdigest()
    assert prov["fmus"]["tether"]["guid"] in page
    # results.csv opens with the same provenance and names each column's unit as the FMU does
    res = read_results(tmp_path / "results.csv")
    assert res.provenance == dict(line.split(": ", 1) for line in header_lines(prov))
    declared = {v.name: v.unit for v in read_model_description(str(fmu)).modelVariables}
    assert res.units["time"] == "s"
    for col, unit in res.units.items():
        if col != "time":
            assert unit == declared[col.partition(".")[2]], col
    assert len(res.data["time"]) == summ["samples"]


def _core_result(path, us76, orbits=11.0):
    """A scenario's TetherSat case run in-process, its outputs as the master's Result would
    hold them."""
    from tethersat.cosim.scenario import tether_params

    sc = load(path, build=False)
    p, dy0 = tether_params(sc)
    run = simulate(p, orbits=orbits, output_step_s=sc.step_s, perturbation_m=dy0)
    o = run.out
    data = {
        f"tether.{k}": o[f"{k}_{u}"]
        for k, u in (("x", "m"), ("y", "m"), ("z", "m"), ("pitch", "rad"), ("roll", "rad"))
    }
    data["tether.tension"] = o["tension_N"]
    return sc, Result(run.time_s, data), run, verdict(run.params, us76)


def _texts(ax):
    return [t.get_text().strip() for t in ax.texts]


def _every_axis_has_units(fig):
    for ax in fig.axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            if label:
                assert label.endswith("]") and "[" in label, label


def test_the_polar_spectra_mark_and_label_the_papers_peaks_without_overlap(us76):
    """Figs. 6-7: z peaks at 1, 2, 3 omega; y at sqrt(3) (libration) and 2."""
    sc, res, run, ver = _core_result(ROOT / "scenarios" / "fig6_7_polar_60km.toml", us76)
    ((_, kind, fig, caption),) = list(scenario_figures(sc, res, run, ver))
    assert kind == "spectrum"
    assert overlapping_texts(fig) == []
    _every_axis_has_units(fig)
    z_ax, y_ax = (ax for ax in fig.axes if ax.get_xlim()[0] == 0.0 and ax.get_ylabel())
    assert z_ax.get_xlim() == (0.0, 4.0)
    peaks_z = [float(t) for t in _texts(z_ax) if t[0].isdigit() and "(" not in t and "," not in t]
    for f in (1.0, 2.0, 3.0):
        assert min(abs(p - f) for p in peaks_z) < 0.03, (f, peaks_z)
    peaks_y = [float(t) for t in _texts(y_ax) if t[0].isdigit() and "(" not in t and "," not in t]
    for f in (math.sqrt(3.0), 2.0):
        assert min(abs(p - f) for p in peaks_y) < 0.03, (f, peaks_y)
    # the roll frequency is drawn where it applies: out of plane (z), not in plane (y)
    assert any("roll" in t for t in _texts(z_ax)) and not any("roll" in t for t in _texts(y_ax))
    assert any("1 (orbit)" in t for t in _texts(z_ax))
    # the decades read 10 to a power, in plain text (no mathtext to parse), one per tick
    labels = [t.get_text() for t in z_ax.get_yticklabels() if t.get_text()]
    assert labels and all(lab.startswith("10") and "$" not in lab for lab in labels)
    powers = [v for v, lab in zip(z_ax.get_yticks(), z_ax.get_yticklabels()) if lab.get_text()]
    assert [decade_label(v) for v in powers] == labels


def test_a_decade_label_is_ten_to_its_power():
    assert decade_label(1e-6) == "10\u207b\u2076"
    assert decade_label(100.0) == "10\u00b2" and decade_label(1.0) == "10\u2070"
    assert decade_label(1e-12) == "10\u207b\u00b9\u00b2"
    assert decade_label(2e-3) == "0.002"  # not a decade: the number itself
    assert decade_label(0.0) == "" and decade_label(-1.0) == ""


def test_an_equatorial_circular_case_draws_no_flat_panel_and_no_orbital_harmonics(us76):
    sc, res, run, ver = _core_result(ROOT / "scenarios" / "fig4_circular.toml", us76)
    sc.plots = []  # the default plots: time histories, phase plane, spectra
    figs = {kind: (fig, cap) for _, kind, fig, cap in scenario_figures(sc, res, run, ver)}
    assert set(figs) == {"time", "phase", "spectrum"}
    time_fig, time_cap = figs["time"]
    # roll is zero throughout in the orbit plane: no panel, and the caption says so
    assert [ax.get_ylabel() for ax in time_fig.axes if ax.get_ylabel()] == [
        "pitch [deg]",
        "tension [N]",
    ]
    assert "tether.roll constant throughout" in time_cap
    spec_fig, spec_cap = figs["spectrum"]
    assert "tether.z constant throughout" in spec_cap
    texts = [t for ax in spec_fig.axes for t in _texts(ax)]
    assert any("libration" in t for t in texts)
    assert not any("orbit" in t or "roll" in t for t in texts)  # no periodic forcing here
    # the phase plane: start, end and equilibrium marked, time on a colour bar
    phase_fig, _ = figs["phase"]
    ax = phase_fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["start", "end", "equilibrium"]
    assert phase_fig.axes[1].get_ylabel() == "time [orbits]"
    # drawn in pieces of one colour each, which together pass through every sample in order
    # and are coloured in time from the start to the end
    segs = ax.collections[0].get_segments()
    path = np.concatenate([seg[:-1] for seg in segs] + [segs[-1][-1:]])
    assert len(segs) <= 256 and len(path) == len(run.t)
    np.testing.assert_allclose(
        path[:, 0], np.degrees(run.out["pitch_rad"] - run.eq.pitch_rad), rtol=1e-12
    )
    colours = np.asarray(ax.collections[0].get_array())
    assert (np.diff(colours) > 0).all()
    assert 0.0 < colours[0] < colours[-1] < run.t[-1] / (2 * math.pi)
    for fig, _ in figs.values():
        _every_axis_has_units(fig)
        assert overlapping_texts(fig) == []


def test_fig2_plots_x_and_y_about_the_equilibrium_in_metres(us76):
    sc, res, run, ver = _core_result(ROOT / "scenarios" / "fig2.toml", us76)
    ((_, _, fig, _),) = list(scenario_figures(sc, res, run, ver))
    axes = [ax for ax in fig.axes if ax.get_ylabel()]
    assert [ax.get_ylabel() for ax in axes] == ["x - equilibrium [m]", "y - equilibrium [m]"]
    L = run.params.length_m
    y_line = axes[1].get_lines()[0].get_ydata()
    np.testing.assert_allclose(y_line, res["tether.y"] - run.eq.y * L, rtol=0, atol=1e-9)
    assert y_line[0] == pytest.approx(100.0, rel=1e-6)  # the 100 m lateral offset of fig2.toml


def test_a_stability_map_is_in_km_and_kg_with_both_sides_named(tmp_path):
    sweep = load_sweep(ROOT / "sweeps" / "stability_map.toml", tmp_path)
    sweep.grid = {k: list(v[::8]) for k, v in sweep.grid.items()}  # 25 x 25 of the 200 x 200
    records = run_batched(sweep)
    figs = dict(sweep_figures(sweep, records))
    fig = figs["growth_rate_1_s"]
    ax = fig.axes[0]
    assert ax.get_xlabel() == "tether.l_u [km]" and ax.get_ylabel() == "tether.m [kg]"
    xs = np.asarray(sweep.grid["tether.l_u"]) / 1e3
    ys = np.asarray(sweep.grid["tether.m"])
    R = np.array([r["routh_discriminant"] for r in records]).reshape(len(xs), len(ys))
    labels = {
        t.get_text(): t.get_position() for t in ax.texts if t.get_text() in ("stable", "unstable")
    }
    assert set(labels) == {"stable", "unstable"}
    for name, (x, y) in labels.items():  # each written where its side is
        i, j = np.argmin(abs(xs - x)), np.argmin(abs(ys - y))
        assert (R[i, j] > 0.0) == (name == "stable")
    ticks = fig.axes[1].get_yticks()
    assert (ticks < 0).sum() >= 2 and (ticks > 0).sum() >= 2 and 0.0 in ticks
    assert overlapping_texts(fig) == []
    # the paper's critical length, on the R = 0 line it names (63.2 km in our US76)
    (star,) = [line for line in ax.get_lines() if line.get_marker() == "*"]
    assert star.get_label() == PAPER_MARK and "61 km for 500 kg" in PAPER_MARK
    assert (star.get_xdata()[0], star.get_ydata()[0]) == (61.0, 500.0)


def _paper_star(fig):
    return [line for ax in fig.axes for line in ax.get_lines() if line.get_label() == PAPER_MARK]


def test_the_critical_length_curve_marks_the_papers_61_km_only_for_the_papers_case(tmp_path):
    """sweeps/critical_length.toml's curve against the mass, US76 only and five masses: the
    paper's point (500 kg, 61 km) beside our curve (63.2 km there). A subsatellite of another
    C_D S, or a sweep over the tether's stiffness, is not the paper's case: no mark."""
    sweep = load_sweep(ROOT / "sweeps" / "critical_length.toml", tmp_path)
    sweep.grid = {"tether.m": [300.0, 400.0, 500.0, 600.0, 700.0]}
    sweep.cases = sweep.cases[:1]
    records = run_batched(sweep)
    ((_, fig),) = sweep_figures(sweep, records)
    (star,) = _paper_star(fig)
    assert (star.get_xdata()[0], star.get_ydata()[0]) == (500.0, 61.0)
    ours = next(r["critical_length_m"] for r in records if r["tether.m"] == 500.0)
    assert ours == pytest.approx(63_238, rel=1e-3)
    assert PAPER_MARK in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert overlapping_texts(fig) == []
    sweep.scenario.component("tether").parameters["CdS"] = 4.0
    ((_, fig),) = sweep_figures(sweep, run_batched(sweep))
    assert _paper_star(fig) == []
    sweep.scenario.component("tether").parameters["CdS"] = 2.0
    sweep.grid["tether.EA"] = [2e4, 4e4]
    ((_, fig),) = sweep_figures(sweep, run_batched(sweep))
    assert _paper_star(fig) == []


def test_a_1000_orbit_run_keeps_its_spectrum_on_decimated_records(us76, tmp_path):
    from tethersat.cosim.scenario import tether_params

    sc = load(ROOT / "scenarios" / "fig6_7_polar_60km.toml", build=False)
    p, dy0 = tether_params(sc)
    run = simulate(p, orbits=1000, output_step_s=sc.step_s, perturbation_m=dy0, keep=20_000)
    assert run.samples > 20 * len(run.time_s) // 2  # decimated: the kept rows are ~10x apart
    o = run.out
    data = {f"tether.{k}": o[f"{k}_m"] for k in ("x", "y", "z")}
    data.update({"tether.pitch": o["pitch_rad"], "tether.roll": o["roll_rad"]})
    data["tether.tension"] = o["tension_N"]
    res = Result(run.time_s, data, samples=run.samples)
    ver = verdict(p, us76)
    sc.plots = []  # the default plots: time histories, phase plane, spectra
    figs = {kind: (fig, cap) for _, kind, fig, cap in scenario_figures(sc, res, run, ver)}
    assert set(figs) == {"time", "phase", "spectrum"}
    _, cap = figs["spectrum"]
    # 20,000 rows over 1000 orbits: Nyquist ~10 omega, below the elastic mode's 21.8 omega
    assert "above the record's Nyquist frequency" in cap and "not resolved" in cap


def test_the_coupling_diagram_draws_each_component_and_every_connection_once():
    """The default's three FMUs as boxes in their order, one arrow per component feeding
    another, labelled with each connection's variable and unit: left to right above the
    boxes, right to left below (atmosphere -> tether), no text over another."""
    sc = load(ROOT / "scenarios" / "default.toml", build=False)
    fig, caption = coupling_figure(sc.system, "default")
    ax = fig.axes[0]
    boxes = [t for t in ax.texts if "\n" in t.get_text() and ".fmu" in t.get_text()]
    assert [t.get_text() for t in boxes] == [
        "orbit\nOrbit.fmu", "tether\nTetherSat.fmu", "atmosphere\nAtmosphere.fmu",
    ]  # fmt: skip
    x = {t.get_text().split("\n")[0]: t.get_position()[0] for t in boxes}
    labels = {t.get_text(): t.get_position() for t in ax.texts if t not in boxes and t.get_text()}
    assert set(labels) == {
        "e [-]\ni [rad]", "latitude [rad]\nlongitude [rad]", "altitude [m]",
        "rho [kg/m3]\ndrho_dh [kg/m4]",
    }  # fmt: skip
    arrows = [a for a in ax.texts if hasattr(a, "arrow_patch") and a.arrow_patch is not None]
    assert len(arrows) == 4  # one per ordered pair of components
    for text, (lx, ly) in labels.items():
        back = text.startswith("rho")  # atmosphere -> tether, the only arrow to the left
        assert (ly < 0.0) == back
        # the arrow whose middle the label sits over
        a = next(a for a in arrows if abs(lx - (a.xy[0] + a.xyann[0]) / 2) < 1e-9
                 and (a.xy[1] < 0) == back)  # fmt: skip
        assert (a.xy[0] < a.xyann[0]) == back  # the head on the receiving side
    assert x["orbit"] < x["tether"] < x["atmosphere"]
    assert "3 components (orbit, tether, atmosphere)" in caption and "7 connections" in caption
    assert overlapping_texts(fig) == []
    lone = load(ROOT / "scenarios" / "fig3_circular.toml", build=False)
    assert coupling_figure(lone.system, "fig3") is None  # one FMU, nothing connected
    # a component feeding itself: a loop under its own box
    from tethersat.cosim.master import Connection, System

    looped = Connection("tether", "altitude", "tether", "rho")
    fig, _ = coupling_figure(System(sc.system.components, [looped]), "loop")
    ((arrow,), (label,)) = ([a for a in fig.axes[0].texts if hasattr(a, "arrow_patch")],
                            [t for t in fig.axes[0].texts if "\u2192" in t.get_text()])  # fmt: skip
    assert label.get_text() == "altitude \u2192 rho [m]" and label.get_position()[1] < 0.0
    assert arrow.xy[0] < x["tether"] < arrow.xyann[0] and arrow.xy[1] == -0.5
    assert overlapping_texts(fig) == []


def test_the_shape_and_modes_figure_draws_the_kernels_shape_and_named_modes(us76):
    """`tethersat linear --plot`'s figure for 10 segments of TiPS's tether without drag: the
    bow is zero at both ends, the tension the shape's (falling from the orbiter down), pitch
    and roll turn the whole tether (one sign, the subsatellite's +1), string mode r crosses
    zero r - 1 times inside the tether, and every frequency is the mode's own."""
    from tethersat.analysis.shape import basis_modes, modal_basis, static_shape

    p = TSS2.with_(segments=10, tether_density_kg_m=1.4e-3)
    shape = static_shape(p, us76)
    basis = modal_basis(shape, us76)
    fig, caption = shape_modes_figure(shape, basis, "TiPS")
    bow, tension, in_plane, out_of_plane = fig.axes
    b = bow.get_lines()[0].get_ydata()
    assert (
        b[0] == 0.0
        and abs(b[-1]) < 1e-6
        and np.abs(b).max() == pytest.approx(shape.max_deflection_m, rel=1e-9)
    )
    t = tension.get_lines()[0].get_ydata()
    np.testing.assert_array_equal(t, shape.tension_N)
    assert (np.diff(t) < 0).all()
    freq = {m.kind: m.frequency_omega for m in basis_modes(p, basis)}
    for ax, first, prefix in ((in_plane, "pitch", "string-inplane"),
                              (out_of_plane, "roll", "string-outofplane")):  # fmt: skip
        lines = {ln.get_label().split(":")[0]: ln for ln in ax.get_lines() if ":" in ln.get_label()}
        assert list(lines) == [first] + [f"{prefix}-{r}" for r in (1, 2, 3)]
        for kind, ln in lines.items():
            y = ln.get_ydata()
            assert y[0] == 0.0 and np.abs(y).max() == pytest.approx(1.0, rel=1e-12)  # the orbiter
            assert ln.get_label() == f"{kind}: {freq[kind]:.3g} omega"
            crossings = int(np.count_nonzero(np.diff(np.sign(y[1:-1]))))
            rank = 0 if kind == first else int(kind.rsplit("-", 1)[1])
            assert crossings == max(rank - 1, 0), (kind, y)
            if kind == first:  # the whole tether turns
                assert (np.diff(y) > 0).all() and y[-1] == pytest.approx(1.0, rel=1e-12)
    assert freq["roll"] == pytest.approx(2.0, rel=1e-5)  # the roll at 2 omega for any density
    assert "10 segments of 100 km, 1.4 kg/km, under 500 kg" in caption
    assert overlapping_texts(fig) == []
