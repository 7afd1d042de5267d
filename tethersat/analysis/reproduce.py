"""Every quantitative claim of the paper next to tethersat's value (``tethersat reproduce``).

Nothing here is tuned: each value comes from the model as docs/model.md fixes it, and where it
differs from the paper the note says why we think it does.
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import ORBITS_11, PAPER_CRITICAL_LENGTH_M, PAPER_ECCENTRICITY, SIX_ORBITS
from ..errors import ParameterError, SimulationError
from ..integrate.simulation import simulate
from ..model.atmosphere import default_us76
from ..model.dynamics import Coefficients, derivatives
from ..model.nrlmsis import NRLMSIS
from ..model.params import SystemParams
from . import figures as analysis
from .floquet import critical_length_flown_m, floquet
from .shape import pitch_growth_rate_1_s, static_shape
from .shooting import NoPeriodicSolution
from .stability import critical_length_m, equilibrium, linear_analysis

OUTPUT_STEP_S = 10.0


def case(
    length_km: float, mass_kg: float = 500.0, e: float = 0.0, i_rad: float = 0.0, aero: bool = True,
    **tether: float,
) -> SystemParams:  # fmt: skip
    """A case of the paper: its constants (Sec. II) with the given tether, mass, e and i (and
    ``tether``: a massive tether's segments, density, diameter and C_d)."""
    return SystemParams(
        mass_kg=mass_kg, length_m=length_km * 1e3, eccentricity=e, inclination_rad=i_rad, aero=aero,
        **tether,
    )  # fmt: skip


def run_t(p: SystemParams, t_end: float, **kw):
    """A run to dimensionless time t_end at the default steps (docs/model.md initial state)."""
    return simulate(p, duration_s=t_end / p.omega, output_step_s=OUTPUT_STEP_S, **kw)


def delta_y_ratio(
    length_km: float, mass_kg: float, e: float = PAPER_ECCENTRICITY, **tether
) -> float:
    """Fig. 5: Delta y_e (e > 0) over Delta y (e = 0), 11 orbits (t = 70), 100 m offset."""
    dy_e = analysis.delta_y_e(run_t(case(length_km, mass_kg, e, **tether), ORBITS_11))
    dy_0 = analysis.delta_y_e(run_t(case(length_km, mass_kg, 0.0, **tether), ORBITS_11))
    return dy_e / dy_0


def delta_z(length_km: float, mass_kg: float, i_rad: float) -> float:
    """Fig. 9: max |z - z(0)| over six orbits (t = 12 pi) [-], unperturbed start at the node."""
    return analysis.delta_z(run_t(case(length_km, mass_kg, 0.0, i_rad), SIX_ORBITS))


def z_only_run(p: SystemParams, t_end: float, h: float):
    """Fig. 6: Eq. (19) alone, x and y held at their equilibrium values.

    Args:
        p: the parameter point.
        t_end: the duration [-].
        h: the sampling interval [-] (samples every 4 h, as the paper's runs).

    Returns:
        tuple: the times t and z [-] (arrays).
    """
    from scipy.integrate import solve_ivp  # deferred: 0.6 s, this figure only

    eq = equilibrium(p, default_us76())
    k = Coefficients.of(p)
    delta = default_us76().delta

    def f(t, zw):  # the kernel's dw/dt with x, y at rest at the equilibrium
        z, w = float(zw[0]), float(zw[1])
        return w, derivatives(t, eq.x, eq.y, z, 0.0, 0.0, w, k, delta)[5]

    n = int(round(t_end / (h * 4)))
    t = np.arange(n + 1) * h * 4
    sol = solve_ivp(f, (0.0, float(t[-1])), [eq.z, 0.0], method="DOP853", t_eval=t,
                    rtol=1e-10, atol=1e-13)  # fmt: skip
    return t, sol.y[0]


def _eigenvalues_60km(add, atm) -> None:
    """Sec. II: eigenvalues of A at 60 km, 500 kg."""
    la60 = linear_analysis(case(60), atm)
    lib, ela = la60.libration.eigenvalue, la60.elastic.eigenvalue
    note_re = (
        "a near-cancellation of the drag damping (X_u, Y_v) against the density-gradient "
        "term Y_x, so the most sensitive number to the density and lambda at 139 km; the "
        "paper's interpolation of the US76 table is unknown. Ours is 8x smaller; a "
        "paper value of -4.7e-6 (one digit lost in the OCR) would be within 20 %"
    )
    add("60 km libration eigenvalue, real part", -4.7e-5, lib.real, "omega", note_re)
    add(
        "60 km libration eigenvalue, imaginary part",
        1.74,
        lib.imag,
        "omega",
        "sqrt(3) ~ 1.732 without drag",
    )
    add("60 km elastic eigenvalue, real part", -7e-5, ela.real, "omega", "")
    add("60 km elastic eigenvalue, imaginary part", 21.7, ela.imag, "omega", "~sqrt(Pi_s + 3)")


def _fig2_spectrum(add, atm) -> None:
    """Sec. II: the three frequencies of the theta - theta(0) spectrum (Fig. 2 case)."""
    p2 = case(60, e=PAPER_ECCENTRICITY)
    r2 = run_t(p2, ORBITS_11)
    dtheta = r2.out["pitch_rad"] - r2.out["pitch_rad"][0]
    freq, amp = analysis.spectrum(r2.t, dtheta)
    w = p2.omega
    forcing, libr, elas = (analysis.band_peak(freq, amp, *b) for b in analysis.FIG2_BANDS)
    note_fft = (
        "largest FFT peak of theta - theta(0) in its band (0.5-1.3, 1.3-3, 10-40 omega), "
        "11 orbits sampled every 10 s"
    )
    add("libration frequency omega_l (Fig. 2 spectrum)", 2.1e-3, libr * w, "1/s", note_fft)
    add("elastic frequency omega_e (Fig. 2 spectrum)", 2.6e-2, elas * w, "1/s", note_fft)
    add("forcing (orbital) frequency omega", 1.2e-3, forcing * w, "1/s", note_fft)


# R = 0 for 500 kg with the US76 table that interpolated the published values (before the
# smoothing of tools/make_us76_table.py), for the record of how far the smoothing moved it
LC_INTERPOLATED_TABLE_M = 63238.2


def _fig3_critical_length_and_ellipse(add, atm) -> None:
    """Fig. 3: R = 0 length and the e = 0 ellipse at 61 km."""
    Lc = critical_length_m(case(60), atm)
    add(
        "tether length where R = 0, m = 500 kg",
        PAPER_CRITICAL_LENGTH_M,
        Lc,
        "m",
        "R crosses zero where lambda and delta balance; sensitive to the density fit near "
        "137-140 km, a few km is a few percent in lambda. Smoothing the US76 table "
        f"(tools/make_us76_table.py) moved it by {Lc - LC_INTERPOLATED_TABLE_M:+.1f} m from "
        f"the {LC_INTERPOLATED_TABLE_M:.1f} m of the table through the published values (and R "
        f"at 100 km by 1 %, from -2.654e-3)",
    )
    r3 = run_t(case(61), ORBITS_11)
    th, thd = analysis.pitch_semi_axes(r3)
    add(
        "61 km, e = 0: phase-plane semi-axis theta",
        1.6e-3,
        th,
        "rad",
        "100 m lateral offset over 61 km is 1.64e-3",
    )
    add("61 km, e = 0: phase-plane semi-axis theta_dot", 2.8e-3, thd, "omega", "sqrt(3) theta")
    r3e = run_t(case(61, e=PAPER_ECCENTRICITY), ORBITS_11)
    th_e, _ = analysis.pitch_semi_axes(r3e)
    add(
        "61 km, e = 1.5e-4: bounded (semi-axis theta)",
        None,
        th_e,
        "rad",
        "paper: bounded by two limit cycles; no divergence",
    )
    r3x = run_t(case(61, e=1.5e-3), ORBITS_11)
    add(
        "61 km, e = 1.5e-3: bounded (semi-axis theta)",
        None,
        analysis.pitch_semi_axes(r3x)[0],
        "rad",
        "paper: same non-divergent behaviour",
    )


def _fig4_100km(add, atm) -> None:
    """Fig. 4 and Sec. II text at 100 km."""
    la100 = linear_analysis(case(100), atm)
    add("100 km, 500 kg: Routh discriminant R", -2.7e-3, la100.routh, "-", "unstable")
    add(
        "100 km, 500 kg: damping ratio zeta (libration)",
        -1.1e-2,
        la100.libration.damping_ratio,
        "-",
        "",
    )
    la100h = linear_analysis(case(100, 1000.0), atm)
    add(
        "100 km, 1000 kg: damping ratio zeta (libration)",
        -1.9e-2,
        la100h.libration.damping_ratio,
        "-",
        "",
    )
    r4a = run_t(case(100), ORBITS_11)
    r4b = run_t(case(100, e=PAPER_ECCENTRICITY), ORBITS_11)
    a4a = analysis.summary(r4a)["max_abs_pitch_dev_rad"]
    a4b = analysis.summary(r4b)["max_abs_pitch_dev_rad"]
    add(
        "100 km: max pitch deviation, e = 1.5e-4 over e = 0",
        "several times",
        a4b / a4a,
        "-",
        "Fig. 4a vs 4b",
    )
    r4n = run_t(case(100, e=PAPER_ECCENTRICITY, aero=False), ORBITS_11)
    th_n, thd_n = analysis.pitch_semi_axes(r4n)
    add(
        "100 km, e = 1.5e-4, no drag: semi-axis theta",
        9.8e-4,
        th_n,
        "rad",
        "100 m over 100 km is 1e-3",
    )
    add("100 km, e = 1.5e-4, no drag: semi-axis theta_dot", 1.7e-3, thd_n, "omega", "")
    add(
        "orbiter altitude variation for e = 1.5e-4",
        2e3,
        2 * PAPER_ECCENTRICITY * case(60).orbit_radius_m,
        "m",
        "2 e R0",
    )


def _fig5_delta_y(add, atm) -> None:
    """Fig. 5: Delta y_e / Delta y."""
    for m in (500.0, 1000.0):
        for L in (60, 75, 90, 100):
            add(
                f"Fig. 5: Delta y_e / Delta y, l_u = {L} km, m = {m:.0f} kg",
                "~1" if L < 80 else "> 1",
                delta_y_ratio(L, m),
                "-",
                "paper: no influence below 80 km, much larger above; smaller for 1000 kg",
            )


# a tether of flown construction: TiPS's braid (1.4 kg/km, 2 mm; scenarios/default_massive.toml)
TIPS_MASS: dict[str, float] = {"tether_density_kg_m": 1.4e-3}
TIPS_DRAG: dict[str, float] = {**TIPS_MASS, "tether_diameter_m": 2e-3, "tether_cd": 2.2}
MASSIVE_SEGMENTS = 40  # 1 % on the pitch, its growth rate and the tension (docs/model.md)
FIG5_SEGMENTS = 10  # the Fig. 5 runs' (11 orbits each; the pitch there 3 % from its limit)


def _sec4_massive_tether(add, atm) -> None:
    """Sec. IV: "for cables of 60 km and longer, there are not appreciable differences" with
    the tether's mass and drag (the reviewer's question). The circular equatorial orbit's
    equilibrium pitch and libration growth rate from the static shape and the modes, TiPS's
    tether against the massless one (the paper's column: the massless value, which the claim
    says the massive tether keeps); and Fig. 5's ratio with it."""
    for L in (60, 75, 90, 100):
        base = case(L)
        pitch0 = static_shape(base, atm).pitch_rad
        growth0 = pitch_growth_rate_1_s(base, atm)
        for name, tether in (("mass", TIPS_MASS), ("mass and drag", TIPS_DRAG)):
            p = base.with_(segments=MASSIVE_SEGMENTS, **tether)
            # the paper's claim is the massless value: "no appreciable differences"
            add(
                f"Sec. IV: equilibrium pitch with TiPS's tether ({name}), l_u = {L} km",
                pitch0,
                static_shape(p, atm).pitch_rad,
                "rad",
                f"paper: as the massless tether (its value here); {MASSIVE_SEGMENTS} segments",
            )
            add(
                f"Sec. IV: libration growth rate with TiPS's tether ({name}), l_u = {L} km",
                growth0,
                pitch_growth_rate_1_s(p, atm),
                "1/s",
                f"paper: as the massless tether (its value here); {MASSIVE_SEGMENTS} segments"
                + ("; 60 km is at the massless critical length, both rates ~0" if L == 60 else ""),
            )
        add(
            f"Sec. IV: Fig. 5's Delta y_e / Delta y with TiPS's tether (mass and drag), "
            f"l_u = {L} km",
            "~1" if L < 80 else "> 1",
            delta_y_ratio(L, 500.0, segments=FIG5_SEGMENTS, **TIPS_DRAG),
            "-",
            f"{FIG5_SEGMENTS} segments, 500 kg; the massless ratio is Fig. 5's row above",
        )


ROLL_SEGMENTS = 4  # the polar roll's: 4 segments within 0.3 % of 10 with the mass, 25 % with drag


def _ref5_polar_roll(add, atm) -> None:
    """Ref. 5's "growth of the roll amplitude" for a massive, flexible tether: the roll
    mode's Floquet growth rate on the polar orbit, TiPS's tether (its mass, then its mass and
    drag) against the paper's massless one, over the length."""
    for L in (60, 75, 90, 100):
        polar = case(L, i_rad=math.pi / 2)
        for name, tether in (("massless", None), ("mass", TIPS_MASS), ("mass and drag", TIPS_DRAG)):
            p = polar if tether is None else polar.with_(segments=ROLL_SEGMENTS, **tether)
            what = "the paper's massless tether" if tether is None else f"TiPS's tether ({name})"
            try:
                rate, note = floquet(p, atm).mode_growth_rate_1_s("roll"), ""
            except NoPeriodicSolution as exc:
                rate, note = None, f"no periodic motion: {str(exc).split(':')[0]}"
            if tether is not None:
                note = f"{ROLL_SEGMENTS} segments" + (f"; {note}" if note else "")
            add(
                f"Ref. 5: roll growth rate on the polar orbit, {what}, l_u = {L} km",
                "> 0 (grows)" if tether is not None else "-",
                rate,
                "1/s",
                note or "the parametric resonance of Fig. 8's roll",
            )


def _sec3_polar_orbits(add, atm) -> None:
    """Sec. III: polar altitude variation, Fig. 6 and Fig. 7 peaks."""
    pp = case(60, i_rad=math.pi / 2)
    rp = run_t(pp, 2 * math.pi)
    alt = rp.out["altitude_m"]
    add(
        "polar orbit: altitude variation of the subsatellite",
        20e3,
        float(alt.max() - alt.min()),
        "m",
        "WGS-84 a - b = 21.4 km",
    )
    tz, z = z_only_run(pp, ORBITS_11, 0.0025)
    pz = analysis.spectrum_peaks(tz, z - z[0], n_peaks=3, min_freq=0.5)
    add(
        "Fig. 6: z spectrum peaks (x, y frozen), i = 90 deg, 60 km",
        "1, 2, 3",
        ", ".join(f"{f:.2f}" for f, _ in pz),
        "omega",
        "three largest peaks above 0.5",
    )
    r7 = run_t(pp, ORBITS_11)
    py = analysis.spectrum_peaks(r7.t, r7.states[:, 1] - r7.states[0, 1], n_peaks=2, min_freq=1.2)
    add(
        "Fig. 7: y spectrum peaks, i = 90 deg, 60 km",
        "1.73, 2",
        ", ".join(f"{f:.2f}" for f, _ in py),
        "omega",
        "two largest peaks above 1.2",
    )


def _fig8_floquet(add, atm) -> None:
    """Fig. 8: polar orbit, 90 km, 500 kg: the paper's "divergent pitch and roll", by Floquet."""
    p = case(90, 500.0, 0.0, math.pi / 2)
    fl = floquet(p, atm)
    T = fl.period_s
    for mode in ("pitch", "roll"):
        g = fl.mode_growth_rate_1_s(mode)
        add(
            f"Fig. 8: {mode} on the polar orbit, 90 km, 500 kg (Floquet)",
            "divergent",
            math.exp(g * T),
            "per orbit",
            f"largest |mu| of the {mode} mode: growth {g:.3g} 1/s, e-folding "
            f"{1.0 / (g * T):.0f} orbits"
            + (" (a parametric resonance of the roll with the density's twice-per-orbit swing)"
               if mode == "roll" else ""),
        )  # fmt: skip
    r = run_t(p, ORBITS_11)
    dy = r.states[:, 1] - r.states[0, 1]
    dz = r.states[:, 2] - r.states[0, 2]
    for name, d in (("y - y(0)", dy), ("z - z(0)", dz)):
        add(
            f"Fig. 8: max |{name}| in orbits 6-11 over orbits 1-5, 90 km",
            "> 1 (growing)",
            analysis.half_growth(d),
            "-",
            "the 11-orbit run the paper plots: mostly the forced response on top of growth by "
            "|mu|^11",
        )


def _fig9_delta_z(add, atm) -> None:
    """Fig. 9: Delta z."""
    for m in (500.0, 1000.0):
        for L in (60, 80, 90, 95):
            add(
                f"Fig. 9: Delta z, l_u = {L} km, m = {m:.0f} kg, i = 90 deg",
                "small" if L < 80 else "exponential increase",
                delta_z(L, m, math.pi / 2),
                "-",
                "max |z - z(0)| over six orbits",
            )


def claims() -> list[dict]:
    """Compute every claim; each a dict with claim, paper, tethersat, unit, note."""
    atm = default_us76()
    out: list[dict] = []

    def add(claim, paper, ours, unit, note):
        out.append({"claim": claim, "paper": paper, "tethersat": ours, "unit": unit, "note": note})

    for section in (
        _eigenvalues_60km,
        _fig2_spectrum,
        _fig3_critical_length_and_ellipse,
        _fig4_100km,
        _fig5_delta_y,
        _sec4_massive_tether,
        _ref5_polar_roll,
        _sec3_polar_orbits,
        _fig8_floquet,
        _fig9_delta_z,
    ):
        section(add, atm)
    return out


class _Scaled:
    """A density model times a constant (lambda unchanged), for the atmosphere study."""

    def __init__(self, base, factor: float):
        self.base, self.factor = base, factor
        self.name = f"{base.name} x {factor:g}"
        self.h_min_m, self.h_max_m = base.h_min_m, base.h_max_m

    def delta(self, h):
        return self.factor * self.base.delta(h)

    def delta_array(self, h):
        return self.factor * self.base.delta_array(h)

    def density(self, h):
        return self.factor * self.base.density(h)

    def log_gradient(self, h):
        return self.base.log_gradient(h)

    def density_and_gradient(self, h):
        rho, g = self.base.density_and_gradient(h)
        return self.factor * rho, self.factor * g


class _Shifted(_Scaled):
    """A density model as if the subsatellite sat dh lower: rho(h) = base(h - dh)."""

    def __init__(self, base, dh_m: float):
        super().__init__(base, 1.0)
        self.dh = dh_m
        self.name = f"{base.name} as if {dh_m / 1e3:g} km lower: rho(h - {dh_m / 1e3:g} km)"
        self.h_min_m, self.h_max_m = base.h_min_m + dh_m, base.h_max_m + dh_m

    def delta(self, h):
        return self.base.delta(h - self.dh)

    def delta_array(self, h):
        return self.base.delta_array(h - self.dh)

    def density(self, h):
        return self.base.density(h - self.dh)

    def log_gradient(self, h):
        return self.base.log_gradient(h - self.dh)

    def density_and_gradient(self, h):
        return self.base.density_and_gradient(h - self.dh)


ACTIVITY = {  # (F10.7 and its 81-day mean, Ap) of issue #13's solar minimum, mean and maximum
    "minimum": (70.0, 4.0),
    "mean": (150.0, 15.0),
    "maximum": (250.0, 50.0),
}


def atmosphere_study() -> list[dict]:
    """The paper's R = 0 at 61 km (500 kg) and its 60 km libration damping (-4.7e-5) in other
    plausible atmospheres: US76 scaled and shifted as the two readings of the paper suggest,
    and NRLMSIS 2.1 at solar minimum, mean and maximum over the equator at local midnight and
    noon of the epoch's day. Nothing is tuned: every row is a fixed, named atmosphere."""

    us76 = default_us76()
    atms: list = [us76, _Scaled(us76, 1.3), _Shifted(us76, 4e3)]
    for level, (f107, ap) in ACTIVITY.items():
        msis = NRLMSIS(f107=f107, f107a=f107, ap=ap)
        for when, lon in (("midnight", 0.0), ("noon", math.pi)):
            col = msis.column(0.0, lon, 0.0)
            col.name = f"NRLMSIS 2.1, solar {level} (F10.7 = {f107:g}, Ap = {ap:g}), {when}"
            atms.append(col)
    p = case(60.0)
    rows = []
    for atm in atms:
        la = linear_analysis(p, atm)
        rows.append(
            {
                "atmosphere": atm.name,
                "critical_length_m": critical_length_m(p, atm),
                "libration_real_60km_omega": la.libration.eigenvalue.real,
                "rho_139km_kg_m3": float(atm.density(139e3)),
            }
        )
    return rows


DENSITY_MAP_KG_KM = (0.0, 0.5, 1.0, 1.4, 2.0, 3.0, 5.0, 7.0, 10.0)
MAP_SEGMENTS = 20  # the critical length within 0.3 % of 10 segments
MAP_SHORTEST_M = 2e3  # 1000 kg under a tether with drag turns unstable at 5-7 km


def density_study() -> list[dict]:
    """The critical length on the circular equatorial orbit over the tether's own density
    (DENSITY_MAP_KG_KM) for 500 and 1000 kg: the tether's mass alone, and a braid of TiPS's
    construction (its diameter 2 mm sqrt(density / 1.4 kg/km), C_d 2.2), where the pitch pair
    of the modes about the static shape turns unstable; at no density the paper's R = 0."""
    atm = default_us76()
    rows = []
    for m in (500.0, 1000.0):
        base = case(40.0, m)  # a length every mass allows: the search scans from 20 km up
        for rho in DENSITY_MAP_KG_KM:
            row: dict[str, float | None] = {"mass_kg": m, "tether_density_kg_km": rho}
            for key, drag in (("mass_only_m", False), ("with_drag_m", True)):
                if rho == 0.0:
                    row[key] = critical_length_m(base, atm)
                    continue
                d = TIPS_DRAG["tether_diameter_m"] * math.sqrt(rho / 1.4) if drag else 0.0
                p = base.with_(segments=MAP_SEGMENTS, tether_density_kg_m=rho * 1e-3,
                               tether_diameter_m=d)  # fmt: skip
                try:
                    row[key] = critical_length_flown_m(p, atm, lo_m=MAP_SHORTEST_M)
                except (SimulationError, ParameterError):  # no length with a shape turns
                    row[key] = None
            rows.append(row)
    return rows


def fmt(v) -> str:
    """A claim's value as the table prints it: four significant digits, the text as it is, or
    "-" for none."""
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    return f"{v:.4g}"


def ratio(c: dict):
    """A claim's ours-over-paper ratio, None where either is not a number or the paper's is 0."""
    p, t = c["paper"], c["tethersat"]
    if isinstance(p, (int, float)) and isinstance(t, (int, float)) and p != 0:
        return t / p
    return None


def markdown(
    cs: list[dict],
    study: list[dict] | None = None,
    density: list[dict] | None = None,
    figures: list | None = None,
    figures_at: str = "figures",
) -> str:
    """The claims (and the atmosphere and density studies, and the paper's figures drawn by
    ``paper_figures.draw`` into the folder ``figures_at``, relative to the page) as the
    markdown of docs/reproduction.md."""
    lines = [
        "# Reproduction of the paper's numbers",
        "",
        "Generated by `tethersat reproduce`. Paper: de Matteis & de Socio, *Dynamics of a "
        "Tethered Satellite in Elliptical, Non-Equatorial Orbits*. Model choices: "
        "[docs/model.md](model.md); nothing is tuned to match.",
        "",
        "| claim | paper | tethersat | ratio | unit | note |",
        "|---|---|---|---|---|---|",
    ]
    for c in cs:
        cells = (c["claim"], fmt(c["paper"]), fmt(c["tethersat"]), fmt(ratio(c)), c["unit"])
        lines.append("| " + " | ".join(_cell(x) for x in (*cells, c["note"])) + " |")
    if figures:
        lines += _figures_markdown(figures, figures_at)
    lines += _fig8_markdown(cs)
    lines += _ref5_markdown(cs)
    if study is not None:
        lines += _study_markdown(study)
    if density is not None:
        lines += _density_markdown(density)
    return "\n".join(lines) + "\n"


def _figures_markdown(figures: list, at: str) -> list[str]:
    """Each of the paper's figures drawn from our runs, with the paper's caption and words
    beside it and our verdict (tethersat.analysis.paper_figures)."""
    lines = [
        "",
        "## The paper's figures, drawn from our runs",
        "",
        "Drawn by `tethersat reproduce --markdown FILE --figures DIR` (FILE = this page, "
        "DIR = docs/figures), with the paper's cases, axes and units (x, y, z in units of the "
        "tether length, t in units of 1/omega). The paper's own images are not available: each is "
        "compared with the paper's caption and words, quoted.",
    ]
    for f in figures:
        lines += [
            "",
            f"### Fig. {f.number}",
            "",
            f"![{f.alt}]({at}/{f.file})",
            "",
            f"*Fig. {f.number} (the paper's caption): {f.caption}*",
            "",
            f'- **The paper**: "{f.statement}".',
            f"- **Ours**: {f.verdict}",
        ]
    return lines


def _cell(text) -> str:
    """A table cell: a | inside (|mu|, max |z|) would end it."""
    return str(text).replace("|", "\\|")


def _fig8_markdown(cs: list[dict]) -> list[str]:
    """What the Floquet analysis says of Fig. 8's "divergent pitch and roll"."""
    by = {c["claim"]: c["tethersat"] for c in cs}
    pitch = by["Fig. 8: pitch on the polar orbit, 90 km, 500 kg (Floquet)"]
    roll = by["Fig. 8: roll on the polar orbit, 90 km, 500 kg (Floquet)"]
    grow_y = by["Fig. 8: max |y - y(0)| in orbits 6-11 over orbits 1-5, 90 km"]
    grow_z = by["Fig. 8: max |z - z(0)| in orbits 6-11 over orbits 1-5, 90 km"]
    e_p, e_r = 1.0 / math.log(pitch), 1.0 / math.log(roll)
    return [
        "",
        "## Fig. 8: the polar orbit at 90 km, by Floquet",
        "",
        "The paper says pitch and roll diverge for the 90 km tether on the polar orbit. The "
        "equations of an inclined orbit are periodic with the orbit, so the question is "
        "Floquet's (`tethersat.analysis.floquet`): the periodic motion's multipliers. Both modes "
        "are "
        f"unstable, as the paper says: the pitch pair has |mu| = {pitch:.5f} per orbit "
        f"(e-folding {e_p:.0f} orbits), the roll {roll:.5f} ({e_r:.0f} orbits), within a few "
        "percent of each other. The roll's is a parametric resonance: its multipliers are two "
        "real ones near +1, pumped at twice its own frequency by the density's twice-per-orbit "
        "swing over the oblate Earth. **Reproduced in kind, not in speed**: over the 11 orbits "
        f"the paper plots, growth by |mu|^11 is {pitch**11:.2f}x, and the y - y(0) and "
        f"z - z(0) the paper draws (`scenarios/fig8_polar_90km.toml` plots them) peak "
        f"{grow_y:.3f}x and {grow_z:.3f}x higher in orbits 6-11 than in orbits 1-5: mostly the "
        "forced response to the orbit, with the divergence underneath.",
    ]


def _density_markdown(rows: list[dict]) -> list[str]:
    """The critical length over the tether's density (``density_study``)."""

    def km(v) -> str:
        return "-" if v is None else f"{v / 1e3:.1f}"

    out = [
        "",
        "## The critical length with the tether's own mass and drag",
        "",
        "Fig. 3's R = 0 is the massless tether's. With a tether of N = "
        f"{MAP_SEGMENTS} segments, the critical length is where the pitch pair of the modes "
        "about the static shape turns unstable (circular equatorial orbit, US76; "
        "`sweeps/critical_length_density.toml` draws the mass-only column). The drag column is "
        "a braid of TiPS's construction, its diameter 2 mm sqrt(density / 1.4 kg/km), "
        "C_d 2.2; the lengths scanned from 2 km. With drag the libration's growth at these "
        "short critical lengths is slow (1e-9 1/s at 10 km for 1000 kg: decades to e-fold), "
        "but it is the sign that moves; '-': unstable at every length from 2 km.",
        "",
        "| tether density [kg/km] | 500 kg, mass only [km] | 500 kg, mass and drag [km] | "
        "1000 kg, mass only [km] | 1000 kg, mass and drag [km] |",
        "|---|---|---|---|---|",
    ]
    by = {(r["mass_kg"], r["tether_density_kg_km"]): r for r in rows}
    for rho in DENSITY_MAP_KG_KM:
        a, b = by[(500.0, rho)], by[(1000.0, rho)]
        out.append(
            f"| {rho:g} | {km(a['mass_only_m'])} | {km(a['with_drag_m'])} | "
            f"{km(b['mass_only_m'])} | {km(b['with_drag_m'])} |"
        )
    return out


def _ref5_markdown(cs: list[dict]) -> list[str]:
    """What the massive tether says of Ref. 5's roll growth (``_ref5_polar_roll``)."""
    by = {c["claim"]: c["tethersat"] for c in cs}

    def rate(what: str, L: int):
        return by[f"Ref. 5: roll growth rate on the polar orbit, {what}, l_u = {L} km"]

    lengths = (60, 75, 90, 100)
    light = [rate("TiPS's tether (mass)", L) / rate("the paper's massless tether", L)
             for L in lengths]  # fmt: skip
    dragged = {L: rate("TiPS's tether (mass and drag)", L) for L in lengths}
    drag = [dragged[L] / rate("the paper's massless tether", L) for L in lengths if dragged[L]]
    lost = [str(L) for L in lengths if dragged[L] is None]
    return [
        "",
        "## Ref. 5's roll growth, with the massive tether",
        "",
        "Ref. 5 (a massive, flexible tether) predicts a growth of the roll amplitude for some "
        "parameters. On the polar orbit the roll is unstable for every length above, the "
        "massless tether's included: the parametric resonance of Fig. 8. **The tether's mass "
        f"keeps it**, {100 * (1 - max(light)):.0f}-{100 * (1 - min(light)):.0f} % slower "
        f"({ROLL_SEGMENTS} segments of TiPS's 1.4 kg/km; 10 segments change it by 0.2 %). "
        "**Its drag makes it grow much faster**, "
        f"{min(drag):.0f}-{max(drag):.0f} times the massless rate where there is a periodic "
        "motion to analyse"
        + (
            f"; at {' and '.join(lost)} km there is none, the forced response leaves "
            "Newton's and the continuation's reach"
            if lost
            else ""
        )  # fmt: skip
        + f" (10 segments give up to 25 % more than {ROLL_SEGMENTS}). Ref. 5's roll growth is "
        "there with the massive tether, and its drag, not its mass, is what changes it.",
    ]


def _study_markdown(rows: list[dict]) -> list[str]:
    us = rows[0]
    msis = [r for r in rows if r["atmosphere"].startswith("NRLMSIS")]
    lo = min(r["critical_length_m"] for r in msis) / 1e3
    hi = max(r["critical_length_m"] for r in msis) / 1e3
    closest = min(rows, key=lambda r: abs(r["critical_length_m"] - PAPER_CRITICAL_LENGTH_M))
    out = [
        "",
        "## What the paper's US76 hides: other atmospheres",
        "",
        "Does any plausible atmosphere give the paper's R = 0 at 61 km for 500 kg and its 60 km "
        "libration damping (real part -4.7e-5 omega)? Both point to more air near 139 km than "
        "our US76: about 1.3 times the density, or the profile 4 km lower. Below, each "
        "atmosphere as it is (nothing tuned), the circular equatorial case at 200 km "
        "(`tethersat reproduce` computes this table; `sweeps/critical_length.toml` draws R = 0 "
        "against the mass for US76 and NRLMSIS at solar minimum, mean and maximum).",
        "",
        "| atmosphere | R = 0 at 500 kg [km] | 60 km libration, real part [omega] | "
        "rho at 139 km [kg/m3] |",
        "|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['atmosphere']} | {r['critical_length_m'] / 1e3:.2f} | "
            f"{r['libration_real_60km_omega']:.3g} | {r['rho_139km_kg_m3']:.3g} |"
        )
    scaled, shifted = rows[1], rows[2]
    paper_lib = -4.7e-5
    best_lib = min(rows, key=lambda r: abs(r["libration_real_60km_omega"] - paper_lib))
    same = abs(scaled["critical_length_m"] - us["critical_length_m"]) < 1.0
    out += [
        "",
        f"Found. Scaling US76 by 1.3 {'leaves' if same else 'moves'} R = 0 "
        + ("where it is" if same else f"to {scaled['critical_length_m'] / 1e3:.2f} km")
        + f" ({us['critical_length_m'] / 1e3:.2f} km in US76)"
        + (
            ": every drag term of Eq. (13) is proportional to delta, so the sign of R follows "
            "lambda alone, not the amount of air. "
            if same
            else ". "
        )
        + f"US76 read as if the subsatellite flew 4 km lower puts R = 0 at "
        f"{shifted['critical_length_m'] / 1e3:.2f} km, but its 60 km libration damping is "
        f"{shifted['libration_real_60km_omega']:.3g}. "
        f"NRLMSIS 2.1 puts it between {lo:.2f} and {hi:.2f} km over solar minimum to maximum and "
        f"local midnight to noon; the closest to the paper's 61 km is "
        f"{closest['atmosphere']} ({closest['critical_length_m'] / 1e3:.2f} km). The 60 km "
        f"libration damping comes closest to the paper's -4.7e-5 in "
        f"{best_lib['atmosphere']} ({best_lib['libration_real_60km_omega']:.3g}), "
        f"{paper_lib / best_lib['libration_real_60km_omega']:.1f} times short of it. "
        "No plausible atmosphere here reproduces both numbers; the paper's reading of the US76 "
        "table remains the likelier cause (docs/model.md).",
    ]
    return out
