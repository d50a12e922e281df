"""Parameters of the valve-controlled single-rod cylinder (Yang et al., Section 4.2).

Standard library only: this module is bundled into ``EhssPlant.fmu`` as
``ehss_plant_core.parameters``. All quantities are SI.

:class:`PlantParameters` has one field per model parameter of the variable table
``plant_fmu/variables.toml`` (name, type, default; ``_variables.py`` is generated from it),
and :meth:`PlantParameters.validate` applies that table's accept rules
(:mod:`.param_check`). A new parameter is therefore one table row, the equation that uses it
(:mod:`.physics` and its C transcription) and a test (docs/plant.md, "Adding a parameter").

Two named sets are provided (:data:`PARAMETER_SETS`):

* ``paper`` (the default): the values printed in Section 4.2, plus documented assumptions
  where the paper gives none (``rho``, stroke and end stops, regularisation, h_max).
  The printed ``Kv`` = 1e-3 m/V with ``w`` = 0.012 m gives a valve of about 40 L/min per
  volt (about 1.3 m/s per volt on the 4.9 cm2 piston).
* ``realistic_valve``: the same cylinder with a small servo valve of 10 L/min rated flow
  at 10 V and 70 bar rated valve drop (35 bar per control edge), ``Kv`` derived by
  :func:`kv_for_rated_flow`, and a second-order spool (100 Hz, damping 0.7).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import field, fields, make_dataclass, replace
from typing import Any

from ._variables import PARAMETERS, RULES, VARIABLES
from .param_check import check_parameters

__all__ = [
    "PARAMETER_INFO",
    "PARAMETER_SETS",
    "RK4_STABLE_HL",
    "ParameterError",
    "PlantParameters",
    "derived_quantities",
    "kv_for_rated_flow",
    "null_pressures",
    "parameter_set",
]

#: RK4's stability bound |lambda hs| used for every eigenvalue: its real-axis limit is about
#: 2.785 and its imaginary-axis limit 2 sqrt(2) = 2.83; 2 leaves a margin for the coupling
#: of the modes (docs/plant.md, "Physical ranges").
RK4_STABLE_HL = 2.0


class ParameterError(ValueError):
    """A non-physical or unknown plant parameter; ``name`` is the offending parameter."""

    def __init__(self, name: str, message: str) -> None:
        super().__init__(f"parameter '{name}': {message}")
        self.name = name


def null_pressures(ps: float, p0: float, A1: float, A2: float) -> tuple[float, float]:
    """Chamber pressures (p1, p2) in Pa of a piston at rest with a centred valve, no load.

    They satisfy the force balance A1 p1 = A2 p2 (Eq. 1 with F_L = 0) and the steady flow
    ratio q2/q1 = A2/A1 of Eq. (6) with the orifice law of Eq. (2) for a small positive
    spool opening: (ps - p1) = (A1/A2)^2 (p2 - p0). With p0 = 0 this gives
    p1 = ps eps^3/(1 + eps^3), p2 = ps eps^2/(1 + eps^3), eps = A2/A1 (Eq. 6).
    """
    eps = A2 / A1
    p2 = p0 + (ps - p0) * eps * eps / (1.0 + eps**3)
    p1 = eps * p2
    return p1, p2


def kv_for_rated_flow(q_rated: float, u_rated: float, dp_rated: float, Cd: float,
                      w: float, rho: float) -> float:
    """Valve gain Kv (m/V) of Eq. (3) for a valve of rated flow ``q_rated`` (m3/s).

    The rated flow is the flow at command ``u_rated`` (V) with total valve pressure drop
    ``dp_rated`` (Pa), split equally over the two control edges, through Eq. (2):
    q_rated = Cd w (Kv u_rated) sqrt(2 (dp_rated/2) / rho).
    """
    return q_rated / (u_rated * Cd * w * math.sqrt(dp_rated / rho))


def derived_quantities(p: Mapping[str, float]) -> dict[str, float]:
    """The quantities the plant derives from its parameters ``p`` ({name: value}, SI; the
    table's ``[derived]``), the bounds of its accept rules and of its state's physical
    range (docs/plant.md, "Physical ranges", derives each). C twin: ``plant_derived``.

    * ``h_stable`` (s): the largest stable RK4 substep, RK4_STABLE_HL / rate, with rate the
      largest eigenvalue magnitude of the parts the substep count does not adapt to:
      the piston as a mass m on the stiffness K = beta_e (A1^2/V1 + A2^2/V2) + k + k_spring
      + k_stop (the hydraulic stiffness at the end-stop volumes that make it largest) with
      the damping c = B + c_stop: sqrt(K/m), or (c + sqrt(c^2 - 4 m K)) / (2 m) when
      overdamped; the leakage rate beta_e (Ci + Ce + 2 C_vl) / min(V1, V2); and the spool,
      max(omega_v, 2 zeta_v omega_v). (The valve's flow gain is adapted to by the substep
      count of each step, physics.step_count; the smoothed friction is a bounded force,
      bounded by ``F_c <= F_max``.)
    * ``v_max`` (m/s): the fastest piston speed the valve can drive, kq xv_lim sqrt(ps - p0)
      / min(A1, A2) (Eq. 2 fully open across the whole supply drop);
    * ``F_max`` (N): the largest force the cylinder can make, max(A1 ps - A2 p0,
      A2 ps - A1 p0);
    * ``x_margin`` (m): how far the piston can pass an end stop, the compression of the
      stop (k_stop) by a piston arriving at v_max and pushed with F_max:
      F_max/k_stop + sqrt((F_max/k_stop)^2 + m v_max^2 / k_stop);
    * ``F_hold`` (N): the largest steady force the end stops hold within x_margin against
      the cylinder, F_max + k_stop x_margin (a spring preload beyond it pushes the piston
      out of its range);
    * ``p_max`` (Pa): the highest chamber pressure the oil's compressibility allows,
      ps + beta_e (Eq. 5 linearised: beta_e is the pressure rise of a compression by the
      whole oil volume).
    """
    sqrt = math.sqrt
    kq = p["Cd"] * p["w"] * sqrt(2.0 / p["rho"])
    xv_lim = p["xv_max"] if p["xv_max"] > 0.0 else p["Kv"] * p["u_max"]
    V1 = p["V10"] + p["A1"] * p["x_min"]
    V2 = p["V20"] - p["A2"] * p["x_max"]
    A1, A2, m, beta, k_stop = p["A1"], p["A2"], p["m"], p["beta_e"], p["k_stop"]
    K = beta * (A1 * A1 / V1 + A2 * A2 / V2) + p["k"] + p["k_spring"] + k_stop
    c = p["B"] + p["c_stop"]
    disc = c * c - 4.0 * m * K
    rate = sqrt(K / m) if disc <= 0.0 else (c + sqrt(disc)) / (2.0 * m)
    leak = beta * (p["Ci"] + p["Ce"] + 2.0 * p["C_vl"]) / (V1 if V1 < V2 else V2)
    if leak > rate:
        rate = leak
    spool = p["omega_v"] if p["zeta_v"] <= 0.5 else 2.0 * p["zeta_v"] * p["omega_v"]
    if spool > rate:
        rate = spool
    v_max = kq * xv_lim * sqrt(p["ps"] - p["p0"]) / (A1 if A1 < A2 else A2)
    F_ext = A1 * p["ps"] - A2 * p["p0"]
    F_ret = A2 * p["ps"] - A1 * p["p0"]
    F_max = F_ext if F_ext > F_ret else F_ret
    d = F_max / k_stop
    x_margin = d + sqrt(d * d + m * v_max * v_max / k_stop)
    return {"h_stable": RK4_STABLE_HL / rate, "v_max": v_max, "F_max": F_max,
            "x_margin": x_margin, "F_hold": F_max + k_stop * x_margin,
            "p_max": p["ps"] + beta}


class _ParameterMethods:
    """What :class:`PlantParameters` adds to its fields."""

    def spool_limit(self) -> float:
        """Effective spool stroke limit, m: ``xv_max`` or, when it is 0, ``Kv * u_max``."""
        return self.xv_max if self.xv_max > 0.0 else self.Kv * self.u_max

    def validate(self) -> PlantParameters:
        """Check the set against the table's accept rules; raise :class:`ParameterError`
        naming the first parameter refused (C twin: ``plant_check``).

        Returns ``self`` so that ``PlantParameters(...).validate()`` can be chained.
        """
        problem = check_parameters(vars(self), PARAMETERS, RULES, derived_quantities)
        if problem is not None:
            raise ParameterError(*problem)
        return self

    def with_changes(self, **changes: Any) -> PlantParameters:
        """A validated copy with ``changes`` applied; unknown names raise ParameterError."""
        known = {f.name for f in fields(self)}
        for name in changes:
            if name not in known:
                raise ParameterError(name, "unknown plant parameter")
        return replace(self, **changes).validate()

    def as_dict(self) -> dict[str, float | int]:
        """All parameters as a plain ``{name: value}`` dict (field order)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}  # asdict, without its
        # recursive deep copy (every field is a number)

    def as_vector(self) -> tuple[float, ...]:
        """All parameters as floats in field order (the C core's parameter vector)."""
        return tuple(float(getattr(self, name)) for name, *_ in PARAMETERS)


