"""Operating points of the plant: a steady state solved from Eqs. (1), (2), (5), or the
state of a simulated run at a time T.

An :class:`OperatingPoint` holds the time t [s] (the spring's window depends on it), the
plant's state (x [m], v [m/s], p1, p2 [Pa], and the spool's xv [m], vxv [m/s]) and its
inputs u [V], F_ext [N].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import root

from orchestration.errors import UserInputError
from plant_fmu.parameters import PlantParameters, null_pressures
from plant_fmu.physics import HydraulicPlant, make_rhs

__all__ = ["POINT_KEYS", "OperatingPoint", "parse_point", "point_at", "steady_point"]

#: The keys of ``--operating-point`` and their units.
POINT_KEYS: dict[str, str] = {"x": "m", "v": "m/s", "u": "V", "F_ext": "N", "p1": "Pa",
                              "p2": "Pa", "t": "s"}


@dataclass(frozen=True)
class OperatingPoint:
    """The point a model is linearised at (SI units); ``source`` says where it comes from
    (``"steady"``, or the scenario run and time); ``controller`` holds, for a point of a
    run, the controller's signals there: the adaptive estimates phi1_hat..phi4_hat, the
    references x_ref [m], dx_ref [m/s], ddx_ref [m/s^2], dddx_ref [m/s^3] and the
    piston's acceleration a [m/s^2] (a steady point has a = 0 and x_ref = x)."""

    t: float
    x: float
    v: float
    p1: float
    p2: float
    u: float
    F_ext: float = 0.0
    xv: float = 0.0
    vxv: float = 0.0
    source: str = "steady"
    controller: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """Everything, for ``linear.json``."""
        return asdict(self)


def parse_point(text: str) -> dict[str, float]:
    """``"x=0.035,v=0,u=0.1"`` -> {"x": 0.035, "v": 0.0, "u": 0.1}; unknown keys or values
    that are not finite numbers are a ``UserInputError`` naming the item."""
    values: dict[str, float] = {}
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in POINT_KEYS:
            raise UserInputError(f"--operating-point {item}: expected KEY=VALUE with KEY one of "
                                 f"{', '.join(POINT_KEYS)}")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not math.isfinite(number):
            raise UserInputError(f"--operating-point {item}: expected a finite number "
                                 f"[{POINT_KEYS[key]}], got {value.strip()!r}")
        values[key] = number
    if "x" not in values:
        raise UserInputError("--operating-point: expected x=POSITION [m] among the items")
    return values


def steady_point(params: PlantParameters, x: float, *, v: float | None = None,
                 u: float | None = None, F_ext: float = 0.0, t: float = 0.0,
                 p1: float | None = None, p2: float | None = None) -> OperatingPoint:
    """The steady motion of the plant at position ``x`` [m]: a = 0, dp1/dt = dp2/dt = 0.

    Give the velocity ``v`` [m/s] (default 0, the piston at rest) or the command ``u`` [V];
    the other and the chamber pressures are solved from Eq. (1) (force balance with
    ``F_ext`` [N], friction and the spring at time ``t`` [s]) and Eq. (5) with the orifice
    flows of Eq. (2): the valve passes exactly the flow the moving piston and the leakage
    take. At rest that flow is the leakage Ci (p1 - p2) + Ce p, less the valve's own null
    leakage C_vl (a tiny spool opening);
    without any leakage the rest point is the limit of a vanishing extension
    (:func:`~plant_fmu.parameters.null_pressures` shifted by the load). Given both
    pressures, nothing is solved (the point need not be steady). Raises ``UserInputError``
    if no steady point exists there (the command beyond the valve's saturation, say).
    """
    p = params
    plant = HydraulicPlant(p)
    if v is not None and u is not None and (p1 is None or p2 is None):
        raise UserInputError("--operating-point: give v or u, not both (the other is solved "
                             "for a steady motion), or give p1 and p2 as well")
    if p1 is not None and p2 is not None:
        u0 = u if u is not None else 0.0
        return _point(plant, t, x, v if v is not None else 0.0, p1, p2, u0, F_ext, "given")
    scale = p.ps - p.p0
    kq = p.Cd * p.w * math.sqrt(2.0 / p.rho)
    # a first guess: the null pressures, shifted to carry the load
    n1, n2 = null_pressures(p.ps, p.p0, p.A1, p.A2)
    # the load the pressures carry: every force of Eq. (1) but theirs (spring, friction,
    # stops, F_ext), from the acceleration with both chambers at p0
    a0 = plant.derivatives(t, [x, 0.0 if v is None else v, p.p0, p.p0, 0.0, 0.0], 0.0,
                           F_ext)[1]
    load = ((p.A1 - p.A2) * p.p0 - p.m * a0) / (p.A1 + p.A2)
    g1, g2 = n1 + load, n2 - load
    if u is None:
        vv = 0.0 if v is None else float(v)
        p1s, p2s, xe = _steady_motion(plant, t, x, vv, F_ext, g1, g2)
        uu = xe / p.Kv
        sol = None
    else:
        xe = plant.static_spool(u)
        v0 = kq * xe * math.sqrt(max(p.ps - g1, 1.0)) / p.A1
        v_scale = max(abs(v0), 1e-3)

        def residual(z: np.ndarray) -> list[float]:
            d = plant.derivatives(t, [x, z[2] * v_scale, z[0] * scale + p.p0,
                                      z[1] * scale + p.p0, xe, 0.0], u, F_ext)
            return [d[1] * p.m / (p.A1 * scale), d[2] / (p.beta_e * 1e3),
                    d[3] / (p.beta_e * 1e3)]

        sol = root(residual, [(g1 - p.p0) / scale, (g2 - p.p0) / scale, v0 / v_scale],
                   method="hybr", options={"xtol": 1e-14})
        p1s, p2s = sol.x[0] * scale + p.p0, sol.x[1] * scale + p.p0
        uu, vv = float(u), sol.x[2] * v_scale
    point = _point(plant, t, x, vv, p1s, p2s, uu, F_ext, "steady")
    d = plant.derivatives(t, [x, vv, p1s, p2s, point.xv, 0.0], uu, F_ext)
    rates_ok = abs(d[1]) <= 1e-6 * p.A1 * scale / p.m and max(abs(d[2]), abs(d[3])) <= 1.0
    inside = p.p0 <= p1s <= p.ps and p.p0 <= p2s <= p.ps and abs(uu) <= p.u_max
    if not (rates_ok or (sol is not None and sol.success)) or not inside:
        raise UserInputError(f"--operating-point: no steady motion of the plant at x = {x!r} m "
                             f"with {'u' if u is not None else 'v'} = "
                             f"{u if u is not None else v!r} (pressures "
                             f"pressures {p1s:.6g}, {p2s:.6g} Pa, u = {uu:.6g} V)")
    return point


