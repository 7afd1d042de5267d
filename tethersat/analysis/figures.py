"""Analysis of runs: pitch and roll figures, phase-plane semi-axes, spectra, Figs. 5 and 9."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..integrate.outputs import pitch_rate
from ..integrate.simulation import Run
from ..model.frame import orbiter_offset


def half_range(a) -> float:
    """Half the peak-to-peak range of a series [its unit]."""
    a = np.asarray(a)
    return 0.5 * float(a.max() - a.min())


def pitch_semi_axes(run: Run) -> tuple[float, float]:
    """Phase-plane semi-axes (theta - theta_s [rad], d theta/dt [-]) as the paper draws them:
    half the peak-to-peak range over the run of each."""
    theta = run.out["pitch_rad"] - run.eq.pitch_rad
    return half_range(theta), half_range(pitch_rate(run.params, run.t, run.states))


def summary(run: Run) -> dict:
    """The figures of `tethersat simulate --json` and of summary.json. Every dimensional key
    ends in its SI unit; ``_omega`` marks a rate in units of the orbit rate omega (d/d(omega t),
    the paper's dimensionless time); counts have no suffix.

    Args:
        run: a finished run.

    Returns:
        dict: the figures, units in the keys.
    """
    o = run.out
    th, thd = pitch_semi_axes(run)
    s = {
        "max_abs_pitch_dev_rad": float(np.abs(o["pitch_rad"] - run.eq.pitch_rad).max()),
        "max_abs_roll_rad": float(np.abs(o["roll_rad"]).max()),
        "max_abs_z_dev_m": float(np.abs(o["z_m"] - o["z_m"][0]).max()),
        "tension_N": {"min": float(o["tension_N"].min()), "max": float(o["tension_N"].max())},
        "pitch_semi_axis_rad": th,
        "pitch_rate_semi_axis_omega": thd,
        "pitch_rate_semi_axis_rad_s": thd * run.params.omega,
        "orbit_rate_rad_s": run.params.omega,
        "duration_s": float(run.time_s[-1]),
        "samples": int(run.samples or len(run.time_s)),
        "equilibrium_pitch_rad": float(run.eq.pitch_rad),
    }
    s.update(events_summary(run.events, run.ended_by, run.event_counts))
    if run.samples and run.samples > len(run.time_s):  # a long run: its kept rows are decimated
        s["summary_from_samples"] = int(len(run.time_s))
    if run.error:
        s["error"] = run.error
    return s


def events_summary(events, ended_by=None, counts=None) -> dict:
    """summary.json's ``events`` (a list of {kind, time_s, orbit, detail}), ``event_counts``
    (every event of each kind, listed or not) and, when one ended the run, ``ended_by``."""
    out: dict = {"events": [e.as_dict() for e in events]}
    if counts:
        out["event_counts"] = dict(counts)
    if ended_by is not None:
        out["ended_by"] = ended_by.as_dict()
    return out


def pitch_growth(run: Run) -> dict | None:
    """The measured growth of the pitch response: max |theta - theta_s| in each whole orbit
    and the least-squares slope of its logarithm against time from the second orbit on (the
    first holds the start's transient) [1/s]; None for runs of fewer than three orbits. For a
    free libration this is the real part of its eigenvalue times omega (Eq. 12). The orbits
    are counted from the first row (a span of a run may start later than t = 0).

    Args:
        run: a finished run.

    Returns:
        dict: the amplitudes per orbit and the growth rate [1/s]; or None.
    """
    T = 2.0 * math.pi / run.params.omega
    t0 = float(run.time_s[0])
    n = int((run.time_s[-1] - t0) // T + 1e-9)
    if n < 3:
        return None
    theta = np.abs(run.out["pitch_rad"] - run.eq.pitch_rad)
    k = np.floor((run.time_s - t0) / T).astype(int)
    amp = np.array([theta[k == j].max() for j in range(n)])
    mid = t0 + (np.arange(n) + 0.5) * T
    rate = float(np.polyfit(mid[1:], np.log(np.maximum(amp[1:], 1e-300)), 1)[0])
    return {
        "growth_rate_1_s": rate,
        "orbit_max_pitch_dev_rad": [float(a) for a in amp],
        "initial_pitch_dev_rad": float(theta[0]),
    }


def spectrum(t, signal, pad: int = 8):
    """One-sided amplitude spectrum of a uniformly sampled signal against dimensionless angular
    frequency [-] (units of omega); Hann window, zero padding by ``pad``.

    Args:
        t: the sample times [-], uniform.
        signal: the samples.
        pad: the zero-padding factor.

    Returns:
        tuple: (the angular frequencies [-], the amplitudes).
    """
    t = np.asarray(t, dtype=float)
    sig = np.asarray(signal, dtype=float)
    if len(t) < 8:
        raise ParameterError(f"spectrum needs at least 8 samples, got {len(t)}")
    dt = float(t[1] - t[0])
    if not math.isclose(t[-1] - t[-2], dt, rel_tol=1e-6):  # a run's shortened last step
        t, sig = t[:-1], sig[:-1]
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-12 * abs(dt)):
        raise ParameterError("spectrum needs uniformly sampled t")
    win = np.hanning(len(sig))
    n = pad * len(sig)
    amp = np.abs(np.fft.rfft((sig - sig.mean()) * win, n)) * 2.0 / win.sum()
    freq = 2.0 * np.pi * np.fft.rfftfreq(n, dt)
    return freq, amp


# the bands of Fig. 2's pitch spectrum [units of omega]: the forcing, the libration, the elastic
FIG2_BANDS = ((0.5, 1.3), (1.3, 3.0), (10.0, 40.0))


def band_peak(freq, amp, lo: float, hi: float) -> float:
    """The frequency of the largest amplitude in [lo, hi] of a spectrum (``spectrum``) [-]."""
    sel = (freq >= lo) & (freq <= hi)
    return float(freq[sel][np.argmax(amp[sel])])


def half_growth(a) -> float:
    """The largest |a| of a run's second half over that of its first half [-]."""
    a = np.asarray(a)
    half = len(a) // 2
    return float(np.abs(a[half:]).max() / np.abs(a[:half]).max())


def spectrum_peaks(
    t,
    signal,
    n_peaks: int = 3,
    min_freq: float = 0.3,
    pad: int = 8,
    min_separation: float | None = None,
):
    """The n largest local maxima of the spectrum above min_freq, as (frequency [-], amplitude)
    sorted by frequency. Peaks closer than ``min_separation`` (default: the window's main-lobe
    half-width) to a larger one are dropped.

    Args:
        t: the sample times [-], uniform.
        signal: the samples.
        n_peaks: how many peaks.
        min_freq: the lowest frequency considered [-].
        pad: the zero-padding factor.
        min_separation: the least distance to a larger peak [-] (None: the main lobe's).

    Returns:
        list: (frequency [-], amplitude) of each peak, by frequency.
    """
    freq, amp = spectrum(t, signal, pad)
    return peaks_of(freq, amp, float(t[-1] - t[0]), n_peaks, min_freq, min_separation)


def peaks_of(freq, amp, T: float, n_peaks: int = 3, min_freq: float = 0.3, min_separation=None):
    """``spectrum_peaks`` of a spectrum already computed over a record of length T [-]."""
    sep = min_separation if min_separation is not None else 2.0 * 2.0 * np.pi / T
    i = np.flatnonzero((amp[1:-1] > amp[:-2]) & (amp[1:-1] >= amp[2:])) + 1
    i = i[freq[i] >= min_freq]
    chosen: list[int] = []
    for j in i[np.argsort(amp[i])[::-1]]:
        if all(abs(freq[j] - freq[c]) >= sep for c in chosen):
            chosen.append(j)
        if len(chosen) == n_peaks:
            break
    chosen.sort()
    out = []
    for j in chosen:  # parabolic interpolation of the peak on log amplitude
        a, b, c = np.log(amp[j - 1 : j + 2] + 1e-300)
        d = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
        out.append((float(freq[j] + d * (freq[1] - freq[0])), float(amp[j])))
    return out


def delta_y_e(run: Run) -> float:
    """Max |y(t) - y(0) - y_B(t)| over the run [-] (Fig. 5, eccentric case).

    Args:
        run: a finished run.

    Returns:
        float: Delta y_e [-].
    """
    _, y_B = orbiter_offset(run.params.eccentricity, run.params.Pi_l, run.t)
    y = run.states[:, 1]
    return float(np.abs(y - y[0] - y_B).max())


def delta_z(run: Run) -> float:
    """Max |z(t) - z(0)| over the run [-] (Fig. 9).

    Args:
        run: a finished run.

    Returns:
        float: Delta z [-].
    """
    z = run.states[:, 2]
    return float(np.abs(z - z[0]).max())
