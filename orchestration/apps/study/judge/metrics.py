"""Figures of merit of one closed-loop run, computed from its recorded time series.

All inputs and outputs are SI (s, m, V). The tracking error is the paper's e = x - x_d
(Section 3.1), taken on the *true* piston position so that sensor quantisation does not
hide or inflate it; the paper's own figures can only show the measured error, which is why
:func:`compute_run_metrics` also reports the fraction of samples within 1 mm, the paper's
stated measurement resolution (Section 4.2). The figures shared with every run (max |e|,
RMS, control effort, total variation, time in saturation, the transient window) are those of
:mod:`orchestration.results.metrics`, under the same names as in ``ehss run``; the study
adds its signed extremes, ratios and bound contact on top.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from orchestration.apps.study.define.runs import DEFAULT_T_TRANSIENT
from orchestration.apps.study.judge.oscillation import limit_cycle
from orchestration.results.metrics import (
    after_transient,
    command_metrics,
    error_metrics,
    max_abs,
    total_variation,
)

#: The paper's stated measurement resolution (Section 4.2), m.
PAPER_RESOLUTION = 1e-3

#: Width of the moving average that defines the smooth part of u in the chattering ratio, s.
CHATTER_WINDOW = 0.02

PHI_NAMES = ("phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat")

#: An estimate counts as on its projection bound within this share of its bound range.
BOUND_CONTACT = 1e-3


def chattering_ratio(t: np.ndarray, u: np.ndarray, window: float = CHATTER_WINDOW) -> float:
    """Total variation of u over that of its moving average across ``window`` seconds (-).

    Scale-free: about 1 for a smooth command, large when u switches from sample to sample.
    Used by the tuning cost so that one penalty weight works for either valve gain.
    """
    if u.size < 3:
        return 1.0
    dt = float(t[1] - t[0])
    n = max(1, int(round(window / dt)))
    if n >= u.size:
        return 1.0
    kernel = np.full(n, 1.0 / n)
    smooth = np.convolve(u, kernel, mode="valid")
    tv_smooth = total_variation(smooth)
    tv = total_variation(u[n - 1:])
    if tv_smooth <= 1e-15:
        return 1.0 if tv <= 1e-15 else float("inf")
    return tv / tv_smooth


#: The final share of a run over which :func:`late_range` measures an estimate's motion.
LATE_SHARE = 0.25


def late_range(p: np.ndarray) -> float:
    """How much an estimate still moves at the end of a run: its range (max - min) over
    the last :data:`LATE_SHARE` of the samples over its range over the whole run (-); 0
    for an estimate that settled (or never moved), near 1 for one that moves as much at
    the end as ever (an estimate that follows the excitation instead of converging)."""
    p = np.asarray(p, dtype=float)
    whole = float(np.max(p) - np.min(p))
    if whole <= 0.0:
        return 0.0
    tail = p[int((1.0 - LATE_SHARE) * p.size):]
    return float(np.max(tail) - np.min(tail)) / whole


def compute_run_metrics(
    series: Mapping[str, np.ndarray],
    *,
    u_max: float,
    t_transient: float = DEFAULT_T_TRANSIENT,
    bounds: Mapping[str, tuple[float, float]] | None = None,
) -> dict[str, float]:
    """Figures of merit of one run.

    ``series`` holds equal-length arrays: ``t`` (s), ``x`` (true position, m), ``x_ref``
    (m), ``u`` (V), and optionally ``x_meas`` (m) and ``phi1_hat`` ... ``phi4_hat``.
    ``u_max`` (V) is the command limit used for the time in saturation. Returns (SI units),
    under the names of ``ehss run`` (:mod:`orchestration.results.metrics`, one definition
    of each):

    - ``max_abs_e``, ``mean_abs_e``, ``rms_e`` over the whole run and
      ``max_abs_e_after_transient``, ``rms_e_after_transient`` for t >= ``t_transient``,
      m (:func:`~orchestration.results.metrics.error_metrics`);
    - ``control_effort`` (integral of u^2 dt, V^2 s), ``chattering`` (sum of |du|, V),
      ``u_max`` (V) and ``time_in_saturation`` (s at the rail)
      (:func:`~orchestration.results.metrics.command_metrics`);

    and the study's own figures:

    - ``min_e_after_transient``, ``max_e_after_transient``: the signed extremes after the
      transient, m (the paper's "-2.6 mm to 2.2 mm" form);
    - ``saturation_share``: ``time_in_saturation`` over the run's duration (-);
    - ``frac_within_res_after_transient``: share of samples after the transient with
      |e| <= 1 mm;
    - ``chattering_ratio``: see :func:`chattering_ratio`;
    - ``<phi>_min``, ``<phi>_max``, ``<phi>_final`` for every recorded estimate, and with
      ``bounds`` (``{phi: (min, max)}``) ``<phi>_at_bound``: the share of samples after the
      transient within :data:`BOUND_CONTACT` of its range from either projection bound;
      ``<phi>_late_range``: see :func:`late_range`;
    - ``max_abs_e_meas_after_transient``: max |x_meas - x_d| after the transient (m), the
      error the rig's own sensor shows, when ``x_meas`` is recorded;
    - the limit-cycle figures of :func:`orchestration.apps.study.judge.oscillation.limit_cycle`
      (``lc_freq`` Hz, ``lc_amp_e`` m, ``lc_amp_u`` V, ``lc_prominence``, ``lc_duty``,
      ``lc_flag``) after the transient.
    """
    t = np.asarray(series["t"], dtype=float)
    e = np.asarray(series["x"], dtype=float) - np.asarray(series["x_ref"], dtype=float)
    u = np.asarray(series["u"], dtype=float)
    if not (t.size == e.size == u.size) or t.size < 2:
        raise ValueError("series t, x, x_ref, u must have equal lengths >= 2")
    after = after_transient(t, t_transient)
    if not np.any(after):
        raise ValueError(f"t_transient={t_transient} s is beyond the run's end {t[-1]} s")
    ea = e[after]
    dt = float(t[1] - t[0])
    out: dict[str, float] = {"t_transient": float(t_transient), "t_end": float(t[-1])}
    out.update(error_metrics(t, e, t_transient))
    out.update(command_metrics(u, dt, u_max))
    duration = float(t[-1] - t[0])
    out.update({
        "min_e_after_transient": float(np.min(ea)),
        "max_e_after_transient": float(np.max(ea)),
        "saturation_share": out.get("time_in_saturation", 0.0) / duration,
        "frac_within_res_after_transient": float(np.mean(np.abs(ea) <= PAPER_RESOLUTION)),
        "chattering_ratio": chattering_ratio(t, u),
    })
    if "x_meas" in series:
        em = np.asarray(series["x_meas"], dtype=float) - np.asarray(series["x_ref"], dtype=float)
        out["max_abs_e_meas_after_transient"] = max_abs(em[after])
    for name in PHI_NAMES:
        if name in series:
            p = np.asarray(series[name], dtype=float)
            out[f"{name}_min"] = float(np.min(p))
            out[f"{name}_max"] = float(np.max(p))
            out[f"{name}_final"] = float(p[-1])
            out[f"{name}_late_range"] = late_range(p)
            if bounds and name in bounds:
                lo, hi = bounds[name]
                tol = BOUND_CONTACT * (hi - lo)
                pa = p[after]
                out[f"{name}_at_bound"] = float(np.mean((pa <= lo + tol) | (pa >= hi - tol)))
    out.update(limit_cycle(series, t_transient))
    return out