#: Every parameter of the ``EhssPlant`` FMU, with the ``paper`` set as defaults: a frozen
#: dataclass whose fields are the table's model parameters (row order, SI units; docs/plant.md
#: lists them).
PlantParameters = make_dataclass(
    "PlantParameters",
    [(name, int if kind == "Integer" else float, field(default=start))
     for name, kind, start, _allowed in PARAMETERS],
    bases=(_ParameterMethods,), frozen=True)
PlantParameters.__module__ = __name__
PlantParameters.__doc__ = ("Every parameter of the EhssPlant FMU (fields: the model "
                           "parameters of plant_fmu/variables.toml), paper set as defaults.")

_REALISTIC_KV = kv_for_rated_flow(q_rated=10.0 / 60000.0, u_rated=10.0, dp_rated=7.0e6,
                                  Cd=0.8, w=0.012, rho=850.0)

#: The named parameter sets scenarios choose from (``paper`` is the default).
PARAMETER_SETS: dict[str, PlantParameters] = {
    "paper": PlantParameters(),
    "realistic_valve": PlantParameters(Kv=_REALISTIC_KV, omega_v=2.0 * math.pi * 100.0,
                                       zeta_v=0.7),
}


def parameter_set(name: str) -> PlantParameters:
    """The named parameter set ``name`` (see :data:`PARAMETER_SETS`)."""
    try:
        return PARAMETER_SETS[name]
    except KeyError:
        raise ParameterError("parameter_set", f"unknown set {name!r}, expected one of "
                                              f"{sorted(PARAMETER_SETS)}") from None


#: Unit ("1": dimensionless) and description of every parameter, field order.
PARAMETER_INFO: dict[str, tuple[str, str]] = {
    name: (unit or "1", text) for name, causality, _variability, _kind, unit, _start, text
    in VARIABLES if name in {p[0] for p in PARAMETERS}}
