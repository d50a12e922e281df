"""Weighted least squares over the experiments' re-runs, and what the data determine.

The residual of signal s at sample i is r = (y_sim - y_meas) / sigma_s, with sigma_s the
noise level of the measured signal estimated from the data themselves (the scatter of its
second differences: for white noise of variance sigma^2 the second difference has
variance 6 sigma^2), so x [m] and the pressures [Pa] enter on a common scale.
``scipy.optimize.least_squares`` (its ``dogbox`` method, bounds from the variable table)
minimises sum r^2 over the scaled coordinates theta of :mod:`.parameters`; its Jacobian J
comes from forward differences of whole closed-loop runs, one simulation per parameter, a
step of :data:`DIFF_STEP` (relative): the closed loop's cost is rough on a scale of
1e-4 (stick-slip of the friction near v = 0), so a smaller step sees the roughness
rather than the slope.

**Standard errors.** The rig's controller reacted to noisy measurements, the re-run's to
noise-free ones, so the residual at the optimum is not white: sensor noise propagated
through the loop moves the piston a little, and slowly. The textbook covariance
s^2 (J^T J)^-1 assumes white residuals and would claim errors several times too small.
Instead the noise is drawn again: :data:`NOISE_DRAWS` runs of the fitted model with the
scenario's controller and sensors of the measured noise levels (sigma_s, new seeds) give
the difference d_k between what such a rig measures and the noise-free re-run, and the
fit's linearised answer to it, dtheta_k = J^+ d_k / sigma (J^+ the pseudo-inverse). Their
sample covariance, mapped to physical units, gives the standard errors and the
correlation matrix. A parameter whose relative standard error exceeds
:data:`MAX_RELATIVE_STD`, whose correlation with another exceeds :data:`MAX_CORRELATION`
in magnitude, or that moves along a direction J does not see, is reported as not
determined by the data.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from orchestration.apps.fit.experiment import ClosedLoop, Experiment
from orchestration.apps.fit.parameters import FitParameter, theta_vector, values_of
from orchestration.progress import Progress

#: A relative standard error above this marks a parameter as not determined.
MAX_RELATIVE_STD = 0.5
#: A correlation above this (in magnitude) marks both parameters as not determined.
MAX_CORRELATION = 0.95
#: Residual (in noise standard deviations) of every sample of a failed run.
FAILED_RESIDUAL = 1.0e3
#: Forward-difference step in scaled coordinates (a 1 % relative change).
DIFF_STEP = 1.0e-2
#: Noise draws behind the standard errors (one simulation per experiment each), and the
#: first of their sensor seeds (far from the small seeds a user's own data may have used).
NOISE_DRAWS = 30
FIRST_NOISE_SEED = 1_000_001
#: Singular values of J below this fraction of the largest are directions J does not see.
RANK_TOLERANCE = 1.0e-8
#: Sensor parameter of the plant for the noise of each fitted signal.
NOISE_PARAMETER = {"x": "x_noise", "p1": "p_noise", "p2": "p_noise"}


def noise_level(y: np.ndarray) -> float:
    """The noise standard deviation of a sampled signal [its unit], from the scatter of its
    second differences (at least 1e-12 of its magnitude, so a noise-free signal still has
    a weight)."""
    d2 = np.diff(y, 2)
    sigma = float(np.sqrt(np.mean(d2 ** 2) / 6.0)) if d2.size else 0.0
    magnitude = float(np.max(np.abs(y))) if y.size else 1.0
    return max(sigma, 1e-12 * magnitude, 1e-300)


@dataclass
class FitOutcome:
    """The result of :func:`fit`: values and their statistics (physical units); per
    experiment the RMS of simulated minus measured before and after the fit, the noise
    levels, and the simulated signals at the fitted values."""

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
    """Every experiment's weighted residuals, one vector (signal by signal)."""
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
        loop: ClosedLoop, progress: Progress | None = None,
        max_evaluations: int = 200, noise_draws: int = NOISE_DRAWS) -> FitOutcome:
    """Fit ``params`` to ``experiments`` (re-run on ``loop``), showing the simulations on
    ``progress``. ``max_evaluations`` bounds the optimiser's evaluations of the residuals
    (each one simulation per experiment; the Jacobian's are not counted)."""
    started = time.perf_counter()
    sigma = [{name: noise_level(exp.data.signals[name]) for name in exp.data.fitted}
             for exp in experiments]

    def run_all(theta: np.ndarray) -> list[dict | None]:
        values = values_of(params, theta)
        return [loop.run(exp, values) for exp in experiments]

    def fun(theta: np.ndarray) -> np.ndarray:
        r = residuals_of(experiments, run_all(theta), sigma)
        if progress is not None:  # the total: one more iteration, then the noise draws
            progress.set_total(loop.simulations + per_iteration + noise_runs)
            progress.update(loop.simulations - progress.n)
            progress.set_postfix(f"cost {0.5 * float(r @ r):.6g}")
        return r

    per_iteration = len(experiments) * (len(params) + 1)
    noise_runs = len(experiments) * noise_draws
    if progress is not None:
        progress.set_stage("least squares")
    theta0 = theta_vector(params, {p.name: p.initial for p in params})
    lo, hi = zip(*(p.theta_bounds() for p in params), strict=True)
    initial_sims = run_all(theta0)
    rms_initial = [rms_of(e, s) for e, s in zip(experiments, initial_sims, strict=True)]
    res = least_squares(fun, theta0, bounds=(np.array(lo), np.array(hi)), method="dogbox",
                        diff_step=DIFF_STEP, x_scale="jac", xtol=1e-8, ftol=1e-8,
                        gtol=1e-8, max_nfev=max_evaluations)
    values = values_of(params, res.x)
    final = run_all(res.x)
    if progress is not None:
        progress.set_stage("noise draws")
        progress.set_total(loop.simulations + len(experiments) * noise_draws)
    draws = noise_responses(experiments, loop, values, final, sigma, noise_draws, progress)
    std, corr, seen = covariance(params, res.x, res.jac, draws)
    determined = {}
    for i, p in enumerate(params):
        rel = std[p.name] / abs(values[p.name]) if values[p.name] != 0 else math.inf
        strong = any(abs(c) > MAX_CORRELATION for q, c in corr[p.name].items()
                     if q != p.name and math.isfinite(c))
        determined[p.name] = bool(seen[i] and rel <= MAX_RELATIVE_STD and not strong)
    return FitOutcome(
        parameters=list(params), values=values, std=std, correlation=corr,
        determined=determined,
        rms=[rms_of(e, s) for e, s in zip(experiments, final, strict=True)],
        rms_initial=rms_initial, sigma=sigma, simulations=loop.simulations,
        wall_time=time.perf_counter() - started, cost=float(res.cost), message=res.message,
        simulated=[s or {} for s in final])


