"""The study's plant sets, the perturbed plants of the robust tuning set, and the valve's
speed per volt in each direction.

A *plant set* is a named parameter set of the plant FMU (``plant.parameter_set``) plus
the study's overrides:

- ``paper``: Section 4.2 as printed (the FMU's ``paper`` set): Kv = 1e-3 m/V with
  w = 12 mm, a static valve (Eq. 3), no friction ("ignoring the influence of damping").
- ``realistic``: the same cylinder with the FMU's ``realistic_valve`` (10 L/min at 10 V,
  70 bar rated drop, 100 Hz second-order spool) and seal friction: Coulomb F_c, viscous B
  and a Stribeck excess F_st decaying over v_st (:data:`REALISTIC_FRICTION`).

Both sets see the same measurement chain (:mod:`.chain`). The robust tuning set
(:data:`ROBUST_CASES`) perturbs the plant one parameter at a time; the controller keeps the
nominal estimates of the unperturbed set (:func:`nominal_estimates`: the controller's
estimates are initialised and bounded from the *nominal* plant, Eq. 12 through
``controller_fmu.nominal``; the printed valve and the realistic valve need estimates
three decades apart).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class PlantSet:
    """A study plant: the FMU's named ``base`` set plus ``overrides`` (SI)."""

    name: str
    base: str
    overrides: Mapping[str, float] = field(default_factory=dict)
    description: str = ""


#: Seal friction of the ``realistic`` set, for a 25 mm bore, 16 mm rod cylinder (A1 = 4.9
#: cm2, at most 1960 N at 4 MPa): Coulomb 25 N (1.3 % of that force), breakaway
#: F_c + F_st = 40 N, Stribeck velocity 5 mm/s, viscous 300 N s/m (12 N at the
#: trajectory's 39 mm/s peak speed). Assumed values of the usual size for such seals; the
#: paper gives none. v_c (tanh smoothing) stays at the plant's 1 mm/s.
REALISTIC_FRICTION: dict[str, float] = {"F_c": 25.0, "F_st": 15.0, "v_st": 5e-3, "B": 300.0}

PLANT_SETS: dict[str, PlantSet] = {
    "paper": PlantSet(
        "paper", "paper", {},
        "Section 4.2 as printed: Kv = 1e-3 m/V, w = 0.012 m (about 40 L/min per volt), "
        "static valve of Eq. (3), no friction."),
    "realistic": PlantSet(
        "realistic", "realistic_valve", REALISTIC_FRICTION,
        "the same cylinder with a small servo valve (10 L/min at 10 V, 70 bar rated drop, "
        "100 Hz second-order spool) and seal friction: Coulomb F_c, viscous B and a "
        "Stribeck term F_st exp(-(v/v_st)^2)."),
}


@dataclass(frozen=True)
class RobustCase:
    """One plant of the robust tuning set: the experiment and one scaled parameter
    (``parameter`` None: the nominal plant)."""

    name: str
    experiment: str
    parameter: str | None = None
    factor: float = 1.0

    def plant_overrides(self, nominal: Mapping[str, float]) -> dict[str, float]:
        """The plant parameters this case changes, given the nominal plant's values."""
        if self.parameter is None:
            return {}
        return {self.parameter: float(nominal[self.parameter]) * self.factor}


#: Parameters perturbed by +/- :data:`ROBUST_SPREAD` in the robust tuning set.
ROBUST_PARAMETERS: tuple[str, ...] = ("beta_e", "ps", "m", "Kv")
ROBUST_SPREAD = 0.2
#: The robust tuning set: the nominal plant, each of :data:`ROBUST_PARAMETERS` x0.8 and
#: x1.2 (no load), and the tension spring (the spring experiment, nominal plant).
ROBUST_CASES: tuple[RobustCase, ...] = (
    RobustCase("nominal", "no_load"),
    *(RobustCase(f"{p} x{1 + s:g}", "no_load", p, 1 + s)
      for p in ROBUST_PARAMETERS for s in (-ROBUST_SPREAD, ROBUST_SPREAD)),
    RobustCase("spring", "spring"),
)
#: The gain check beside the robust set: every gain of the law's ``gain_names`` times this
#: factor, nominal plant, no load.
GAIN_CHECK = 1.3
#: Name of the gain-check run (a candidate's case, a ``robust`` run's variant).
GAIN_CHECK_CASE = f"gains x{GAIN_CHECK:g}"
#: The lower gain margin the tuning probes as well: every gain x this factor.
GAIN_CHECK_LOW = 0.7
#: The tuning's gain checks, in evaluation order: the law's gains x1.3, then x0.7 (both
#: priced as violations in the robust cost and listed in the tuning records).
GAIN_CHECKS: tuple[float, ...] = (GAIN_CHECK, GAIN_CHECK_LOW)


