"""Tracking metrics and acceptance criteria computed from a run's results frame.

Conventions: e = x - x_d (the paper's sign, the controller's output ``e``), m; the command
u, V, is a zero-order hold over each step, so its integrals are exact sums over rows
0 .. n - 1 times the step h.
"""

from __future__ import annotations

import math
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


def compute_metrics(frame: pd.DataFrame, step: float, transient_time: float = 1.0,
                    u_max: float | None = None) -> dict[str, Any]:
    """The issue's metrics of one run.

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
        out["max_abs_e"] = float(np.max(np.abs(e)))
        out["mean_abs_e"] = float(np.mean(np.abs(e)))
        out["rms_e"] = float(math.sqrt(np.mean(e * e)))
        late = np.abs(e[t >= transient_time])
        out["max_abs_e_after_transient"] = float(late.max()) if late.size else None
    if COMMAND in frame:
        u = frame[COMMAND].to_numpy()
        held = u[:-1] if len(u) > 1 else u
        out["control_effort"] = float(np.sum(held * held) * step)
        out["chattering"] = float(np.sum(np.abs(np.diff(u))))
        if u_max is not None and u_max > 0:
            out["u_max"] = float(u_max)
            out["time_in_saturation"] = float(np.count_nonzero(
                np.abs(held) >= u_max * (1.0 - 1e-9)) * step)
    for name in ESTIMATES:
        col = f"controller.{name}"
        if col in frame:
            out[f"final_{name}"] = float(frame[col].iloc[-1])
    return out


def check_acceptance(frame: pd.DataFrame, metrics: dict[str, Any],
                     rules: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Evaluate acceptance rules; each result has name, passed, value and the rule.

    A ``signal`` rule looks at the column over after <= t <= before: ``max_abs`` bounds
    max |signal|, ``min``/``max`` bound every sample. A ``metric`` rule bounds a value of
    ``metrics``. A missing column or metric fails the rule with an explanation.
    """
    results = []
    t = frame["time"].to_numpy() if len(frame) else np.zeros(0)
    for i, rule in enumerate(rules):
        name = rule.get("name") or rule.get("signal") or rule.get("metric") or f"rule {i}"
        res: dict[str, Any] = {"name": name, "rule": {k: v for k, v in rule.items()
                                                      if k != "name"}}
        if "signal" in rule:
            col = rule["signal"]
            if col not in frame:
                res.update(passed=False, value=None, detail=f"no recorded signal {col!r}")
                results.append(res)
                continue
            lo, hi = rule.get("after", 0.0), rule.get("before", math.inf)
            values = frame[col].to_numpy()[(t >= lo) & (t <= hi)]
            if values.size == 0:
                res.update(passed=False, value=None, detail="no samples in the time window")
                results.append(res)
                continue
            checks, shown = [], {}
            if "max_abs" in rule:
                peak = float(np.max(np.abs(values)))
                checks.append(peak <= rule["max_abs"])
                shown["max_abs"] = peak
            if "min" in rule:
                low = float(np.min(values))
                checks.append(low >= rule["min"])
                shown["min"] = low
            if "max" in rule:
                high = float(np.max(values))
                checks.append(high <= rule["max"])
                shown["max"] = high
            res.update(passed=bool(all(checks)) and len(frame) > 0, value=shown)
        else:
            key = rule["metric"]
            value = metrics.get(key)
            if value is None:
                res.update(passed=False, value=None, detail=f"no metric {key!r}")
                results.append(res)
                continue
            ok = (value >= rule.get("min", -math.inf)) and (value <= rule.get("max", math.inf))
            if "max_abs" in rule:
                ok = ok and abs(value) <= rule["max_abs"]
            res.update(passed=bool(ok), value=value)
        results.append(res)
    return results
