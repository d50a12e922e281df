"""The plant parameters a fit adjusts: bounds from the plant's variable table, and scaling.

The optimiser works on scaled coordinates theta so that every parameter moves on the same
scale: a parameter whose table bound keeps it strictly positive is fitted in its logarithm,
theta = ln(value / initial) (a relative change, whatever its unit: beta_e [Pa] and Kv
[m/V] are twelve decades apart); a parameter that may be zero (B, F_c, the leakages) is
scaled by its initial value, theta = value / |initial| (by 1 when the initial value is 0).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from orchestration.errors import UserInputError
from orchestration.scenario.project_models import PLANT, variable_table


@dataclass(frozen=True)
class FitParameter:
    """One fitted parameter: its initial value, the table's bounds (None: unbounded) and
    the scaling (``log`` or a linear ``scale``)."""

    name: str
    unit: str
    initial: float
    low: float | None
    high: float | None
    log: bool
    scale: float

    def to_theta(self, value: float) -> float:
        """Physical value -> scaled coordinate."""
        return math.log(value / self.initial) if self.log else value / self.scale

    def from_theta(self, theta: float) -> float:
        """Scaled coordinate -> physical value."""
        return self.initial * math.exp(theta) if self.log else theta * self.scale

    def derivative(self, theta: float) -> float:
        """d value / d theta at ``theta``."""
        return self.from_theta(theta) if self.log else self.scale

    def theta_bounds(self) -> tuple[float, float]:
        """The bounds in scaled coordinates (+-inf: none)."""
        lo = -math.inf if self.low is None or (self.log and self.low <= 0) else \
            self.to_theta(self.low)
        hi = math.inf if self.high is None else self.to_theta(self.high)
        return lo, hi


@functools.cache
def plant_bounds() -> dict[str, tuple[str, float | None, float | None, bool]]:
    """Every Real model parameter of the plant's variable table: name -> (unit, lower
    bound, upper bound, lower bound exclusive), from its unconditional numeric rules (a
    rule that names another parameter, like F_c <= F_max, is the plant's own check, which
    refuses a run outside it)."""
    out = {}
    for var in variable_table(PLANT).model_parameters:
        if var.type != "Real":
            continue
        lo, hi = var.numeric_bounds()
        strict = any(c.is_numeric and c.op == ">" and c.number == lo for c in var.checks)
        out[var.name] = (var.unit, lo, hi, strict)
    return out


def fit_parameters(names: Sequence[str], initial: Mapping[str, float], source: str
                   ) -> list[FitParameter]:
    """The :class:`FitParameter` of each name, from the initial values of the experiment
    (``source`` names its scenario); a name that is no Real plant parameter, or an initial
    value outside its table bounds, is a ``UserInputError``."""
    table = plant_bounds()
    out = []
    if not names:
        raise UserInputError("--parameters: expected at least one plant parameter")
    for name in names:
        if name not in table:
            raise UserInputError(f"--parameters: {name!r} is not a Real plant parameter "
                                 f"(known: {', '.join(sorted(table))})")
        if names.count(name) > 1:
            raise UserInputError(f"--parameters: {name!r} is given twice")
        unit, lo, hi, strict = table[name]
        value = float(initial[name])
        if lo is not None and (value <= lo if strict else value < lo) or \
                hi is not None and value > hi:
            rule = f"{'>' if strict else '>='} {lo!r}" if lo is not None and (
                value <= lo if strict else value < lo) else f"<= {hi!r}"
            raise UserInputError(f"{source}: key 'plant.parameters.{name}': the initial value "
                                 f"{value!r} {unit} violates the bound {name} {rule} of the "
                                 f"plant's variable table")
        log = lo is not None and (lo > 0 or strict and lo >= 0) and value > 0
        scale = abs(value) if value != 0 else 1.0
        out.append(FitParameter(name, unit, value, lo, hi, log, scale))
    return out


def theta_vector(params: Sequence[FitParameter], values: Mapping[str, float]) -> np.ndarray:
    """The scaled coordinates of ``values``."""
    return np.array([p.to_theta(float(values[p.name])) for p in params])


def values_of(params: Sequence[FitParameter], theta: np.ndarray) -> dict[str, float]:
    """The physical values at ``theta``."""
    return {p.name: p.from_theta(float(t)) for p, t in zip(params, theta, strict=True)}
