"""Sample generation for sweeps, and the stable run ids derived from a run's values.

The random variables are drawn on the unit hypercube, by plain Monte Carlo
(``numpy.random.default_rng(seed)``) or by a Latin hypercube (``scipy.stats.qmc``), then
mapped through each variable's truncated inverse CDF: for bounds [lo, hi] and a unit draw u,
value = F^-1(F(lo) + u (F(hi) - F(lo))). A Latin hypercube therefore stays stratified in
every marginal even when the distribution is truncated.

A run id is the first 16 hex digits of the SHA-256 of the canonical JSON of the run's
controller and parameter values (sorted keys, floats in their shortest round-trip form), so
the same values always give the same id, whichever machine or process computes it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from orchestration.apps.sweep.spec import GridValue, RandomVariable, SweepSpec

RUN_ID_LENGTH = 16


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a controller and the parameter overrides of the base scenario.

    ``sample`` numbers the random draw (shared by every grid point and controller: common
    random numbers), ``point`` the grid point; both start at 0.
    """

    run_id: str
    controller: str | None
    overrides: tuple[tuple[str, GridValue], ...]
    sample: int
    point: int

    @property
    def parameters(self) -> dict[str, GridValue]:
        """The overrides as a dict, in the sweep file's order."""
        return dict(self.overrides)


def run_id_for(controller: str | None, parameters: dict[str, Any]) -> str:
    """Stable id of a run: a hash of its controller and parameter values (not of its order)."""
    canonical = json.dumps({"controller": controller, "parameters": parameters},
                           sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()[:RUN_ID_LENGTH]


def _frozen(rv: RandomVariable) -> Any:
    """The scipy frozen distribution of ``rv`` (before truncation)."""
    from scipy import stats  # here: a worker unpickling a RunSpec needs no scipy

    if rv.distribution == "normal":
        return stats.norm(loc=rv.a, scale=rv.b)
    return stats.lognorm(s=rv.b, scale=rv.a)


def _cdf_bounds(rv: RandomVariable) -> tuple[float, float]:
    """(F(lower), F(upper)) of a normal or lognormal ``rv`` before truncation."""
    dist = _frozen(rv)
    return (dist.cdf(rv.lower) if math.isfinite(rv.lower) else 0.0,
            dist.cdf(rv.upper) if math.isfinite(rv.upper) else 1.0)


def has_mass(rv: RandomVariable) -> bool:
    """Whether ``rv`` can be drawn: its distribution has probability mass (in double
    precision) between its bounds (the sweep file's check, sweep/spec.py)."""
    if rv.distribution == "uniform":
        return rv.upper > rv.lower
    f_lo, f_hi = _cdf_bounds(rv)
    return bool(f_hi > f_lo)


def transform_unit(rv: RandomVariable, unit: np.ndarray) -> np.ndarray:
    """Map unit draws in [0, 1) to values of ``rv`` truncated to [rv.lower, rv.upper]."""
    if rv.distribution == "uniform":
        values = rv.lower + unit * (rv.upper - rv.lower)
    else:
        if not has_mass(rv):
            raise ValueError(f"{rv.name}: the bounds leave no probability mass")
        f_lo, f_hi = _cdf_bounds(rv)
        values = _frozen(rv).ppf(f_lo + unit * (f_hi - f_lo))
    return np.clip(values, rv.lower, rv.upper)


def unit_draws(spec: SweepSpec) -> np.ndarray:
    """The (samples x random variables) matrix of unit draws, reproducible from the seed."""
    d = len(spec.random)
    if d == 0:
        return np.empty((spec.samples, 0))
    rng = np.random.default_rng(spec.seed)
    if spec.sampling == "latin_hypercube":
        from scipy.stats import qmc

        return qmc.LatinHypercube(d, rng=rng).random(spec.samples)
    return rng.random((spec.samples, d))


def draw_samples(spec: SweepSpec) -> list[dict[str, float]]:
    """The random variables' values for each sample, as plain Python floats."""
    unit = unit_draws(spec)
    columns = [transform_unit(rv, unit[:, j]) for j, rv in enumerate(spec.random)]
    return [{rv.name: float(col[i]) for rv, col in zip(spec.random, columns, strict=True)}
            for i in range(spec.samples)]


def generate_runs(spec: SweepSpec) -> list[RunSpec]:
    """Every run of the sweep: samples x grid points x controllers, in that nesting order.

    Raises ``ValueError`` if two runs would share an id (identical values).
    """
    draws = draw_samples(spec)
    grid_names = [a.name for a in spec.grid]
    points = list(itertools.product(*(a.values for a in spec.grid)))
    controllers: tuple[str | None, ...] = spec.controllers or (None,)
    runs: list[RunSpec] = []
    seen: set[str] = set()
    for sample, drawn in enumerate(draws):
        for point, grid_values in enumerate(points):
            params: dict[str, GridValue] = dict(zip(grid_names, grid_values, strict=True))
            params.update(drawn)
            for controller in controllers:
                rid = run_id_for(controller, params)
                if rid in seen:
                    raise ValueError(f"two runs share the values {params} ({controller})")
                seen.add(rid)
                runs.append(RunSpec(rid, controller, tuple(params.items()), sample, point))
    return runs
