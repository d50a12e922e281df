"""Nominal coefficients of the linearised model, Eqs. (9)-(12), from physical parameters.

The controller's model (Eq. 11) is

    beta * dddx = -phi1 * x - phi2 * dx - phi3 * ddx + u - d

with u in V and x in m, so phi1 is in V/m, phi2 in V s/m, phi3 in V s^2/m and beta
(the paper's beta, the FMU's ``phi4``) in V s^3/m. This module derives them from the
plant's physical parameters (SI) through lambda1, lambda2 (Eq. 9) and the valve
coefficients K_q, K_c (Eq. 10) at a chosen operating point.

The paper's Table 1 (phi2 = 1025, phi3 = 125, beta = 0.01) cannot be derived from its own
Section 4.2 values in any consistent unit system: in SI its parameters give phi2 ~ 0.74
V s/m and beta ~ 5.2e-7 V s^3/m. Table 1 is therefore offered only as the explicitly
named :data:`PAPER_TABLE1`, never as a default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

FLOW_GAIN_MODES = ("symmetric", "extend", "retract")


@dataclass(frozen=True)
class HydraulicParameters:
    """Physical parameters of the valve-cylinder drive (SI), defaults from Section 4.2.

    ``rho`` is not given by the paper (850 kg/m3 assumed, as in the plant FMU).
    """

    m: float = 4.0            # kg, moving mass
    A1: float = 4.9e-4        # m2, piston area, head side
    A2: float = 2.9e-4        # m2, piston area, rod side
    ps: float = 4e6           # Pa, supply pressure
    beta_e: float = 8e8       # Pa, bulk modulus
    Cd: float = 0.8           # -, discharge coefficient
    w: float = 0.012          # m, area gradient of the spool
    Kv: float = 1e-3          # m/V, spool gain of Eq. (3)
    Ci: float = 5e-13         # m3/(s Pa), internal leakage (the paper's C_l)
    Ce: float = 0.0           # m3/(s Pa), external leakage
    V10: float = 4.5e-5       # m3, dead volume of chamber 1
    V20: float = 4.5e-5       # m3, dead volume of chamber 2
    B: float = 0.0            # N s/m, viscous damping B_t of Eq. (1)
    k: float = 0.0            # N/m, elastic coefficient of Eq. (1)
    rho: float = 850.0        # kg/m3, oil density (assumed)


@dataclass(frozen=True)
class ModelParameters:
    """Coefficients of Eq. (11): phi1 [V/m], phi2 [V s/m], phi3 [V s^2/m], beta [V s^3/m]."""

    phi1: float
    phi2: float
    phi3: float
    beta: float

    def as_tuple(self) -> tuple[float, float, float, float]:
        """(phi1, phi2, phi3, phi4 = beta), the order of the FMU's ``phi1``..``phi4``."""
        return (self.phi1, self.phi2, self.phi3, self.beta)


@dataclass(frozen=True)
class EstimateSettings:
    """Initial values and projection bounds of the four estimates (Eq. 27), same units."""

    initial: tuple[float, float, float, float]
    minimum: tuple[float, float, float, float]
    maximum: tuple[float, float, float, float]


PAPER_HYDRAULICS = HydraulicParameters()

#: The paper's Table 1, in the paper's undisclosed units. Only as an explicit option:
#: these numbers are not consistent with Section 4.2 (see the module docstring). Table 1
#: gives no bounds for phi1; +/-1 is used so the projection stays defined.
PAPER_TABLE1 = EstimateSettings(
    initial=(0.0, 1025.0, 125.0, 0.01),
    minimum=(-1.0, 500.0, 100.0, 0.001),
    maximum=(1.0, 1200.0, 200.0, 0.1),
)


def area_ratio(p: HydraulicParameters) -> float:
    """eps = A2 / A1, Eq. (6)."""
    return p.A2 / p.A1


def lambda1(p: HydraulicParameters) -> float:
    """lambda1 of Eq. (9), m3/Pa: the chambers' hydraulic capacitance."""
    eps = area_ratio(p)
    return p.V10 * p.V20 / (p.beta_e * (eps * eps * p.V10 + p.V20))


def lambda2(p: HydraulicParameters) -> float:
    """lambda2 of Eq. (9), m3/(s Pa): the leakage coefficient seen by p_L."""
    eps = area_ratio(p)
    num = (eps ** 3 * p.V10 + p.V20) * (p.Ci + p.Ce) + eps * (p.V10 + eps * p.V20) * p.Ci
    return num / ((1.0 + eps ** 3) * (eps * eps * p.V10 + p.V20))


