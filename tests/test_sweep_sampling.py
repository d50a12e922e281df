"""Sample generation: grids, truncated distributions, Latin hypercube, stable run ids."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from orchestration.apps.sweep.sampling import generate_runs, run_id_for, transform_unit
from orchestration.apps.sweep.spec import GridAxis, RandomVariable, SweepSpec


def make_spec(random: tuple[RandomVariable, ...] = (), grid: tuple[GridAxis, ...] = (),
              samples: int = 1, seed: int = 1, sampling: str = "random",
              controllers: tuple[str, ...] = ("asmc", "smc")) -> SweepSpec:
    return SweepSpec(source=Path("s.toml"), name="t", description="", scenario=Path("b.toml"),
                     controllers=controllers, grid=grid, random=random, samples=samples,
                     seed=seed, sampling=sampling)


NORMAL = RandomVariable("plant.parameters.m", "normal", 4.0, 0.4, 3.5, 5.0)
LOGNORMAL = RandomVariable("plant.parameters.Ci", "lognormal", 5e-13, 0.8, 0.0, 1e-12)
UNIFORM = RandomVariable("plant.parameters.beta_e", "uniform", 6e8, 1e9, 6e8, 1e9)


def test_grid_is_the_full_product_times_controllers() -> None:
    spec = make_spec(grid=(GridAxis("a", (1, 2, 3)), GridAxis("b", ("x", "y"))))
    runs = generate_runs(spec)
    assert len(runs) == spec.run_count == 3 * 2 * 2
    combos = {(r.parameters["a"], r.parameters["b"], r.controller) for r in runs}
    assert len(combos) == 12
    assert len({r.run_id for r in runs}) == 12


def test_controllers_share_the_same_draws() -> None:
    runs = generate_runs(make_spec(random=(NORMAL, UNIFORM), samples=5))
    by_sample: dict[int, list[dict]] = {}
    for r in runs:
        by_sample.setdefault(r.sample, []).append(r.parameters)
    assert len(by_sample) == 5
    for params in by_sample.values():
        assert params[0] == params[1]


@pytest.mark.parametrize("sampling", ["random", "latin_hypercube"])
def test_same_seed_same_runs_other_seed_other_runs(sampling: str) -> None:
    spec = make_spec(random=(NORMAL, LOGNORMAL), samples=6, sampling=sampling, seed=3)
    first, again = generate_runs(spec), generate_runs(spec)
    assert first == again
    other = generate_runs(dataclasses.replace(spec, seed=4))
    assert {r.run_id for r in first}.isdisjoint({r.run_id for r in other})


@pytest.mark.parametrize("rv", [NORMAL, LOGNORMAL, UNIFORM])
def test_truncated_draws_stay_in_bounds_and_follow_the_distribution(rv: RandomVariable) -> None:
    unit = np.random.default_rng(11).random(4000)
    values = transform_unit(rv, unit)
    assert values.min() >= rv.lower and values.max() <= rv.upper
    if rv.distribution == "uniform":
        cdf = stats.uniform(rv.lower, rv.upper - rv.lower).cdf
    elif rv.distribution == "normal":
        cdf = stats.truncnorm((rv.lower - rv.a) / rv.b, (rv.upper - rv.a) / rv.b,
                              loc=rv.a, scale=rv.b).cdf
    else:
        base = stats.lognorm(s=rv.b, scale=rv.a)
        top = base.cdf(rv.upper)

        def cdf(x: np.ndarray) -> np.ndarray:
            return base.cdf(x) / top
    assert stats.kstest(values, cdf).pvalue > 0.01


def test_latin_hypercube_puts_one_sample_in_each_stratum_of_each_marginal() -> None:
    n = 16
    spec = make_spec(random=(NORMAL, LOGNORMAL, UNIFORM), samples=n,
                     sampling="latin_hypercube", controllers=())
    runs = generate_runs(spec)
    for rv in spec.random:
        x = np.array([r.parameters[rv.name] for r in runs])
        if rv.distribution == "uniform":
            u = (x - rv.lower) / (rv.upper - rv.lower)
        else:
            d = stats.norm(rv.a, rv.b) if rv.distribution == "normal" else \
                stats.lognorm(s=rv.b, scale=rv.a)
            lo, hi = d.cdf(rv.lower), d.cdf(rv.upper)
            u = (d.cdf(x) - lo) / (hi - lo)
        strata = np.floor(u * n + 1e-9).astype(int)
        assert sorted(strata) == list(range(n)), rv.name


def test_run_id_depends_on_values_only() -> None:
    a = run_id_for("asmc", {"x": 1.0, "y": 2})
    assert a == run_id_for("asmc", {"y": 2, "x": 1.0})  # not on order
    assert a != run_id_for("smc", {"x": 1.0, "y": 2})
    assert a != run_id_for("asmc", {"x": math.nextafter(1.0, 2.0), "y": 2})
    assert re.fullmatch(r"[0-9a-f]{16}", a), a  # 16 lower-case hex digits
    # Frozen format: a resumed sweep finds its runs only if ids never change between
    # versions, so the id is pinned to the SHA-256 of this exact canonical JSON text.
    canonical = b'{"controller":"asmc","parameters":{"plant.parameters.m":4.0}}'
    assert run_id_for("asmc", {"plant.parameters.m": 4.0}) == \
        hashlib.sha256(canonical).hexdigest()[:16] == "716af2797781ab16"
