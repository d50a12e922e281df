"""Nonlinear valve-controlled single-rod cylinder: Eqs. (1), (2)/(4) and (5) of Yang et al.

The readable reference of the plant's numerics. Standard library only, no FMI: bundled into
``EhssPlant.fmu`` as ``ehss_plant_core.physics`` (the FMU runs it with ``rk4_core`` = 1).
All quantities are SI. The C core ``plant_fmu/c/plant_core.c`` transcribes every function
here operation for operation; tests/test_plant_core.py holds the two equal, and
tests/test_plant_hotpath.py holds this module equal to a generic RK4 written from
docs/plant.md ("Numerics, exactly", the specification of both).

State vector (this order everywhere, :data:`STATE_NAMES`):
``[x, v, p1, p2, xv, vxv]`` = piston position (m), velocity (m/s), chamber pressures (Pa),
spool position (m) and spool velocity (m/s). With ``omega_v`` = 0 (static valve, Eq. 3) the
spool is algebraic: ``xv`` is set from the command at the start of each :meth:`advance` and
``vxv`` = 0.

The paper's Eq. (5) has a sign slip in its second line; this module codes the physical
form (chamber 2 shrinks when the piston extends):
``(V20 - A2 x) dp2/dt / beta_e = -q2 + Ci (p1 - p2) - Ce p2 + A2 dx/dt``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from .ehss_math import exp as portable_exp
from .ehss_math import tanh as portable_tanh
from .parameters import RK4_STABLE_HL, PlantParameters, derived_quantities

__all__ = ["MAX_SUBSTEPS", "OUTPUT_NAMES", "RK4_STABLE_HL", "STATE_NAMES", "HydraulicPlant",
           "NonFiniteError", "StateRangeError", "make_rhs", "range_problem", "step_count",
           "substeps"]

#: Names of the state vector components, in order.
STATE_NAMES: tuple[str, ...] = ("x", "v", "p1", "p2", "xv", "vxv")
#: What :meth:`HydraulicPlant.advance` returns, in order (attributes of the same names).
OUTPUT_NAMES: tuple[str, ...] = ("x", "v", "a", "p1", "p2", "pL", "q1", "q2", "xv", "F_spring")
#: Largest number of substeps per step (a cap against a runaway stiffness estimate).
MAX_SUBSTEPS = 10000


class NonFiniteError(ValueError):
    """A NaN or infinite input or state; ``name`` is the offending variable."""

    def __init__(self, name: str, value: float, t: float) -> None:
        super().__init__(f"non-finite {name} = {value!r} at t = {t!r} s")
        self.name = name


class StateRangeError(ValueError):
    """A state left its physical range (:func:`range_problem`); ``name`` is the state."""

    def __init__(self, name: str, message: str) -> None:
        super().__init__(message)
        self.name = name


def range_problem(p: PlantParameters, limits: dict[str, float], t: float,
                  y: Sequence[float]) -> tuple[str, str] | None:
    """(state name, message) if the state ``y`` = [x, v, p1, p2, ...] at time ``t`` (s) is
    outside its physical range, else None (docs/plant.md, "Physical ranges"): the position
    beyond an end stop by more than ``x_margin`` or a pressure above ``p_max``
    (``limits``: :func:`~.parameters.derived_quantities`; no pressure falls below p0, the
    cavitation floor of every substep). C twin: ``range_problem``."""
    x, v, p1, p2 = y[0], y[1], y[2], y[3]
    margin, p_max = limits["x_margin"], limits["p_max"]
    problem = None
    if x > p.x_max + margin:
        problem = ("x", f"x = {x!r} m is beyond the extended end stop x_max = {p.x_max!r} m "
                        f"by more than x_margin = {margin!r} m")
    elif x < p.x_min - margin:
        problem = ("x", f"x = {x!r} m is beyond the retracted end stop x_min = {p.x_min!r} m "
                        f"by more than x_margin = {margin!r} m")
    else:
        for name, value in (("p1", p1), ("p2", p2)):
            if value > p_max:
                problem = (name, f"{name} = {value!r} Pa is above p_max = {p_max!r} Pa")
                break
    if problem is None:
        return None
    return problem[0], (f"state out of its physical range at t = {t!r} s: {problem[1]} "
                        f"(x = {x!r} m, v = {v!r} m/s, p1 = {p1!r} Pa, p2 = {p2!r} Pa)")


def substeps(h: float, h_max: float) -> int:
    """Number n of equal RK4 substeps for a step h (s): ceil(h/h_max - 1e-9), at least 1."""
    n = math.ceil(h / h_max - 1e-9)
    return n if n > 1 else 1


def step_count(p: PlantParameters, h: float, n: int, x: float, xe_abs: float) -> int:
    """The substep count of a step of h (s) from position x (m) with the spool opening
    bounded by xe_abs (m), given the accuracy count n = :func:`substeps` (docs/plant.md,
    advance 4): raised to the pressure-stiffness count when that is larger, so that
    hs beta_e (kq g_max xe_abs + Ci + Ce + 2 C_vl) / min(V1, V2) <= RK4_STABLE_HL, where
    g_max = 1.25/sqrt(dp_lam) is the regularised root's largest slope (0 for dp_lam = 0);
    MAX_SUBSTEPS when a chamber volume is not positive. C twin: ``step_count``.
    """
    kq = p.Cd * p.w * math.sqrt(2.0 / p.rho)
    kq_g = kq * (1.25 / math.sqrt(p.dp_lam)) if p.dp_lam > 0.0 else 0.0
    V1 = p.V10 + p.A1 * x
    V2 = p.V20 - p.A2 * x
    V = V1 if V1 < V2 else V2
    if V > 0.0:
        r = h * (p.beta_e * (kq_g * xe_abs + (p.Ci + p.Ce + 2.0 * p.C_vl)) / V) / RK4_STABLE_HL
        if r > n:
            n = MAX_SUBSTEPS if r >= MAX_SUBSTEPS else math.ceil(r - 1e-9)
    else:
        n = MAX_SUBSTEPS
    return n


RHS = Callable[..., tuple]


def make_rhs(p: PlantParameters,
             functions: tuple[Callable, Callable, Callable] | None = None) -> RHS:
    """Hydraulic and mechanical right-hand side for the parameter set ``p`` (validated).

    Returns ``rhs(t, x, v, p1, p2, xe, F_ext, full=False)`` where ``xe`` (m) is the spool
    opening seen by the orifices (already limited to the spool stroke) and ``F_ext`` (N)
    the external load (positive opposes extension). It returns ``(a, dp1, dp2)``: the
    piston acceleration (m/s2, Eq. 1) and the pressure rates (Pa/s, Eq. 5); dx/dt = v.
    With ``full=True`` it returns ``(a, dp1, dp2, q1, q2, F_spring)`` with the valve flows
    of Eq. (2) (m3/s, q2 positive out of chamber 2) and the spring force (N).
    Parameters are bound as closure constants. C twin: ``rhs`` in plant_fmu/c/plant_core.c.

    ``functions`` replaces the elementary functions ``(sqrt, tanh, exp)`` (default: the
    portable ones, the bits of the C core): the linearisation passes complex-capable ones
    and evaluates the same operations on complex-step numbers
    (orchestration/apps/linear/complex_step.py).
    """
    A1, A2, m_inv = p.A1, p.A2, 1.0 / p.m
    B, k, F_c, F_st = p.B, p.k, p.F_c, p.F_st
    vc_inv = 1.0 / p.v_c
    vst_inv = 1.0 / p.v_st
    ps, p0, beta = p.ps, p.p0, p.beta_e
    Ci, Ce, V10, V20 = p.Ci, p.Ce, p.V10, p.V20
    C_vl = p.C_vl
    dp_lam = p.dp_lam
    sq_lam = math.sqrt(dp_lam)
    lam_inv = 1.0 / dp_lam if dp_lam > 0.0 else 0.0
    kq = p.Cd * p.w * math.sqrt(2.0 / p.rho)
    x_min, x_max, k_stop, c_stop = p.x_min, p.x_max, p.k_stop, p.c_stop
    k_spring, x_spring0, F_spring0 = p.k_spring, p.x_spring0, p.F_spring0
    t_on, t_off = p.t_spring_on, p.t_spring_off
    sqrt, tanh, exp = math.sqrt, portable_tanh, portable_exp  # ehss_math: the same bits
    if functions is not None:
        sqrt, tanh, exp = functions

    def root(d: float) -> float:
        """Signed square root of a drop d (Pa), the C1 odd cubic below dp_lam (Pa^0.5)."""
        if d >= dp_lam:
            return sqrt(d)
        if d <= -dp_lam:
            return -sqrt(-d)
        z = d * lam_inv
        return sq_lam * z * (5.0 - z * z) * 0.25

    def rhs(t: float, x: float, v: float, p1: float, p2: float, xe: float, F_ext: float,
            full: bool = False) -> tuple:
        # (1) pressure drops across the two metering edges, with the spool sign (Eq. 2)
        if xe >= 0.0:
            d1 = ps - p1
            d2 = p2 - p0
        else:
            d1 = p1 - p0
            d2 = ps - p2
        # (2) signed square roots, C1 laminar polynomial below dp_lam
        r1 = root(d1)
        r2 = root(d2)
        cq = kq * xe
        q1 = cq * r1
        q2 = cq * r2
        if C_vl > 0.0:
            # laminar leakage of the four metering edges, open or closed: supply to each
            # chamber minus each chamber to tank (q2 positive out of chamber 2)
            q1 += C_vl * ((ps - p1) - (p1 - p0))
            q2 -= C_vl * ((ps - p2) - (p2 - p0))
        # (3) chamber pressures, Eq. (5) (second line sign-corrected), cavitation floor:
        # the chamber stiffnesses beta_e/V (Pa/m3) need only x, so their divisions run
        # beside the square roots; the flows' sums take the valve flow last
        leak = Ci * (p1 - p2)
        g1 = beta / (V10 + A1 * x)
        g2 = beta / (V20 - A2 * x)
        dp1 = g1 * (q1 - (leak + Ce * p1 + A1 * v))
        dp2 = g2 * ((leak - Ce * p2 + A2 * v) - q2)
        if p1 <= p0 and dp1 < 0.0:
            dp1 = 0.0
        if p2 <= p0 and dp2 < 0.0:
            dp2 = 0.0
        # (4) force balance, Eq. (1): m a = A1 p1 - A2 p2 - k x - B v - F_f - F_L - F_stop,
        # F_f = (F_c + F_st exp(-(v/v_st)^2)) tanh(v/v_c): Coulomb with a Stribeck excess
        F = A1 * p1 - A2 * p2 - k * x - B * v - F_ext
        if F_st > 0.0:
            z = v * vst_inv
            F -= (F_c + F_st * exp(-(z * z))) * tanh(v * vc_inv)
        elif F_c > 0.0:
            F -= F_c * tanh(v * vc_inv)
        fs = 0.0
        if t_on <= t < t_off:
            fs = k_spring * (x - x_spring0) + F_spring0
            if fs > 0.0:
                F -= fs
            else:
                fs = 0.0
        if x > x_max:
            fst = k_stop * (x - x_max) + c_stop * v
            if fst > 0.0:
                F -= fst
        elif x < x_min:
            fst = k_stop * (x_min - x) - c_stop * v
            if fst > 0.0:
                F += fst
        if full:
            return F * m_inv, dp1, dp2, q1, q2, fs
        return F * m_inv, dp1, dp2

    return rhs


class HydraulicPlant:
    """The plant of Eqs. (1), (2), (5) with fixed-step RK4 integration.

    Attributes read after :meth:`advance`: ``t`` (s), the state ``x, v, p1, p2, xv, vxv``
    and the outputs ``a`` (m/s2), ``pL`` (Pa, Eq. 7), ``q1``, ``q2`` (m3/s, Eq. 2),
    ``F_spring`` (N), evaluated at the end-of-step state with the last inputs (after
    :meth:`reset` or :meth:`set_state`, when first read).
    """

    def __init__(self, params: PlantParameters | None = None,
                 functions: tuple[Callable, Callable, Callable] | None = None) -> None:
        """``params``: the parameter set (default: the paper's), validated; ``functions``:
        the elementary functions of :func:`make_rhs` (default: the portable ones)."""
        self.params = (params if params is not None else PlantParameters()).validate()
        p = self.params
        self._rhs = make_rhs(p, functions)
        self._xv_lim = p.spool_limit()
        self._static = p.omega_v <= 0.0
        self._w2 = p.omega_v * p.omega_v
        self._two_zw = 2.0 * p.zeta_v * p.omega_v
        self._eps = p.A2 / p.A1
        self._h_cached = -1.0
        self._n_cached = 1
        self._limits = derived_quantities(vars(p))
        self.reset()

    # ----------------------------------------------------------------------------------
    def reset(self, t0: float = 0.0) -> None:
        """Return to the initial state x0, v0, p1_0, p2_0 (spool at rest, u = 0) at ``t0``."""
        p = self.params
        self.t = t0
        self.x, self.v, self.p1, self.p2 = p.x0, p.v0, p.p1_0, p.p2_0
        self.xv, self.vxv = 0.0, 0.0
        self.u, self.F_ext = 0.0, 0.0
        self.last_substeps = 0
        self._dirty = True

    @property
    def state(self) -> list[float]:
        """A copy of the state vector ``[x, v, p1, p2, xv, vxv]``."""
        return [self.x, self.v, self.p1, self.p2, self.xv, self.vxv]

    def set_state(self, y: Sequence[float], t: float | None = None) -> None:
        """Overwrite the state vector (and the time ``t`` if given)."""
        self.x, self.v, self.p1, self.p2, self.xv, self.vxv = (float(c) for c in y)
        if t is not None:
            self.t = t
        self._dirty = True

    def spool_command(self, u: float) -> float:
        """Commanded spool position Kv sat(u), m (Eq. 3 with the +/- u_max saturation)."""
        u_max = self.params.u_max
        us = u_max if u > u_max else (-u_max if u < -u_max else u)
        return self.params.Kv * us

    def _clip_spool(self, xv: float) -> float:
        """Spool opening seen by the orifices: ``xv`` limited to +/- the spool stroke, m."""
        lim = self._xv_lim
        return lim if xv > lim else (-lim if xv < -lim else xv)

    def static_spool(self, u: float) -> float:
        """Spool position of the static valve: Kv sat(u) limited to +/- the spool stroke."""
        return self._clip_spool(self.spool_command(u))

    def derivatives(self, t: float, y: Sequence[float], u: float, F_ext: float) -> list[float]:
        """dy/dt of the state ``y`` with valve command ``u`` (V) and load ``F_ext`` (N).

        For the static valve (``omega_v`` = 0) the spool components of ``y`` are ignored:
        the orifices see the static spool position and dxv/dt = dvxv/dt = 0. This is the
        function a reference integrator (scipy) uses; :meth:`advance` evaluates the same
        formulas.
        """
        if self._static:
            a, dp1, dp2 = self._rhs(t, y[0], y[1], y[2], y[3], self.static_spool(u), F_ext)
            return [y[1], a, dp1, dp2, 0.0, 0.0]
        a, dp1, dp2 = self._rhs(t, y[0], y[1], y[2], y[3], self._clip_spool(y[4]), F_ext)
        dvxv = self._w2 * (self.spool_command(u) - y[4]) - self._two_zw * y[5]
        return [y[1], a, dp1, dp2, y[5], dvxv]

    # ----------------------------------------------------------------------------------
    def advance(self, t: float, h: float, u: float, F_ext: float) -> tuple[float, ...]:
        """Integrate from ``t`` to ``t + h`` (s) with inputs ``u`` (V), ``F_ext`` (N) held;
        return the outputs at the end, :data:`OUTPUT_NAMES` order: ``(x, v, a, p1, p2, pL,
        q1, q2, xv, F_spring)`` (m, m/s, m/s2, Pa, Pa, Pa, m3/s, m3/s, m, N), the values of
        the attributes of those names.

        Classical RK4 with n equal substeps hs = h/n, n = :func:`step_count` (kept in
        ``last_substeps``); after each substep the pressures are floored at p0 and the
        spool is held in its stroke (docs/plant.md, advance 1-8). C twin: ``plant_step``.
        Raises :class:`NonFiniteError` for a NaN/inf input or resulting state,
        :class:`StateRangeError` for a resulting state outside its physical range
        (:func:`range_problem`) and ``ValueError`` for a step size that is not finite and
        > 0 or that would need more than MAX_SUBSTEPS substeps of at most h_max (the
        plant's state is then left unchanged).
        """
        if u - u != 0.0 or F_ext - F_ext != 0.0:  # NaN or inf (inf - inf is NaN)
            bad_u = not math.isfinite(u)
            raise NonFiniteError("u" if bad_u else "F_ext", u if bad_u else F_ext, t)
        if h != self._h_cached:
            if not (h > 0.0 and math.isfinite(h)):
                raise ValueError(f"step size h must be finite and > 0, got {h!r} at t = {t!r} s")
            h_max = self.params.h_max
            if not h / h_max - 1e-9 <= MAX_SUBSTEPS:
                raise ValueError(f"step size h = {h!r} s needs more than {MAX_SUBSTEPS} "
                                 f"substeps of at most h_max = {h_max!r} s (at t = {t!r} s)")
            self._n_cached = substeps(h, h_max)
            self._h_cached = h
        lim = self._xv_lim
        xc = self.spool_command(u)
        if self._static:
            xe = lim if xc > lim else (-lim if xc < -lim else xc)
            n = step_count(self.params, h, self._n_cached, self.x, xe if xe >= 0.0 else -xe)
            y = self._rk4(t, h / n, n, self.state[:4], xe, F_ext) + [xe, 0.0]
        else:
            xe_abs = abs(self.xv) + abs(self.vxv) * h
            if abs(xc) > xe_abs:
                xe_abs = abs(xc)
            if xe_abs > lim:
                xe_abs = lim
            n = step_count(self.params, h, self._n_cached, self.x, xe_abs)
            y = self._rk4(t, h / n, n, self.state, xc, F_ext)
        total = y[0] + y[1] + y[2] + y[3] + y[4] + y[5]
        if total - total != 0.0:
            for name, value in zip(STATE_NAMES, y, strict=True):
                if not math.isfinite(value):
                    raise NonFiniteError(name, value, t + h)
        problem = range_problem(self.params, self._limits, t + h, y)
        if problem is not None:
            raise StateRangeError(*problem)
        self.last_substeps = n
        self.x, self.v, self.p1, self.p2, self.xv, self.vxv = y
        self.t = t + h
        self.u = u
        self.F_ext = F_ext
        self._refresh()
        return (self.x, self.v, self._a, self.p1, self.p2, self.pL, self._q1, self._q2,
                self.xv, self._fs)

    def _derivatives(self, t: float, y: list[float], drive: float, F_ext: float
                     ) -> list[float]:
        """dy/dt of the RK4 state ``y``: four states [x, v, p1, p2] with the static spool
        opening ``drive`` (m), or six [x, v, p1, p2, xv, vxv] with the second-order spool
        driven towards ``drive`` (m) and the orifices seeing clip(xv). C twin:
        ``derivatives``."""
        if len(y) == 4:
            a, dp1, dp2 = self._rhs(t, y[0], y[1], y[2], y[3], drive, F_ext)
            return [y[1], a, dp1, dp2]
        a, dp1, dp2 = self._rhs(t, y[0], y[1], y[2], y[3], self._clip_spool(y[4]), F_ext)
        return [y[1], a, dp1, dp2, y[5], self._w2 * (drive - y[4]) - self._two_zw * y[5]]

    def _rk4(self, t: float, hs: float, m: int, y: list[float], drive: float,
             F_ext: float) -> list[float]:
        """m classical RK4 substeps of hs (s) from t over the state ``y`` (see
        :meth:`_derivatives`); after each the pressures are floored at p0 and the spool is
        held in its stroke (docs/plant.md, advance 5-6). C twin: ``rk4``."""
        f, p0, lim = self._derivatives, self.params.p0, self._xv_lim
        hh = 0.5 * hs
        hs6 = hs / 6.0
        for i in range(m):
            ti = t + i * hs
            tm = ti + hh
            k1 = f(ti, y, drive, F_ext)
            k2 = f(tm, [a + hh * b for a, b in zip(y, k1, strict=True)], drive, F_ext)
            k3 = f(tm, [a + hh * b for a, b in zip(y, k2, strict=True)], drive, F_ext)
            k4 = f(ti + hs, [a + hs * b for a, b in zip(y, k3, strict=True)], drive, F_ext)
            y = [a + hs6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)]
            if y[2] < p0:
                y[2] = p0
            if y[3] < p0:
                y[3] = p0
            if len(y) == 6:
                if y[4] > lim:
                    y[4] = lim
                    if y[5] > 0.0:
                        y[5] = 0.0
                elif y[4] < -lim:
                    y[4] = -lim
                    if y[5] < 0.0:
                        y[5] = 0.0
        return y

    # ----------------------------------------------------------------------------------
    def _refresh(self) -> None:
        """Evaluate a, q1, q2, F_spring at the current state, time and last inputs."""
        xe = self.static_spool(self.u) if self._static else self._clip_spool(self.xv)
        a, _, _, q1, q2, fs = self._rhs(self.t, self.x, self.v, self.p1, self.p2, xe,
                                        self.F_ext, True)
        self._a, self._q1, self._q2, self._fs = a, q1, q2, fs
        self._dirty = False

    def derived_outputs(self) -> tuple[float, float, float, float]:
        """``(a, q1, q2, F_spring)`` at the current state in one call."""
        if self._dirty:
            self._refresh()
        return self._a, self._q1, self._q2, self._fs

    a = property(lambda self: self.derived_outputs()[0],
                 doc="Piston acceleration at the current state, m/s2 (Eq. 1).")
    q1 = property(lambda self: self.derived_outputs()[1],
                  doc="Valve flow into chamber 1, m3/s (Eq. 2).")
    q2 = property(lambda self: self.derived_outputs()[2],
                  doc="Valve flow out of chamber 2, m3/s (Eq. 2).")
    F_spring = property(lambda self: self.derived_outputs()[3],
                        doc="Force of the tension-spring disturbance, N (>= 0, opposes "
                            "extension).")

    @property
    def pL(self) -> float:
        """Load pressure p1 - eps p2, Pa (Eq. 7, eps = A2/A1)."""
        return self.p1 - self._eps * self.p2