def _steady_motion(plant: HydraulicPlant, t: float, x: float, v: float, F_ext: float,
                   p1: float, p2: float) -> tuple[float, float, float]:
    """(p1, p2, xe) of the steady motion at velocity ``v`` [m/s]: the force balance a = 0
    and the flows of Eq. (5) at dp1/dt = dp2/dt = 0, Q1 = Ci (p1 - p2) + Ce p1 + A1 v into
    chamber 1 and Q2 = Ci (p1 - p2) - Ce p2 + A2 v out of chamber 2. Both flows pass the
    same opening xe (Eq. 2), so xe cancels: R2 Q1 = R1 Q2 with R the orifice roots of the
    branch sign(xe); then xe = Q1 / (kq R1). Each branch is solved from the guess (p1, p2)
    [Pa] and the one whose xe has its sign is kept. At rest without any leakage both flows
    vanish: the point is the limit of a vanishing extension, Q1 : Q2 = A1 : A2.

    The valve's own leakage (C_vl > 0) passes flow at any opening, so xe does not cancel:
    the point without it is the guess from which (p1, p2, xe) are solved on the whole
    right-hand side, a = dp1/dt = dp2/dt = 0 (:func:`_with_valve_leakage`)."""
    p = plant.params
    if p.C_vl > 0.0:
        return _with_valve_leakage(plant, t, x, v, F_ext, p1, p2)
    scale = p.ps - p.p0
    rhs = make_rhs(p)
    no_flow = v == 0.0 and p.Ci == 0.0 and p.Ce == 0.0

    def flows(q1: float, q2: float) -> tuple[float, float]:
        if no_flow:
            return p.A1, p.A2
        leak = p.Ci * (q1 - q2)
        return leak + p.Ce * q1 + p.A1 * v, leak - p.Ce * q2 + p.A2 * v

    found = []
    for sign in (1.0, -1.0):
        def residual(z: np.ndarray, sign: float = sign) -> list[float]:
            q1, q2 = z * scale + p.p0
            a, _, _, g1, g2, _ = rhs(t, x, v, q1, q2, sign, F_ext, True)
            Q1, Q2 = flows(q1, q2)
            return [a * p.m / (p.A1 * scale),
                    # the flow ratio, dimensionless: the trivial root Q1 = Q2 = 0 (both
                    # chambers at p0 at rest) is not one
                    (g2 * Q1 - g1 * Q2) / ((abs(g1) + abs(g2)) * (abs(Q1) + abs(Q2)) + 1e-300)]

        sol = root(residual, [(p1 - p.p0) / scale, (p2 - p.p0) / scale], method="hybr",
                   options={"xtol": 1e-15})
        q1, q2 = (float(c) for c in sol.x * scale + p.p0)
        g1 = rhs(t, x, v, q1, q2, sign, F_ext, True)[3]
        xe = 0.0 if no_flow else flows(q1, q2)[0] / g1 * sign
        solved = max(abs(r) for r in residual(sol.x)) < 1e-10
        if solved and (no_flow or xe * sign > 0.0) and p.p0 < q1 < p.ps and \
                p.p0 < q2 < p.ps:
            found.append((q1, q2, xe))
    if not found:
        raise UserInputError(f"--operating-point: no steady motion of the plant at x = {x!r} m "
                             f"with v = {v!r} m/s and F_ext = {F_ext!r} N (no chamber "
                             f"pressures in (p0, ps) balance it)")
    return found[0]