def gain_check_case(factor: float) -> str:
    """Name of the gain-check run with every gain x ``factor`` (``"gains x0.7"``)."""
    return f"gains x{factor:g}"


#: Names of the tuning's gain-check runs (:data:`GAIN_CHECKS`).
GAIN_CHECK_CASES: tuple[str, ...] = tuple(gain_check_case(f) for f in GAIN_CHECKS)


def case_by_name(name: str) -> RobustCase:
    """The robust case called ``name``."""
    for case in ROBUST_CASES:
        if case.name == name:
            return case
    raise KeyError(name)


def speed_per_volt(p: Mapping[str, float]) -> dict[str, float]:
    """Steady piston speed per volt of valve command without load (m/s/V), each direction.

    Extending, the valve feeds chamber 1 from ps and drains chamber 2; in steady state
    (a = 0, no load, p0 = 0) the force balance A1 p1 = A2 p2 and the flow ratio
    q2 = eps q1 of Eq. (6) with the orifice law of Eq. (2) give the metering drop
    ps / (1 + eps^3) on the supply edge, so v = Cd w Kv sqrt(2 ps / (rho (1 + eps^3))) / A1.
    Retracting, the supply edge feeds chamber 2 with the drop ps eps^3 / (1 + eps^3), so
    v = Cd w Kv sqrt(2 ps eps^3 / (rho (1 + eps^3))) / A2. ``symmetric`` is the
    linearised figure at p1 = ps / 2 the tuning scales with, Cd w Kv sqrt(ps / rho) / A1.
    Leakage, friction and the spool's own dynamics are left out.
    """
    eps = p["A2"] / p["A1"]
    kq = p["Cd"] * p["w"] * math.sqrt(2.0 / p["rho"]) * p["Kv"]
    ps = p["ps"] - p.get("p0", 0.0)
    e3 = eps ** 3
    return {
        "extend": kq * math.sqrt(ps / (1.0 + e3)) / p["A1"],
        "retract": kq * math.sqrt(ps * e3 / (1.0 + e3)) / p["A2"],
        "symmetric": p["Cd"] * p["w"] * p["Kv"] * math.sqrt(p["ps"] / p["rho"]) / p["A1"],
    }


def nominal_estimates(plant_parameters: Mapping[str, Any]) -> dict[str, float]:
    """phi*_0, phi*_min, phi*_max of the controller for a plant (Eq. 12, Eq. 27 bounds)."""
    from controller_fmu.nominal import (
        HydraulicParameters,
        default_estimate_settings,
        nominal_model_parameters,
    )

    names = HydraulicParameters.__dataclass_fields__
    hp = HydraulicParameters(**{k: float(plant_parameters[k]) for k in names
                                if k in plant_parameters})
    est = default_estimate_settings(nominal_model_parameters(hp))
    out: dict[str, float] = {}
    for i in range(4):
        out[f"phi{i + 1}_0"] = est.initial[i]
        out[f"phi{i + 1}_min"] = est.minimum[i]
        out[f"phi{i + 1}_max"] = est.maximum[i]
    return out


def estimate_bounds(parameters: Mapping[str, Any]) -> dict[str, list[float]]:
    """{phi_i_hat: [min, max]} from a controller parameter dict."""
    return {f"phi{i}_hat": [float(parameters[f"phi{i}_min"]), float(parameters[f"phi{i}_max"])]
            for i in range(1, 5)}
