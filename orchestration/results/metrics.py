"""Tracking metrics of a run, computed from its results frame, and their definitions.

Conventions: e = x - x_d (the paper's sign, the controller's output ``e``), m; the command
u, V, is a zero-order hold over each step, so its integrals are exact sums over rows
0 .. n - 1 times the step h. The functions :func:`max_abs`, :func:`rms`,
:func:`control_effort`, :func:`total_variation`, :func:`time_in_saturation` and the
transient window :func:`after_transient` are the one definition of each figure;
:func:`error_metrics` and :func:`command_metrics` name them, and both :func:`compute_metrics`
(``ehss run``, ``compare``, sweeps) and the paper study's figures
(:mod:`orchestration.apps.study.judge.metrics`) report them under those names.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import Any

import numpy as np
import pandas as pd

ERROR = "controller.e"
COMMAND = "controller.u"
ESTIMATES = ("phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat")


#: How people read each metric: its unit, and the factor from its SI value (e in mm).
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    **{name: ("mm", 1e3) for name in ("max_abs_e", "mean_abs_e", "rms_e",
                                      "max_abs_e_after_transient", "rms_e_after_transient")},
    "control_effort": ("V^2 s", 1.0), "chattering": ("V", 1.0), "u_max": ("V", 1.0),
    "time_in_saturation": ("s", 1.0), "t_end": ("s", 1.0), "transient_time": ("s", 1.0),
    "final_phi1_hat": ("V/m", 1.0), "final_phi2_hat": ("V s/m", 1.0),
    "final_phi3_hat": ("V s^2/m", 1.0), "final_phi4_hat": ("V s^3/m", 1.0),
}

#: Metrics that only some laws of the controller registry produce: metric -> those laws.
#: The final estimates belong to the law that adapts them (ASMC); SMC holds them at
#: phi*_0 and PID has none, so their values there say nothing of the run.
LAW_METRICS: dict[str, tuple[str, ...]] = {f"final_{name}": ("asmc",) for name in ESTIMATES}


def display_unit(metric: str) -> tuple[str, float]:
    """(unit, factor from SI) a metric is shown in; ("", 1.0) for one without a unit."""
    return DISPLAY_UNITS.get(metric, ("", 1.0))


def applies_to(metric: str, law: str) -> bool:
    """Whether ``metric`` says something of a run of the law ``law``
    (:data:`LAW_METRICS`; every other metric applies to every law)."""
    return law in LAW_METRICS.get(metric, (law,))


def tracking_error(frame: pd.DataFrame) -> np.ndarray:
    """e, m: the controller's ``e`` if recorded, else plant.x - controller.x_ref."""
    if ERROR in frame:
        return frame[ERROR].to_numpy()
    return (frame["plant.x"] - frame["controller.x_ref"]).to_numpy()


def max_abs(e: np.ndarray) -> float:
    """max |e| over the samples."""
    return float(np.max(np.abs(e)))


def rms(e: np.ndarray) -> float:
    """sqrt(mean(e^2)) over the samples."""
    return float(math.sqrt(np.mean(e * e)))


def control_effort(u: np.ndarray, step: float) -> float:
    """integral of u^2 dt of the zero-order hold u (rows 0 .. n - 1, step ``step`` s),
    V^2 s."""
    held = u[:-1] if len(u) > 1 else u
    return float(np.sum(held * held) * step)


def total_variation(u: np.ndarray) -> float:
    """sum |u_k+1 - u_k| over the run (V): the chattering measure."""
    return float(np.sum(np.abs(np.diff(u)))) if u.size > 1 else 0.0


#: Share of u_max within which |u| counts as at the rail: the top code of a D/A of 11 bits
#: or more, u_max (1 - 2^(1 - bits)), is inside it (the D/A grid never reaches +u_max).
SATURATION_TOLERANCE = 1e-3

#: Rounding allowance of the transient window's start, s.
WINDOW_TOLERANCE = 1e-12


