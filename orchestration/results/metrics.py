"""Tracking metrics of a run, computed from its results frame, and their definitions.

Conventions: e = x - x_d (the paper's sign, the controller's output ``e``), m; the command
u, V, is a zero-order hold over each step, so its integrals are exact sums over rows
0 .. n - 1 times the step h. The functions :func:`max_abs`, :func:`rms`,
:func:`control_effort` and :func:`total_variation` are the one definition of each figure;
:func:`compute_metrics` (``ehss run``, ``compare``, sweeps) and the paper study's figures
(:mod:`orchestration.apps.study.run_metrics`) are both built from them.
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


def metric_names(columns: Collection[str]) -> set[str]:
    """The metrics :func:`compute_metrics` gives for a frame of ``columns`` with at least
    one row (those an acceptance rule may name)."""
    names = {"rows", "t_end", "transient_time"}
    if ERROR in columns or ("plant.x" in columns and "controller.x_ref" in columns):
        names |= {"max_abs_e", "mean_abs_e", "rms_e", "max_abs_e_after_transient"}
    if COMMAND in columns:
        names |= {"control_effort", "chattering", "u_max", "time_in_saturation"}
    return names | {f"final_{name}" for name in ESTIMATES if f"controller.{name}" in columns}


def compute_metrics(frame: pd.DataFrame, step: float, transient_time: float = 1.0,
                    u_max: float | None = None) -> dict[str, Any]:
    """The metrics of one run.

    Returns max_abs_e, mean_abs_e, rms_e (m), max_abs_e_after_transient (m, over
    t >= ``transient_time``), control_effort = integral of u^2 dt (V^2 s),
    chattering = sum |u_k+1 - u_k| (V), time_in_saturation (s with |u| >= u_max), and
    final_<estimate> for every recorded controller estimate.
    """
    t = frame["time"].to_numpy()
    out: dict[str, Any] = {"rows": len(frame), "t_end": float(t[-1]) if len(t) else 0.0,
                           "transient_time": transient_time}
    if len(frame) == 0:
        return out
    if ERROR in frame or ("plant.x" in frame and "controller.x_ref" in frame):
        e = tracking_error(frame)
        out["max_abs_e"] = max_abs(e)
        out["mean_abs_e"] = float(np.mean(np.abs(e)))
        out["rms_e"] = rms(e)
        late = np.abs(e[t >= transient_time])
        out["max_abs_e_after_transient"] = float(late.max()) if late.size else None
    if COMMAND in frame:
        u = frame[COMMAND].to_numpy()
        held = u[:-1] if len(u) > 1 else u
        out["control_effort"] = control_effort(u, step)
        out["chattering"] = total_variation(u)
        if u_max is not None and u_max > 0:
            out["u_max"] = float(u_max)
            out["time_in_saturation"] = float(np.count_nonzero(
                np.abs(held) >= u_max * (1.0 - 1e-9)) * step)
    for name in ESTIMATES:
        col = f"controller.{name}"
        if col in frame:
            out[f"final_{name}"] = float(frame[col].iloc[-1])
    return out
