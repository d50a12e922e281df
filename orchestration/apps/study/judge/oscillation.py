"""Limit cycles and instability of one run, from its tracking error after settling.

A closed loop on this plant that is on the edge of stability does not diverge: valve
saturation and the orifice law bound it, and it oscillates at the loop's crossover or at
the hydraulic mode (tens to hundreds of Hz) while the slow tracking error (the 0.25 Hz
trajectory and its turnarounds) stays small. :func:`limit_cycle` finds that oscillation
in the spectrum of e = x - x_d (true position) after ``t_settle``:

1. Welch's power spectral density of e (Hann segments of :data:`SEGMENT` samples, each with
   its mean removed, scipy.signal.welch), restricted to f >= :data:`F_MIN` (40 times the
   trajectory's 0.25 Hz: above its harmonics);
2. the dominant frequency f_lc is the peak of that band; its amplitude A is the amplitude
   of the sinusoid with the power of the peak's +/- :data:`PEAK_BINS` bins; its
   *prominence* is that power over the band's;
3. the same band power in the command u gives the command's amplitude at f_lc (V);
4. the *duty* is the share of :data:`WINDOW` s windows in which the oscillation is present
   (band-passed e around f_lc reaching a third of A): 1 for a sustained cycle, lower for
   bursts (e.g. at the turnarounds).

The run is flagged as a limit cycle when A >= :data:`AMPLITUDE` and the prominence is at
least :data:`PROMINENCE` (one narrow peak, not broadband noise). :func:`stability` sorts a
run into ``stable``, ``limit cycle``, ``diverged`` (max |e| after the transient above
:data:`DIVERGED`, the scenarios' own stability bound) or ``failed`` (no result).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

#: Lowest frequency searched for a limit cycle, Hz.
F_MIN = 10.0
#: Welch segment length (samples at 1 kHz: about 1 Hz resolution).
SEGMENT = 1024
#: Bins either side of the peak counted as the oscillation's power.
PEAK_BINS = 3
#: Smallest error amplitude flagged as a limit cycle, m.
AMPLITUDE = 50e-6
#: Smallest share of the band's power in the peak for a limit cycle.
PROMINENCE = 0.5
#: Window of the duty estimate, s.
WINDOW = 0.5
#: max |e| after the transient beyond which a run counts as diverged, m.
DIVERGED = 5e-3

STABLE, LIMIT_CYCLE, DIVERGED_STATUS, FAILED = "stable", "limit cycle", "diverged", "failed"


def error_spectrum(t: np.ndarray, y: np.ndarray, t_settle: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Welch PSD of ``y`` for t >= t_settle: (f in Hz, PSD in y-units^2/Hz)."""
    from scipy.signal import welch

    after = np.asarray(t) >= t_settle - 1e-12
    dt = float(t[1] - t[0])
    seg = np.asarray(y, dtype=float)[after]
    n = min(SEGMENT, seg.size)
    return welch(seg, fs=1.0 / dt, nperseg=n, detrend="constant")


def _band_amplitude(f: np.ndarray, psd: np.ndarray, i: int) -> float:
    lo, hi = max(i - PEAK_BINS, 0), i + PEAK_BINS + 1
    return float(np.sqrt(2.0 * np.sum(psd[lo:hi]) * (f[1] - f[0])))


def _duty(t: np.ndarray, e: np.ndarray, f_lc: float, amplitude: float) -> float:
    """Share of WINDOW-long windows whose band-passed e around f_lc reaches amplitude/3."""
    dt = float(t[1] - t[0])
    n = int(round(WINDOW / dt))
    if n < 8 or e.size < n or amplitude <= 0.0:
        return 0.0
    spec = np.fft.rfft(e - np.mean(e))
    freq = np.fft.rfftfreq(e.size, dt)
    spec[(freq < 0.8 * f_lc) | (freq > 1.2 * f_lc)] = 0.0
    band = np.fft.irfft(spec, e.size)
    windows = band[: (e.size // n) * n].reshape(-1, n)
    peaks = np.max(np.abs(windows), axis=1)
    return float(np.mean(peaks >= amplitude / 3.0))


def limit_cycle(series: Mapping[str, np.ndarray], t_settle: float) -> dict[str, float | bool]:
    """The dominant oscillation of e after ``t_settle`` (see the module docstring).

    Returns ``lc_freq`` (Hz), ``lc_amp_e`` (m), ``lc_amp_u`` (V), ``lc_prominence`` (-),
    ``lc_duty`` (-) and ``lc_flag`` (bool).
    """
    t = np.asarray(series["t"], dtype=float)
    e = np.asarray(series["x"], dtype=float) - np.asarray(series["x_ref"], dtype=float)
    u = np.asarray(series["u"], dtype=float)
    f, pe = error_spectrum(t, e, t_settle)
    band = f >= F_MIN
    if not np.any(band) or not np.any(pe[band] > 0.0):
        return {"lc_freq": 0.0, "lc_amp_e": 0.0, "lc_amp_u": 0.0, "lc_prominence": 0.0,
                "lc_duty": 0.0, "lc_flag": False}
    i = int(np.flatnonzero(band)[np.argmax(pe[band])])
    amp = _band_amplitude(f, pe, i)
    lo, hi = max(i - PEAK_BINS, 0), i + PEAK_BINS + 1
    prominence = float(np.sum(pe[lo:hi]) / np.sum(pe[band]))
    _, pu = error_spectrum(t, u, t_settle)
    after = t >= t_settle - 1e-12
    duty = _duty(t[after], e[after], float(f[i]), amp)
    return {"lc_freq": float(f[i]), "lc_amp_e": amp, "lc_amp_u": _band_amplitude(f, pu, i),
            "lc_prominence": prominence, "lc_duty": duty,
            "lc_flag": bool(amp >= AMPLITUDE and prominence >= PROMINENCE)}


def stability(metrics: Mapping[str, float] | None) -> str:
    """``failed`` (no metrics), ``diverged``, ``limit cycle`` or ``stable``."""
    if metrics is None:
        return FAILED
    worst = metrics["max_abs_e_after_transient"]
    if not np.isfinite(worst) or worst > DIVERGED:
        return DIVERGED_STATUS
    if metrics.get("lc_flag"):
        return LIMIT_CYCLE
    return STABLE