def after_transient(t: np.ndarray, transient_time: float) -> np.ndarray:
    """Mask of the samples with t >= ``transient_time`` (s, within :data:`WINDOW_TOLERANCE`)."""
    return t >= transient_time - WINDOW_TOLERANCE


def time_in_saturation(u: np.ndarray, u_max: float, step: float) -> float:
    """Time with |u| >= (1 - :data:`SATURATION_TOLERANCE`) u_max of the zero-order hold u
    (rows 0 .. n - 1, step ``step`` s), s."""
    held = u[:-1] if len(u) > 1 else u
    return float(np.count_nonzero(np.abs(held) >= u_max * (1.0 - SATURATION_TOLERANCE))
                 * step)


def error_metrics(t: np.ndarray, e: np.ndarray, transient_time: float) -> dict[str, float]:
    """max_abs_e, mean_abs_e, rms_e over the run and max_abs_e_after_transient,
    rms_e_after_transient over t >= ``transient_time`` (m; None when no sample is that
    late) of the error ``e`` (m) sampled at ``t`` (s)."""
    late = e[after_transient(t, transient_time)]
    return {
        "max_abs_e": max_abs(e),
        "mean_abs_e": float(np.mean(np.abs(e))),
        "rms_e": rms(e),
        "max_abs_e_after_transient": max_abs(late) if late.size else None,
        "rms_e_after_transient": rms(late) if late.size else None,
    }


def command_metrics(u: np.ndarray, step: float, u_max: float | None) -> dict[str, float]:
    """control_effort (V^2 s), chattering (V) and, with ``u_max`` > 0, u_max (V) and
    :func:`time_in_saturation` (s) of the command ``u`` (V) held over steps of ``step`` s."""
    out = {"control_effort": control_effort(u, step), "chattering": total_variation(u)}
    if u_max is not None and u_max > 0:
        out["u_max"] = float(u_max)
        out["time_in_saturation"] = time_in_saturation(u, u_max, step)
    return out


def metric_names(columns: Collection[str]) -> set[str]:
    """The metrics :func:`compute_metrics` gives for a frame of ``columns`` with at least
    one row (those an acceptance rule may name)."""
    names = {"rows", "t_end", "transient_time"}
    if ERROR in columns or ("plant.x" in columns and "controller.x_ref" in columns):
        names |= {"max_abs_e", "mean_abs_e", "rms_e", "max_abs_e_after_transient",
                  "rms_e_after_transient"}
    if COMMAND in columns:
        names |= {"control_effort", "chattering", "u_max", "time_in_saturation"}
    return names | {f"final_{name}" for name in ESTIMATES if f"controller.{name}" in columns}


def compute_metrics(frame: pd.DataFrame, step: float, transient_time: float = 1.0,
                    u_max: float | None = None) -> dict[str, Any]:
    """The metrics of one run.

    Returns max_abs_e, mean_abs_e, rms_e (m), max_abs_e_after_transient,
    rms_e_after_transient (m, over t >= ``transient_time``; :func:`error_metrics`),
    control_effort = integral of u^2 dt (V^2 s), chattering = sum |u_k+1 - u_k| (V),
    time_in_saturation (s at the rail; :func:`command_metrics`), and final_<estimate> for
    every recorded controller estimate.
    """
    t = frame["time"].to_numpy()
    out: dict[str, Any] = {"rows": len(frame), "t_end": float(t[-1]) if len(t) else 0.0,
                           "transient_time": transient_time}
    if len(frame) == 0:
        return out
    if ERROR in frame or ("plant.x" in frame and "controller.x_ref" in frame):
        out.update(error_metrics(t, tracking_error(frame), transient_time))
    if COMMAND in frame:
        out.update(command_metrics(frame[COMMAND].to_numpy(), step, u_max))
    for name in ESTIMATES:
        col = f"controller.{name}"
        if col in frame:
            out[f"final_{name}"] = float(frame[col].iloc[-1])
    return out
