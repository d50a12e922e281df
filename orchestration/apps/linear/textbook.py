"""The textbook linear model of a valve-controlled cylinder at an operating point, and the
same coefficients read off the exact linearisation, for docs/linear.md.

Textbook (Merritt, *Hydraulic Control Systems*, 1967, Ch. 5-6; Jelali and Kroll,
*Hydraulic Servo-systems*, 2003, Ch. 4 for the single-rod cylinder), SI units:

* hydraulic natural frequency of the single-rod cylinder, both chambers as springs in
  parallel: omega_h = sqrt(beta_e / m (A1^2 / V1 + A2^2 / V2)) [rad/s], V1 = V10 + A1 x,
  V2 = V20 - A2 x;
* load flow of a critically centred valve, Q_L = Kq xv - Kc p_L, linearised at the load
  pressure p_L = p1 - (A2 / A1) p2 (Eq. 7): flow gain Kq = Cd w sqrt((ps - p_L) / rho)
  [m^2/s], flow-pressure coefficient Kc = Cd w |xv| sqrt((ps - p_L) / rho) / (2 (ps -
  p_L)) + C_vl [m^3/(s Pa)], where C_vl is the laminar leakage of each metering edge, the
  valve's flow-pressure coefficient at null Kc0 (Merritt's pi w r_c^2 / (32 mu) for a
  radial clearance r_c; 0 for the ideal critically centred valve);
* hydraulic damping ratio zeta_h = (Kce / A1) sqrt(beta_e m / Ve) + (B / (4 A1))
  sqrt(Ve / (beta_e m)), with Kce = Kc + Ci + Ce / 2 and the equivalent total volume Ve
  of the same omega_h, Ve = 4 beta_e A1^2 / (m omega_h^2).

From the exact model (:func:`.plant.linearize_plant`): omega_n = |lambda| and zeta =
-Re(lambda) / |lambda| of A's oscillatory pole pair, and the coefficients of each metering
edge, Kq1 = d q1 / d xv, Kq2 = d q2 / d xv [m^2/s] and Kc1 = -d q1 / d p1, Kc2 =
d q2 / d p2 [m^3/(s Pa)] (the rows q1, q2 of C and D; xv = Kv u).

The single-rod cylinder's damping from these edge coefficients (``zeta_edges``): in the
hydraulic mode x = X sin(w t) the chamber pressures swing with the amplitudes
g1 A1 X and g2 A2 X in opposite senses (g_i = beta_e / V_i, Eq. 5), each edge's
conductance dissipates Kc_i dp_i^2, the cross-port leakage Ci (dp1 - dp2)^2, the external
leakage Ce dp_i^2, the viscous friction B v^2; the mode's energy m w^2 X^2 / 2 decays at
2 zeta w, so

    zeta = [Kc1 (g1 A1)^2 + Kc2 (g2 A2)^2 + Ci (g1 A1 + g2 A2)^2
            + Ce ((g1 A1)^2 + (g2 A2)^2)] / (2 m w^3) + B / (2 m w).
"""

from __future__ import annotations

import math

import numpy as np

from plant_fmu.parameters import PlantParameters

from .plant import LinearModel

__all__ = ["exact_coefficients", "textbook_coefficients"]


def textbook_coefficients(p: PlantParameters, model: LinearModel) -> dict[str, float]:
    """omega_h [rad/s], f_h [Hz], zeta_h, Kq [m^2/s], Kc, Kce [m^3/(s Pa)] of the textbook
    model at the model's operating point (see the module text)."""
    op = model.operating_point
    V1 = p.V10 + p.A1 * op.x
    V2 = p.V20 - p.A2 * op.x
    omega = math.sqrt(p.beta_e / p.m * (p.A1 ** 2 / V1 + p.A2 ** 2 / V2))
    pL = op.p1 - p.A2 / p.A1 * op.p2
    drop = p.ps - pL
    Kq = p.Cd * p.w * math.sqrt(drop / p.rho)
    Kc = Kq * abs(op.xv) / (2.0 * drop) + p.C_vl
    Kce = Kc + p.Ci + p.Ce / 2.0
    Ve = 4.0 * p.beta_e * p.A1 ** 2 / (p.m * omega ** 2)
    zeta = (Kce / p.A1) * math.sqrt(p.beta_e * p.m / Ve) + \
        (p.B / (4.0 * p.A1)) * math.sqrt(Ve / (p.beta_e * p.m))
    return {"omega_h": omega, "f_h": omega / (2.0 * math.pi), "zeta_h": zeta, "Kq": Kq,
            "Kc": Kc, "Kce": Kce, "pL": pL}


def exact_coefficients(p: PlantParameters, model: LinearModel) -> dict[str, float]:
    """omega_n [rad/s], f_n [Hz], zeta of the oscillatory pole pair, and Kq1, Kq2 [m^2/s],
    Kc1, Kc2 [m^3/(s Pa)] of the metering edges, from the exact linearisation, and
    ``zeta_edges``, the damping the energy balance above gives from them."""
    poles = model.poles
    pair = poles[poles.imag > 0.0]
    if "xv" in model.states and p.omega_v > 0.0:
        # the spool drives the hydraulics and is not driven back (A is block triangular):
        # its own roots of s^2 + 2 zeta_v omega_v s + omega_v^2 are not the hydraulic mode
        spool = np.roots([1.0, 2.0 * p.zeta_v * p.omega_v, p.omega_v ** 2])
        pair = np.array([q for q in pair
                         if np.min(np.abs(spool - q)) > 1e-6 * p.omega_v])
    lam = pair[np.argmax(np.abs(pair))] if len(pair) else complex(math.nan, math.nan)
    iq1, iq2 = model.outputs.index("q1"), model.outputs.index("q2")
    ip1, ip2 = model.states.index("p1"), model.states.index("p2")
    iu = model.inputs.index("u")
    if "xv" in model.states:  # the spool is a state: the flows see it directly
        ixv = model.states.index("xv")
        Kq1, Kq2 = model.C[iq1, ixv], model.C[iq2, ixv]
    else:
        Kq1, Kq2 = model.D[iq1, iu] / p.Kv, model.D[iq2, iu] / p.Kv
    Kc1, Kc2 = float(-model.C[iq1, ip1]), float(model.C[iq2, ip2])
    op = model.operating_point
    w = float(abs(lam))
    a1 = p.beta_e / (p.V10 + p.A1 * op.x) * p.A1
    a2 = p.beta_e / (p.V20 - p.A2 * op.x) * p.A2
    zeta_edges = (Kc1 * a1 ** 2 + Kc2 * a2 ** 2 + p.Ci * (a1 + a2) ** 2
                  + p.Ce * (a1 ** 2 + a2 ** 2)) / (2.0 * p.m * w ** 3) + p.B / (2.0 * p.m * w)
    return {"omega_n": w, "f_n": w / (2.0 * math.pi), "zeta": float(-lam.real / abs(lam)),
            "zeta_edges": zeta_edges, "Kq1": float(Kq1), "Kq2": float(Kq2), "Kc1": Kc1,
            "Kc2": Kc2}