def _with_valve_leakage(plant: HydraulicPlant, t: float, x: float, v: float, F_ext: float,
                        p1: float, p2: float) -> tuple[float, float, float]:
    """(p1, p2, xe) of the steady motion at velocity ``v`` [m/s] with the valve's laminar
    leakage C_vl > 0: Newton-type (MINPACK hybr) on a = dp1/dt = dp2/dt = 0 in the three
    unknowns, from the steady point of the same plant without that leakage."""
    p = plant.params
    dry = HydraulicPlant(p.with_changes(C_vl=0.0))
    g1, g2, g_xe = _steady_motion(dry, t, x, v, F_ext, p1, p2)
    scale = p.ps - p.p0
    rhs = make_rhs(p)
    xe_scale = max(abs(g_xe), 1e-9)
    flow_scale = p.beta_e * 1e3  # Pa/s

    def residual(z: np.ndarray) -> list[float]:
        a, dp1, dp2 = rhs(t, x, v, z[0] * scale + p.p0, z[1] * scale + p.p0,
                          z[2] * xe_scale, F_ext)
        return [a * p.m / (p.A1 * scale), dp1 / flow_scale, dp2 / flow_scale]

    sol = root(residual, [(g1 - p.p0) / scale, (g2 - p.p0) / scale, g_xe / xe_scale],
               method="hybr", options={"xtol": 1e-15})
    q1, q2 = (float(c) * scale + p.p0 for c in sol.x[:2])
    if max(abs(r) for r in residual(sol.x)) >= 1e-10 or not (p.p0 < q1 < p.ps and
                                                          p.p0 < q2 < p.ps):
        raise UserInputError(f"--operating-point: no steady motion of the plant at x = {x!r} m "
                             f"with v = {v!r} m/s and F_ext = {F_ext!r} N and the valve "
                             f"leakage C_vl = {p.C_vl!r} (no chamber pressures in (p0, ps) "
                             f"balance it)")
    return q1, q2, float(sol.x[2] * xe_scale)


def _point(plant: HydraulicPlant, t: float, x: float, v: float, p1: float, p2: float,
           u: float, F_ext: float, source: str) -> OperatingPoint:
    xv = plant.static_spool(u)
    return OperatingPoint(t=float(t), x=float(x), v=float(v), p1=float(p1), p2=float(p2),
                          u=float(u), F_ext=float(F_ext), xv=float(xv), vxv=0.0,
                          source=source)


def point_at(scenario: Any, T: float, *, overrides: Mapping[str, Any] | None = None
             ) -> OperatingPoint:
    """The state of the scenario's closed-loop run at time ``T`` [s] (the grid time nearest
    to it, at most stop_time): a run of ``api.simulate`` to there, recording the plant's
    state, its inputs and the controller's estimates."""
    from orchestration.api import simulate

    stop = float(scenario.stop_time)
    if not 0.0 <= T <= stop:
        raise UserInputError(f"--at {T!r}: expected a time in [0, stop_time = {stop!r}] s of "
                             f"{scenario.source}")
    result = simulate(scenario)
    frame = result.frame
    times = frame["time"].to_numpy()
    k = int(np.argmin(np.abs(times - T)))
    if times[-1] < T - 0.5 * scenario.step:
        raise UserInputError(f"--at {T!r}: the run of {scenario.source} stopped at "
                             f"t = {times[-1]!r} s: {result.message}")
    row = frame.iloc[k]
    # the plant integrates over [t_k, t_k + h] with the command the controller computed
    # from the measurements at t_k, which the record holds in row k + 1 (the controller
    # steps first, docs/interfaces.md, Timing); F_ext likewise
    after = frame.iloc[min(k + 1, len(frame) - 1)]
    F_ext = float(after["plant.F_ext"]) if "plant.F_ext" in frame else 0.0
    names = ("phi1_hat", "phi2_hat", "phi3_hat", "phi4_hat", "x_ref", "dx_ref", "ddx_ref",
             "dddx_ref")
    controller = {name: float(row[f"controller.{name}"]) for name in names
                  if f"controller.{name}" in frame}
    controller["a"] = float(row["plant.a"])
    return OperatingPoint(t=float(times[k]), x=float(row["plant.x"]), v=float(row["plant.v"]),
                          p1=float(row["plant.p1"]), p2=float(row["plant.p2"]),
                          u=float(after["controller.u"]), F_ext=F_ext,
                          xv=float(row["plant.xv"]), vxv=0.0,
                          source=f"{scenario.source} at t = {float(times[k])!r} s",
                          controller=controller)
