"""Weighted least squares over the experiments' re-runs, and what the data determine.

The residual of signal s at sample i is r = (y_sim - y_meas) / sigma_s, with sigma_s the
noise level of the measured signal estimated from the data themselves (the scatter of its
second differences: for white noise of variance sigma^2 the second difference has
variance 6 sigma^2), so x [m] and the pressures [Pa] enter on a common scale.
``scipy.optimize.least_squares`` (trust region reflective, bounds from the variable table)
minimises sum r^2 over the scaled coordinates theta of :mod:`.parameters`; its Jacobian
comes from forward differences of whole closed-loop runs.

At the optimum the covariance of the estimate is C = s^2 (J^T J)^-1 with J the Jacobian of
the residuals and s^2 = sum r^2 / (m - n) the residual variance (m residuals, n
parameters); the standard errors are sqrt(diag C) mapped to physical units. A parameter
whose relative standard error exceeds :data:`MAX_RELATIVE_STD`, or whose correlation with
another exceeds :data:`MAX_CORRELATION` in magnitude, is reported as not determined by the
data.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from orchestration.apps.fit.experiment import ClosedLoop, Experiment
from orchestration.apps.fit.parameters import FitParameter, theta_vector, values_of

#: A relative standard error above this marks a parameter as not determined.
MAX_RELATIVE_STD = 0.5
#: A correlation above this (in magnitude) marks both parameters as not determined.
MAX_CORRELATION = 0.95
#: Residual (in noise standard deviations) of every sample of a failed run.
FAILED_RESIDUAL = 1.0e3
#: Forward-difference step in scaled coordinates (a 1e-4 relative change).
DIFF_STEP = 1.0e-4


def noise_level(y: np.ndarray) -> float:
    """The noise standard deviation of a sampled signal [its unit], from the scatter of its
    second differences (at least 1e-12 of its range, so a noise-free signal still has a
    weight)."""
    d2 = np.diff(y, 2)
    sigma = float(np.sqrt(np.mean(d2 ** 2) / 6.0)) if d2.size else 0.0
    span = float(np.ptp(y)) if y.size else 0.0
    return max(sigma, 1e-12 * max(span, abs(float(np.max(np.abs(y)))) if y.size else 1.0),
               1e-300)


@dataclass
class FitOutcome:
    """The result of :func:`fit`: values and their statistics (physical units)."""

    parameters: list[FitParameter]
    values: dict[str, float]
    std: dict[str, float]
    correlation: dict[str, dict[str, float]]
    determined: dict[str, bool]
    rms: list[dict[str, float]]
    rms_initial: list[dict[str, float]]
    sigma: list[dict[str, float]]
    simulations: int
    wall_time: float
    cost: float
    message: str
    simulated: list[dict[str, np.ndarray]] = field(default_factory=list)


def residuals_of(experiments: Sequence[Experiment], sims: Sequence[dict | None],
                 sigma: Sequence[dict[str, float]]) -> np.ndarray:
    """Every experiment's weighted residuals, one vector."""
    parts = []
    for exp, sim, sig in zip(experiments, sims, sigma, strict=True):
        for name in exp.data.fitted:
            meas = exp.data.signals[name]
            if sim is None:
                parts.append(np.full(meas.size, FAILED_RESIDUAL))
            else:
                parts.append((sim[name] - meas) / sig[name])
    return np.concatenate(parts)


def rms_of(experiment: Experiment, sim: dict[str, np.ndarray] | None) -> dict[str, float]:
    """RMS of simulated minus measured, per measured signal (``u`` included) [unit]."""
    if sim is None:
        return {name: math.inf for name in experiment.data.signals if name != "F_ext"}
    return {name: float(np.sqrt(np.mean((sim[name] - meas) ** 2)))
            for name, meas in experiment.data.signals.items() if name in sim}


def fit(experiments: Sequence[Experiment], params: Sequence[FitParameter],
        loop: ClosedLoop, progress: Callable[[int, float], None] | None = None,
        max_simulations: int = 400) -> FitOutcome:
    """Fit ``params`` to ``experiments`` (re-run on ``loop``); ``progress(simulations,
    cost)`` is called after each evaluation."""
    started = time.perf_counter()
    sigma = [{name: noise_level(exp.data.signals[name]) for name in exp.data.fitted}
             for exp in experiments]

    def run_all(theta: np.ndarray) -> list[dict | None]:
        values = values_of(params, theta)
        return [loop.run(exp, values) for exp in experiments]

    def fun(theta: np.ndarray) -> np.ndarray:
        r = residuals_of(experiments, run_all(theta), sigma)
        if progress is not None:
            progress(loop.simulations, 0.5 * float(r @ r))
        return r

    theta0 = theta_vector(params, {p.name: p.initial for p in params})
    lo, hi = zip(*(p.theta_bounds() for p in params), strict=True)
    initial_sims = run_all(theta0)
    rms_initial = [rms_of(e, s) for e, s in zip(experiments, initial_sims, strict=True)]
    res = least_squares(fun, theta0, bounds=(np.array(lo), np.array(hi)), method="trf",
                        diff_step=DIFF_STEP, x_scale="jac", xtol=1e-10, ftol=1e-10,
                        gtol=1e-10, max_nfev=max_simulations // max(1, len(experiments)))
    values = values_of(params, res.x)
    final = run_all(res.x)
    std, corr = _covariance(params, res.x, res.jac, res.fun)
    determined = {}
    for p in params:
        rel = std[p.name] / abs(values[p.name]) if values[p.name] != 0 else math.inf
        strong = any(abs(c) > MAX_CORRELATION for q, c in corr[p.name].items() if q != p.name)
        determined[p.name] = bool(rel <= MAX_RELATIVE_STD and not strong)
    return FitOutcome(
        parameters=list(params), values=values, std=std, correlation=corr,
        determined=determined,
        rms=[rms_of(e, s) for e, s in zip(experiments, final, strict=True)],
        rms_initial=rms_initial, sigma=sigma, simulations=loop.simulations,
        wall_time=time.perf_counter() - started, cost=float(res.cost), message=res.message,
        simulated=[s or {} for s in final])


def _covariance(params: Sequence[FitParameter], theta: np.ndarray, jac: np.ndarray,
                r: np.ndarray) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
    """Standard errors [physical units] and the correlation matrix from J^T J and the
    residual variance; a direction the data do not see gets an infinite error."""
    m, n = jac.shape
    s2 = float(r @ r) / max(m - n, 1)
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    keep = sv > sv[0] * 1e-10 if sv.size and sv[0] > 0 else np.zeros(n, bool)
    inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0) ** 2, 0.0)
    cov_theta = (vt.T * inv) @ vt * s2
    d = np.array([p.derivative(float(t)) for p, t in zip(params, theta, strict=True)])
    cov = cov_theta * np.outer(d, d)
    var = np.diag(cov).copy()
    unseen = np.abs(vt[~keep]).sum(axis=0) > 1e-6 if (~keep).any() else np.zeros(n, bool)
    var[unseen] = math.inf
    std = {p.name: float(math.sqrt(v)) if v >= 0 else math.inf
           for p, v in zip(params, var, strict=True)}
    corr: dict[str, dict[str, float]] = {}
    for i, p in enumerate(params):
        corr[p.name] = {}
        for j, q in enumerate(params):
            if not (math.isfinite(var[i]) and math.isfinite(var[j])) or var[i] * var[j] <= 0:
                c = 1.0 if i == j else math.nan
            else:
                c = float(cov[i, j] / math.sqrt(var[i] * var[j]))
            corr[p.name][q.name] = c
    return std, corr