def flow_gain(p: HydraulicParameters, mode: str = "symmetric", pL: float = 0.0) -> float:
    """Valve flow gain K_q in m2/s (flow per spool displacement) at load pressure pL [Pa].

    ``"symmetric"``: the textbook gain of a critically centred valve, Cd w sqrt((ps - pL)
    / rho); at pL = 0 it gives the SI values quoted in the project brief (phi2 ~ 0.74).
    ``"extend"`` / ``"retract"``: Eq. (10)'s K_q for the single-rod cylinder with
    sg(u) = +1 / -1; at pL = 0 these bracket the real, direction-dependent gain
    (phi2 ~ 0.58 extending, ~ 0.75 retracting with the paper's values).
    """
    if mode == "symmetric":
        return p.Cd * p.w * math.sqrt(max(p.ps - pL, 0.0) / p.rho)
    if mode not in FLOW_GAIN_MODES:
        raise ValueError(f"flow gain mode must be one of {FLOW_GAIN_MODES}, got {mode!r}")
    eps = area_ratio(p)
    sg = 1.0 if mode == "extend" else -1.0
    arg = ((1.0 + eps) * p.ps + sg * ((1.0 - eps) * p.ps - 2.0 * pL)) / (p.rho * (1.0 + eps ** 3))
    return p.Cd * p.w * math.sqrt(max(arg, 0.0))


def flow_pressure_coefficient(p: HydraulicParameters, u: float = 0.0, pL: float = 0.0) -> float:
    """K_c of Eq. (10) in m3/(s Pa) at command u [V] and load pressure pL [Pa].

    Zero at the null (u = 0), which is the default operating point.
    """
    if u == 0.0:
        return 0.0
    eps = area_ratio(p)
    sg = 1.0 if u > 0.0 else -1.0
    arg = p.rho * (1.0 + eps ** 3) * ((1.0 + eps) * p.ps + sg * ((1.0 - eps) * p.ps - 2.0 * pL))
    return p.Cd * p.Kv * p.w * abs(u) / math.sqrt(arg)


def nominal_model_parameters(
    p: HydraulicParameters = PAPER_HYDRAULICS,
    mode: str = "symmetric",
    u_op: float = 0.0,
    pL_op: float = 0.0,
) -> ModelParameters:
    """phi1, phi2, phi3 and beta of Eq. (12) at the operating point (u_op [V], pL_op [Pa]).

    With B_t = k = 0 (the paper's case) phi1 = 0, phi2 = A1 / (K_q K_v),
    phi3 = (lambda2 + K_c) m / (A1 K_q K_v) and beta = lambda1 m / (A1 K_q K_v).
    For the paper's Section 4.2 values and the default operating point this gives
    phi2 = 0.744 V s/m, phi3 = 8.2e-6 V s^2/m and beta = 5.16e-7 V s^3/m.
    """
    lam1 = lambda1(p)
    lam2 = lambda2(p)
    kq = flow_gain(p, mode, pL_op)
    kc = flow_pressure_coefficient(p, u_op, pL_op)
    den = p.A1 * kq * p.Kv
    return ModelParameters(
        phi1=p.k * (lam2 + kc) / den,
        phi2=(p.A1 ** 2 + p.B * (lam2 + kc) + p.k * lam1) / den,
        phi3=(lam1 * p.B + (lam2 + kc) * p.m) / den,
        beta=lam1 * p.m / den,
    )


def default_estimate_settings(nominal: ModelParameters) -> EstimateSettings:
    """Initial values = nominal; projection bounds (Eq. 27) as multiples of nominal.

    The bounds keep the closed loop stable rather than cover every plausible plant: the
    estimates enter u as state feedback (phi2_hat x2 is a positive velocity feedback,
    beta_hat multiplies the large c1 e2 + c2 e3), and a discrete-time eigenvalue check
    of the default gains (docs/controller.md, tests/test_controller_design.py) on the
    linearised plant (flow gain of either direction, beta_e +/- 30 %) stays below 0.95
    for phi2_hat in 0.5 .. 1.1 x, phi3_hat in 0 .. 10 x and beta_hat in 0.8 .. 1.2 x.
    phi1: nominal +/- 1 V/m (nominal is 0 when k = 0; gamma1 = 0 keeps it there).
    """
    phi1, phi2, phi3, beta = nominal.as_tuple()
    return EstimateSettings(
        initial=(phi1, phi2, phi3, beta),
        minimum=(phi1 - 1.0, 0.5 * phi2, 0.0, 0.8 * beta),
        maximum=(phi1 + 1.0, 1.1 * phi2, 10.0 * phi3, 1.2 * beta),
    )
