"""Nonlinear valve-controlled single-rod cylinder: Eqs. (1), (2)/(4) and (5) of Yang et al.

Standard library only, no FMI: bundled into ``EhssPlant.fmu`` as ``ehss_plant_core.physics``
and wrapped by the slave ``EhssPlant``. All quantities are SI.

State vector (this order everywhere, :data:`STATE_NAMES`):
``[x, v, p1, p2, xv, vxv]`` = piston position (m), velocity (m/s), chamber pressures (Pa),
spool position (m) and spool velocity (m/s). With ``omega_v`` = 0 (static valve, Eq. 3) the
spool is algebraic: ``xv`` is set from the command at the start of each :meth:`advance` and
``vxv`` = 0.

The paper's Eq. (5) has a sign slip in its second line; this module codes the physical
form (chamber 2 shrinks when the piston extends):
``(V20 - A2 x) dp2/dt / beta_e = -q2 + Ci (p1 - p2) - Ce p2 + A2 dx/dt``.
The exact numerics (regularisations, order of operations, RK4 substep rule) are specified
in docs/plant.md so that the C replica in ``plant_fmu/native`` can match them.

Speed: :meth:`HydraulicPlant.advance` does not call :func:`make_rhs`'s function; it runs
RK4 steppers generated from one source of the right-hand side
(:data:`.rk4_steppers.RHS_STAGE`), inlined into the four stages (no call, tuple or lookup per
stage) and specialised to the parameter set, with the same floating-point operations in the
same order, so the numbers are bit for bit those of ``make_rhs``
(tests/test_plant_hotpath.py compares both with a plain reference).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from .parameters import PlantParameters
from .rk4_steppers import MAX_SUBSTEPS, RK4_STABLE_HL
from .rk4_steppers import make_steppers as python_steppers

__all__ = ["MAX_SUBSTEPS", "OUTPUT_NAMES", "RK4_STABLE_HL", "STATE_NAMES", "HydraulicPlant",
           "NonFiniteError", "StepperFactory", "make_rhs", "stiff_substeps", "substeps"]

#: Names of the state vector components, in order.
STATE_NAMES: tuple[str, ...] = ("x", "v", "p1", "p2", "xv", "vxv")
#: What :meth:`HydraulicPlant.advance` returns, in order (attributes of the same names).
OUTPUT_NAMES: tuple[str, ...] = ("x", "v", "a", "p1", "p2", "pL", "q1", "q2", "xv", "F_spring")
#: Builds ``(static_step, spool_step)`` for a parameter set (:func:`.rk4_steppers.make_steppers`).
StepperFactory = Callable[[PlantParameters], tuple[Callable[..., tuple], Callable[..., tuple]]]


class NonFiniteError(ValueError):
    """A NaN or infinite input or state; ``name`` is the offending variable."""

    def __init__(self, name: str, value: float, t: float) -> None:
        super().__init__(f"non-finite {name} = {value!r} at t = {t!r} s")
        self.name = name


def substeps(h: float, h_max: float) -> int:
    """Number n of equal RK4 substeps for a step h (s): ceil(h/h_max - 1e-9), at least 1."""
    n = math.ceil(h / h_max - 1e-9)
    return n if n > 1 else 1


def stiff_substeps(h: float, lam: float) -> int:
    """Substeps needed so that hs * lam <= RK4_STABLE_HL: ceil(h*lam/RK4_STABLE_HL - 1e-9).

    ``lam`` (1/s) bounds the pressure dynamics' fastest rate, see
    :meth:`HydraulicPlant.pressure_stiffness`. Capped at :data:`MAX_SUBSTEPS`.
    """
    n = h * lam / RK4_STABLE_HL
    if n <= 1.0:
        return 1
    if n >= MAX_SUBSTEPS:
        return MAX_SUBSTEPS
    return math.ceil(n - 1e-9)


RHS = Callable[..., tuple]


def make_rhs(p: PlantParameters) -> RHS:
    """Hydraulic and mechanical right-hand side for the parameter set ``p`` (validated).

    Returns ``rhs(t, x, v, p1, p2, xe, F_ext, full=False)`` where ``xe`` (m) is the spool
    opening seen by the orifices (already limited to the spool stroke) and ``F_ext`` (N)
    the external load (positive opposes extension). It returns ``(a, dp1, dp2)``: the
    piston acceleration (m/s2, Eq. 1) and the pressure rates (Pa/s, Eq. 5); dx/dt = v.
    With ``full=True`` it returns ``(a, dp1, dp2, q1, q2, F_spring)`` with the valve flows
    of Eq. (2) (m3/s, q2 positive out of chamber 2) and the spring force (N).
    Parameters are bound as closure constants so the hot path does no attribute lookups.
    Used by :meth:`HydraulicPlant.derivatives` and for the end-of-step outputs;
    :meth:`HydraulicPlant.advance` runs the same operations inlined
    (:func:`.rk4_steppers.make_steppers`).
    """
    A1, A2, m_inv = p.A1, p.A2, 1.0 / p.m
    B, k, F_c = p.B, p.k, p.F_c
    vc_inv = 1.0 / p.v_c
    ps, p0, beta = p.ps, p.p0, p.beta_e
    Ci, Ce, V10, V20 = p.Ci, p.Ce, p.V10, p.V20
    dp_lam = p.dp_lam
    sq_lam = math.sqrt(dp_lam)
    lam_inv = 1.0 / dp_lam if dp_lam > 0.0 else 0.0
    kq = p.Cd * p.w * math.sqrt(2.0 / p.rho)
    x_min, x_max, k_stop, c_stop = p.x_min, p.x_max, p.k_stop, p.c_stop
    k_spring, x_spring0, F_spring0 = p.k_spring, p.x_spring0, p.F_spring0
    t_on, t_off = p.t_spring_on, p.t_spring_off
    sqrt, tanh = math.sqrt, math.tanh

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
        if d1 >= dp_lam:
            r1 = sqrt(d1)
        elif d1 <= -dp_lam:
            r1 = -sqrt(-d1)
        else:
            z = d1 * lam_inv
            r1 = sq_lam * z * (5.0 - z * z) * 0.25
        if d2 >= dp_lam:
            r2 = sqrt(d2)
        elif d2 <= -dp_lam:
            r2 = -sqrt(-d2)
        else:
            z = d2 * lam_inv
            r2 = sq_lam * z * (5.0 - z * z) * 0.25
        cq = kq * xe
        q1 = cq * r1
        q2 = cq * r2
        # (3) chamber pressures, Eq. (5) (second line sign-corrected), cavitation floor
        leak = Ci * (p1 - p2)
        dp1 = beta * (q1 - leak - Ce * p1 - A1 * v) / (V10 + A1 * x)
        dp2 = beta * (leak - q2 - Ce * p2 + A2 * v) / (V20 - A2 * x)
        if p1 <= p0 and dp1 < 0.0:
            dp1 = 0.0
        if p2 <= p0 and dp2 < 0.0:
            dp2 = 0.0
        # (4) force balance, Eq. (1): m a = A1 p1 - A2 p2 - k x - B v - F_f - F_L - F_stop
        F = A1 * p1 - A2 * p2 - k * x - B * v - F_ext
        if F_c > 0.0:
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


# ------------------------------------------------------------------------------------------
# The RK4 hot path, HydraulicPlant.advance, runs the steppers of .rk4_steppers: the
# right-hand side above inlined into the four RK4 stages (same operations, same order) and
# specialised to the parameter set.


class HydraulicPlant:
    """The plant of Eqs. (1), (2), (5) with fixed-step RK4 integration.

    Attributes read after :meth:`advance`: ``t`` (s), the state ``x, v, p1, p2, xv, vxv``
    and the outputs ``a`` (m/s2), ``pL`` (Pa, Eq. 7), ``q1``, ``q2`` (m3/s, Eq. 2),
    ``F_spring`` (N), evaluated lazily at the end-of-step state with the last inputs.
    """

    def __init__(self, params: PlantParameters | None = None,
                 make_steppers: StepperFactory | None = None) -> None:
        """``make_steppers`` builds the RK4 steppers of the parameter set: the generated
        Python ones (:func:`.rk4_steppers.make_steppers`, the default) or the C ones of
        :class:`.rk4_native.NativeSteppers`, which give the same results bit for bit."""
        self.params = (params if params is not None else PlantParameters()).validate()
        p = self.params
        self._rhs = make_rhs(p)
        self.make_steppers = make_steppers if make_steppers is not None else python_steppers
        self._static_step, self._spool_step = self.make_steppers(p)
        self._u_max = p.u_max
        self._Kv = p.Kv
        self._xv_lim = p.spool_limit()
        self._static = p.omega_v <= 0.0
        self._w2 = p.omega_v * p.omega_v
        self._two_zw = 2.0 * p.zeta_v * p.omega_v
        self._h_max = p.h_max
        self._p0 = p.p0
        self._eps = p.A2 / p.A1
        self._h_cached = -1.0
        self._n_cached = 1
        # bound of the pressure rates' sensitivity: beta_e (kq |xe| g_max + Ci + Ce) / V
        self._beta = p.beta_e
        self._kq_g = (p.Cd * p.w * math.sqrt(2.0 / p.rho) * (1.25 / math.sqrt(p.dp_lam))
                      if p.dp_lam > 0.0 else 0.0)
        self._leak_sum = p.Ci + p.Ce
        self._V10, self._A1, self._V20, self._A2 = p.V10, p.A1, p.V20, p.A2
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
        u_max = self._u_max
        us = u_max if u > u_max else (-u_max if u < -u_max else u)
        return self._Kv * us

    def static_spool(self, u: float) -> float:
        """Spool position of the static valve: Kv sat(u) limited to +/- the spool stroke."""
        xv = self.spool_command(u)
        lim = self._xv_lim
        return lim if xv > lim else (-lim if xv < -lim else xv)

    def _clip_spool(self, xv: float) -> float:
        """Spool opening seen by the orifices: ``xv`` limited to +/- the spool stroke, m."""
        lim = self._xv_lim
        return lim if xv > lim else (-lim if xv < -lim else xv)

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

    def pressure_stiffness(self, x: float, xe_abs: float) -> float:
        """Upper bound (1/s) of |d(dp_i/dt)/dp_i| at position ``x`` and opening ``xe_abs``.

        The regularised root's slope is at most g_max = 1.25/sqrt(dp_lam) (at zero drop),
        so lam = beta_e (kq xe_abs g_max + Ci + Ce) / min(V1, V2). It is large when the
        valve is wide open; a drop near zero (an open valve stalled against a load or an
        end stop) reaches it, so the RK4 substeps are shortened to keep hs lam <= 2
        (:func:`stiff_substeps`). With dp_lam = 0 (pure square-root law, unbounded slope)
        the orifice term is left out and only h_max limits the substep.
        """
        V1 = self._V10 + self._A1 * x
        V2 = self._V20 - self._A2 * x
        V = V1 if V1 < V2 else V2
        if V <= 0.0:
            return math.inf
        return self._beta * (self._kq_g * xe_abs + self._leak_sum) / V

    # ----------------------------------------------------------------------------------
    def advance(self, t: float, h: float, u: float, F_ext: float) -> tuple[float, ...]:
        """Integrate from ``t`` to ``t + h`` (s) with inputs ``u`` (V), ``F_ext`` (N) held;
        return the outputs at the end, :data:`OUTPUT_NAMES` order: ``(x, v, a, p1, p2, pL,
        q1, q2, xv, F_spring)`` (m, m/s, m/s2, Pa, Pa, Pa, m3/s, m3/s, m, N), the values of
        the attributes of those names.

        Classical RK4 with n equal substeps hs = h/n, n = max(:func:`substeps` (h, h_max),
        :func:`stiff_substeps` (h, :meth:`pressure_stiffness`)) (kept in ``last_substeps``);
        after each substep the pressures are floored at p0 and the spool is held in its
        stroke.
        Raises :class:`NonFiniteError` for a NaN/inf input or resulting state and
        ``ValueError`` for a step size that is not finite and > 0 (the plant's state is
        then left unchanged).
        """
        if u - u != 0.0 or F_ext - F_ext != 0.0:  # NaN or inf (inf - inf is NaN)
            bad_u = not math.isfinite(u)
            raise NonFiniteError("u" if bad_u else "F_ext", u if bad_u else F_ext, t)
        if h != self._h_cached:
            if not (h > 0.0 and math.isfinite(h)):
                raise ValueError(f"step size h must be finite and > 0, got {h!r} at t = {t!r} s")
            self._n_cached = substeps(h, self._h_max)
            self._h_cached = h
        # spool_command(u), inlined: xc = Kv sat(u)
        u_max = self._u_max
        xc = self._Kv * (u_max if u > u_max else (-u_max if u < -u_max else u))
        x = self.x  # (one name at a time: no tuple built and unpacked per step)
        v = self.v
        p1 = self.p1
        p2 = self.p2
        # substep rule (stiff_substeps(h, pressure_stiffness(x, xe_abs)) inlined), RK4
        # substeps and outputs: the generated steppers (rk4_steppers; docs/plant.md 4-8)
        if self._static:
            lim = self._xv_lim
            xv = lim if xc > lim else (-lim if xc < -lim else xc)
            vxv = 0.0
            n, x, v, p1, p2, a, q1, q2, fs = self._static_step(t, h, self._n_cached, x, v, p1,
                                                               p2, xv, F_ext)
        else:
            n, x, v, p1, p2, xv, vxv, a, q1, q2, fs = self._spool_step(
                t, h, self._n_cached, x, v, p1, p2, self.xv, self.vxv, xc, F_ext)
        self.last_substeps = n
        total = x + v + p1 + p2 + xv + vxv
        if total - total != 0.0:
            for name, value in zip(STATE_NAMES, (x, v, p1, p2, xv, vxv), strict=True):
                if not math.isfinite(value):
                    raise NonFiniteError(name, value, t + h)
        self.x = x
        self.v = v
        self.p1 = p1
        self.p2 = p2
        self.xv = xv
        self.vxv = vxv
        self.t = t + h
        self.u = u
        self.F_ext = F_ext
        self._a = a  # the outputs at the end state (as _refresh would compute them)
        self._q1 = q1
        self._q2 = q2
        self._fs = fs
        self._dirty = False
        return x, v, a, p1, p2, p1 - self._eps * p2, q1, q2, xv, fs

    # ----------------------------------------------------------------------------------
    def _refresh(self) -> None:
        """Evaluate a, q1, q2, F_spring at the current state, time and last inputs."""
        xe = self.static_spool(self.u) if self._static else self._clip_spool(self.xv)
        a, _, _, q1, q2, fs = self._rhs(self.t, self.x, self.v, self.p1, self.p2, xe,
                                        self.F_ext, True)
        self._a, self._q1, self._q2, self._fs = a, q1, q2, fs
        self._dirty = False

    def derived_outputs(self) -> tuple[float, float, float, float]:
        """``(a, q1, q2, F_spring)`` at the current state in one call (the properties
        below, without a property call and dirty test each)."""
        if self._dirty:
            self._refresh()
        return self._a, self._q1, self._q2, self._fs

    @property
    def a(self) -> float:
        """Piston acceleration at the current state, m/s2 (Eq. 1)."""
        if self._dirty:
            self._refresh()
        return self._a

    @property
    def q1(self) -> float:
        """Valve flow into chamber 1, m3/s (Eq. 2)."""
        if self._dirty:
            self._refresh()
        return self._q1

    @property
    def q2(self) -> float:
        """Valve flow out of chamber 2, m3/s (Eq. 2)."""
        if self._dirty:
            self._refresh()
        return self._q2

    @property
    def F_spring(self) -> float:
        """Force of the tension-spring disturbance, N (>= 0, opposes extension)."""
        if self._dirty:
            self._refresh()
        return self._fs

    @property
    def pL(self) -> float:
        """Load pressure p1 - eps p2, Pa (Eq. 7, eps = A2/A1)."""
        return self.p1 - self._eps * self.p2