def noise_responses(experiments: Sequence[Experiment], loop: ClosedLoop,
                    values: dict[str, float], clean: Sequence[dict | None],
                    sigma: Sequence[dict[str, float]], draws: int,
                    progress: Progress | None = None) -> np.ndarray:
    """``draws`` x m: per draw, the weighted difference (measured by noisy sensors minus
    the noise-free re-run) of every residual, at the fitted ``values``; the sensors have
    the noise levels ``sigma`` estimated from the data, and ``draws`` seeds from
    :data:`FIRST_NOISE_SEED` on."""
    out = []
    for seed in range(FIRST_NOISE_SEED, FIRST_NOISE_SEED + draws):
        parts = []
        for exp, sim, sig in zip(experiments, clean, sigma, strict=True):
            sensors: dict[str, float] = {"seed": seed}
            for name, parameter in NOISE_PARAMETER.items():
                if name in sig:  # p1 and p2 share p_noise: the larger level of the two
                    sensors[parameter] = max(sensors.get(parameter, 0.0), sig[name])
            noisy = loop.run(exp, values, sensors) if sim is not None else None
            if progress is not None:
                progress.update(loop.simulations - progress.n)
            for name in exp.data.fitted:
                if noisy is None or sim is None:
                    parts.append(np.zeros(exp.data.signals[name].size))
                else:
                    parts.append((noisy[name] - sim[name]) / sig[name])
        out.append(np.concatenate(parts))
    return np.array(out)


def covariance(params: Sequence[FitParameter], theta: np.ndarray, jac: np.ndarray,
               draws: np.ndarray
               ) -> tuple[dict[str, float], dict[str, dict[str, float]], np.ndarray]:
    """Standard errors [physical units], the correlation matrix and, per parameter,
    whether J sees it, from the linearised responses J^+ d_k of the fit to the noise
    draws ``draws`` (rows d_k); a parameter on a direction J does not see gets an
    infinite standard error."""
    n = jac.shape[1]
    u, sv, vt = np.linalg.svd(jac, full_matrices=False)
    keep = sv > sv[0] * RANK_TOLERANCE if sv.size and sv[0] > 0 else np.zeros(n, bool)
    pinv = (vt[keep].T / sv[keep]) @ u[:, keep].T  # J^+ on the directions J sees
    shifts = draws @ pinv.T  # draws x n, in scaled coordinates
    cov_theta = np.cov(shifts, rowvar=False).reshape(n, n) if len(draws) > 1 else \
        np.full((n, n), math.inf)
    d = np.array([p.derivative(float(t)) for p, t in zip(params, theta, strict=True)])
    cov = cov_theta * np.outer(d, d)
    var = np.diag(cov).copy()
    seen = ~(np.abs(vt[~keep]).max(axis=0) > 1e-3) if (~keep).any() else np.ones(n, bool)
    var[~seen] = math.inf
    std = {p.name: float(math.sqrt(v)) if v >= 0 else math.inf
           for p, v in zip(params, var, strict=True)}
    corr: dict[str, dict[str, float]] = {}
    for i, p in enumerate(params):
        corr[p.name] = {}
        for j, q in enumerate(params):
            if i == j:
                c = 1.0
            elif not (math.isfinite(var[i]) and math.isfinite(var[j])) or var[i] * var[j] <= 0:
                c = math.nan
            else:
                c = float(cov[i, j] / math.sqrt(var[i] * var[j]))
            corr[p.name][q.name] = c
    return std, corr, seen
