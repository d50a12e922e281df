"""The RK4 hot path of :class:`.physics.HydraulicPlant`: generated, specialised steppers.

Standard library only, no FMI; bundled into ``EhssPlant.fmu`` as
``ehss_plant_core.rk4_steppers``.

A Python call of the right-hand side (argument passing, a result tuple and its unpacking)
costs about a third of the right-hand side itself, and RK4 evaluates it four times per
substep. The steppers here therefore inline the right-hand side into the four RK4 stages.
Its source is written once (:data:`RHS_STAGE`), with the very floating-point operations of
:func:`.physics.make_rhs` in the same order, so results are bit for bit those of
``make_rhs`` (tests/test_plant_hotpath.py checks both against a plain reference, and
tests/test_native_plant.py the C replica against both).

:func:`make_steppers` specialises that source to one parameter set before compiling it
(docs/plant.md, "Numerics, exactly"):

* every finite constant becomes a literal (``repr`` of a float reads back exactly), so a
  stage reads constants with ``LOAD_CONST`` instead of a closure cell;
* terms whose coefficient is exactly 0.0 (``Ce``, ``k``, ``B``) are left out: for finite
  operands ``a - 0.0*y`` equals ``a`` (up to the sign of a zero result, which no later
  operation can tell apart);
* branches that cannot depend on the state are decided once: the smoothed Coulomb
  friction exists only if ``F_c > 0``; the tension spring block (and the stage times,
  which nothing else reads) only if the spring can pull at all (``k_spring != 0`` or
  ``F_spring0 > 0``, and ``t_spring_on < t_spring_off``; otherwise ``fs <= 0`` or NaN in
  every stage, which ``make_rhs`` discards too).

Compiled steppers are cached per specialisation (:data:`CACHE_SIZE` entries), so
rebuilding a plant with the same parameters (every run of a sweep) compiles nothing.
"""

from __future__ import annotations

import linecache
import math
import re
import textwrap
from collections import OrderedDict
from collections.abc import Callable

from .parameters import PlantParameters

__all__ = ["CACHE_SIZE", "MAX_SUBSTEPS", "OUTPUT_STAGE", "RHS_STAGE", "RK4_STABLE_HL", "SUBSTEPS",
           "make_steppers", "stepper_source"]

#: Eq. (2) at stage state ({p1}, {p2}) with the spool-sign test {pos}: the drops across
#: the two metering edges and their signed regularised roots r1, r2 (docs/plant.md,
#: "Right-hand side", items 1-2). Shared by :data:`RHS_STAGE` and :data:`OUTPUT_STAGE`.
ROOTS = """\
# Eq. (2): drops across the two metering edges with the spool sign, signed regularised roots
if {pos}:
    dr1 = ps - {p1}
    dr2 = {p2} - p0
else:
    dr1 = {p1} - p0
    dr2 = ps - {p2}
if dr1 >= dp_lam:
    r1 = sqrt(dr1)
elif dr1 <= -dp_lam:
    r1 = -sqrt(-dr1)
else:
    z = dr1 * lam_inv
    r1 = sq_lam * z * (5.0 - z * z) * 0.25
if dr2 >= dp_lam:
    r2 = sqrt(dr2)
elif dr2 <= -dp_lam:
    r2 = -sqrt(-dr2)
else:
    z = dr2 * lam_inv
    r2 = sq_lam * z * (5.0 - z * z) * 0.25
"""

#: One evaluation of the right-hand side, Eqs. (2), (5), (1) (docs/plant.md "Right-hand
#: side", items 1-6), at stage time {t}, state ({x}, {v}, {p1}, {p2}) with ``cq`` = kq*xe
#: and the spool-sign test {pos}; it assigns the stage derivatives {a}, {dp1}, {dp2}.
#: Lines starting with ``@friction`` / ``@spring`` exist only when that flag holds.
RHS_STAGE = ROOTS + """\
# Eq. (5), second line sign-corrected: pressure rates (q1 = cq r1, q2 = cq r2), cavitation
leak = Ci * ({p1} - {p2})
{dp1} = beta * (cq * r1 - leak - Ce * {p1} - A1 * {v}) / (V10 + A1 * {x})
{dp2} = beta * (leak - cq * r2 - Ce * {p2} + A2 * {v}) / (V20 - A2 * {x})
if {p1} <= p0 and {dp1} < 0.0:
    {dp1} = 0.0
if {p2} <= p0 and {dp2} < 0.0:
    {dp2} = 0.0
# Eq. (1): force balance, smoothed Coulomb friction, tension spring, end stops
F = A1 * {p1} - A2 * {p2} - k * {x} - B * {v} - F_ext
@friction F -= F_c * tanh({v} * vc_inv)
@spring if t_on <= {t} < t_off:
@spring     fs = k_spring * ({x} - x_spring0) + F_spring0
@spring     if fs > 0.0:
@spring         F -= fs
if {x} > x_max:
    fst = k_stop * ({x} - x_max) + c_stop * {v}
    if fst > 0.0:
        F -= fst
elif {x} < x_min:
    fst = k_stop * (x_min - {x}) - c_stop * {v}
    if fst > 0.0:
        F += fst
{a} = F * m_inv
"""

#: The end-of-step outputs (docs/plant.md, advance 8): the same right-hand side at time
#: {t} and state ({x}, {v}, {p1}, {p2}), without the pressure rates, with the valve flows
#: ``q1``, ``q2`` (Eq. 2) and the spring force ``fs`` (0 when it does not pull), as
#: :func:`.physics.make_rhs` with ``full=True`` computes them; it assigns {a}.
OUTPUT_STAGE = ROOTS + """\
q1 = cq * r1
q2 = cq * r2
# Eq. (1): force balance, smoothed Coulomb friction, tension spring, end stops
F = A1 * {p1} - A2 * {p2} - k * {x} - B * {v} - F_ext
@friction F -= F_c * tanh({v} * vc_inv)
fs = 0.0
@spring if t_on <= {t} < t_off:
@spring     fs = k_spring * ({x} - x_spring0) + F_spring0
@spring     if fs > 0.0:
@spring         F -= fs
@spring     else:
@spring         fs = 0.0
if {x} > x_max:
    fst = k_stop * ({x} - x_max) + c_stop * {v}
    if fst > 0.0:
        F -= fst
elif {x} < x_min:
    fst = k_stop * (x_min - {x}) - c_stop * {v}
    if fst > 0.0:
        F += fst
{a} = F * m_inv
"""

#: The two steppers; ``{stage...}`` are replaced by :data:`RHS_STAGE` for that stage.
STEPPER_TEMPLATE = '''\
def static_step(t, h, n, x, v, p1, p2, xe, F_ext):
    # from t over h (s) with the static spool opening xe (m): the substep count (at least
    # n, docs/plant.md advance 4), n RK4 substeps (advance 5), the outputs at t + h (8)
    xe_abs = xe if xe >= 0.0 else -xe
{substeps}
    hh = 0.5 * hs
    hs6 = hs / 6.0
    cq = kq * xe
    pos = xe >= 0.0
    for i in range(n):
@spring         ti = t + i * hs
@spring         tm = ti + hh
{stage1}
        a2 = v + hh * b1
        xs = x + hh * v
        p1s = p1 + hh * c1
        p2s = p2 + hh * d1
{stage2}
        a3 = v + hh * b2
        xs = x + hh * a2
        p1s = p1 + hh * c2
        p2s = p2 + hh * d2
{stage3}
        a4 = v + hs * b3
@spring         ts = ti + hs
        xs = x + hs * a3
        p1s = p1 + hs * c3
        p2s = p2 + hs * d3
{stage4}
        x = x + hs6 * (v + 2.0 * a2 + 2.0 * a3 + a4)
        v = v + hs6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        p1 = p1 + hs6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
        p2 = p2 + hs6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
        if p1 < p0:
            p1 = p0
        if p2 < p0:
            p2 = p0
{outputs}
    return n, x, v, p1, p2, a, q1, q2, fs


def spool_step(t, h, n, x, v, p1, p2, xv, vxv, xc, F_ext):
    # from t over h (s), second-order spool towards xc (m): the substep count (at least n,
    # docs/plant.md advance 3-4), n RK4 substeps over six states (advance 6), the outputs
    # at t + h (8)
    xe_abs = abs(xv) + abs(vxv) * h
    if abs(xc) > xe_abs:
        xe_abs = abs(xc)
    if xe_abs > lim:
        xe_abs = lim
{substeps}
    hh = 0.5 * hs
    hs6 = hs / 6.0
    for i in range(n):
@spring         ti = t + i * hs
@spring         tm = ti + hh
        xe = lim if xv > lim else (-lim if xv < -lim else xv)
        cq = kq * xe
{stage1}
        f1 = w2 * (xc - xv) - two_zw * vxv
        a2 = v + hh * b1
        e2 = vxv + hh * f1
        s = xv + hh * vxv
        xe = lim if s > lim else (-lim if s < -lim else s)
        cq = kq * xe
        xs = x + hh * v
        p1s = p1 + hh * c1
        p2s = p2 + hh * d1
{stage2}
        f2 = w2 * (xc - s) - two_zw * e2
        a3 = v + hh * b2
        e3 = vxv + hh * f2
        s = xv + hh * e2
        xe = lim if s > lim else (-lim if s < -lim else s)
        cq = kq * xe
        xs = x + hh * a2
        p1s = p1 + hh * c2
        p2s = p2 + hh * d2
{stage3}
        f3 = w2 * (xc - s) - two_zw * e3
        a4 = v + hs * b3
        e4 = vxv + hs * f3
        s = xv + hs * e3
        xe = lim if s > lim else (-lim if s < -lim else s)
        cq = kq * xe
@spring         ts = ti + hs
        xs = x + hs * a3
        p1s = p1 + hs * c3
        p2s = p2 + hs * d3
{stage4}
        f4 = w2 * (xc - s) - two_zw * e4
        x = x + hs6 * (v + 2.0 * a2 + 2.0 * a3 + a4)
        v = v + hs6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        p1 = p1 + hs6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
        p2 = p2 + hs6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
        xv = xv + hs6 * (vxv + 2.0 * e2 + 2.0 * e3 + e4)
        vxv = vxv + hs6 * (f1 + 2.0 * f2 + 2.0 * f3 + f4)
        if p1 < p0:
            p1 = p0
        if p2 < p0:
            p2 = p0
        if xv > lim:
            xv = lim
            if vxv > 0.0:
                vxv = 0.0
        elif xv < -lim:
            xv = -lim
            if vxv < 0.0:
                vxv = 0.0
    xe = lim if xv > lim else (-lim if xv < -lim else xv)
    cq = kq * xe
{outputs}
    return n, x, v, p1, p2, xv, vxv, a, q1, q2, fs
'''

#: The substep rule (docs/plant.md, advance 4), given the opening bound ``xe_abs`` (m) and
#: the accuracy count ``n`` = ceil(h/h_max): the pressure-stiffness count of
#: :func:`.physics.stiff_substeps` when it is larger; then ``hs`` and ``t_end``.
SUBSTEPS = """\
V1 = V10 + A1 * x
V2 = V20 - A2 * x
V = V1 if V1 < V2 else V2
if V > 0.0:
    r = h * (beta * (kq_g * xe_abs + leak_sum) / V) / RK4_STABLE_HL
    if r > n:
        n = MAX_SUBSTEPS if r >= MAX_SUBSTEPS else ceil(r - 1e-9)
else:
    n = MAX_SUBSTEPS
hs = h / n
t_end = t + h
"""

#: Terms left out when their coefficient is exactly 0.0: (constant, template text).
_ZERO_TERMS: tuple[tuple[str, str], ...] = (
    ("Ce", " - Ce * {p1}"), ("Ce", " - Ce * {p2}"), ("k", " - k * {x}"), ("B", " - B * {v}"))
#: Stage variable names: time, x, v, p1, p2 of RK4 stages 1..4.
_STAGE_NAMES = (("ti", "x", "v", "p1", "p2"), ("tm", "xs", "a2", "p1s", "p2s"),
                ("tm", "xs", "a3", "p1s", "p2s"), ("ts", "xs", "a4", "p1s", "p2s"))
_FLAG_LINE = re.compile(r"^@(\w+) ?(.*)$")
_NAME = re.compile(r"(?<![\w.])([A-Za-z_]\w*)(?!\w)")

#: RK4's stability bound used on the real axis (the exact limit is about 2.785).
RK4_STABLE_HL = 2.0
#: Largest number of substeps per step (a cap against a runaway stiffness estimate).
MAX_SUBSTEPS = 10000

#: Number of compiled specialisations kept (least recently used dropped first).
CACHE_SIZE = 64
_cache: OrderedDict[tuple, tuple[Callable[..., tuple], Callable[..., tuple]]] = OrderedDict()


def _constants(p: PlantParameters) -> dict[str, float]:
    """The steppers' constants of the parameter set ``p``, computed as
    :func:`.physics.make_rhs` computes them."""
    dp_lam = p.dp_lam
    return {
        "A1": p.A1, "A2": p.A2, "m_inv": 1.0 / p.m, "B": p.B, "k": p.k, "F_c": p.F_c,
        "vc_inv": 1.0 / p.v_c, "ps": p.ps, "p0": p.p0, "beta": p.beta_e, "Ci": p.Ci,
        "Ce": p.Ce, "V10": p.V10, "V20": p.V20, "dp_lam": dp_lam,
        "sq_lam": math.sqrt(dp_lam), "lam_inv": 1.0 / dp_lam if dp_lam > 0.0 else 0.0,
        "kq": p.Cd * p.w * math.sqrt(2.0 / p.rho), "x_min": p.x_min, "x_max": p.x_max,
        "k_stop": p.k_stop, "c_stop": p.c_stop, "k_spring": p.k_spring,
        "x_spring0": p.x_spring0, "F_spring0": p.F_spring0, "t_on": p.t_spring_on,
        "t_off": p.t_spring_off, "lim": p.spool_limit(), "w2": p.omega_v * p.omega_v,
        "two_zw": 2.0 * p.zeta_v * p.omega_v,
        # the stiffness bound's factors (HydraulicPlant.pressure_stiffness)
        "kq_g": (p.Cd * p.w * math.sqrt(2.0 / p.rho) * (1.25 / math.sqrt(p.dp_lam))
                 if p.dp_lam > 0.0 else 0.0),
        "leak_sum": p.Ci + p.Ce,
        "RK4_STABLE_HL": RK4_STABLE_HL,
    }


def _flags(p: PlantParameters) -> dict[str, bool]:
    """The state-independent branch decisions of ``p`` (see the module docstring)."""
    return {"friction": p.F_c > 0.0,
            "spring": (p.k_spring != 0.0 or p.F_spring0 > 0.0)
            and p.t_spring_on < p.t_spring_off}


def _select(text: str, flags: dict[str, bool]) -> str:
    """``text`` with each ``@flag`` line kept (marker removed) iff ``flags[flag]``."""
    out = []
    for line in text.splitlines():
        indent = len(line) - len(line.lstrip(" "))
        match = _FLAG_LINE.match(line[indent:])
        if match is None:
            out.append(line)
        elif flags[match.group(1)]:
            out.append(" " * indent + match.group(2))
    return "\n".join(out) + "\n"


def _literal(value: float) -> str:
    """A Python literal that reads back as exactly ``value`` (finite)."""
    text = repr(float(value))
    return f"({text})" if text.startswith("-") else text


def stepper_source(p: PlantParameters) -> str:
    """Python source of ``static_step`` and ``spool_step`` specialised to ``p`` (validated)."""
    constants = _constants(p)
    flags = _flags(p)
    stage, output = RHS_STAGE, OUTPUT_STAGE
    for name, term in _ZERO_TERMS:
        if constants[name] == 0.0:
            stage, output = stage.replace(term, ""), output.replace(term, "")
    stage, output = _select(stage, flags), _select(output, flags)

    def stages(pos: str) -> dict[str, str]:
        parts = {}
        for k, (t, x, v, p1, p2) in enumerate(_STAGE_NAMES, start=1):
            body = stage.format(t=t, x=x, v=v, p1=p1, p2=p2, pos=pos, a=f"b{k}",
                                dp1=f"c{k}", dp2=f"d{k}")
            parts[f"stage{k}"] = textwrap.indent(body, " " * 8).rstrip("\n")
        body = output.format(t="t_end", x="x", v="v", p1="p1", p2="p2", pos=pos, a="a")
        parts["outputs"] = textwrap.indent(body, " " * 4).rstrip("\n")
        return parts

    parts_substeps = textwrap.indent(SUBSTEPS, " " * 4).rstrip("\n")
    head, tail = STEPPER_TEMPLATE.split("\n\ndef spool_step", 1)
    source = (_select(head, flags).format(substeps=parts_substeps, **stages("pos"))
              + "\n\ndef spool_step"
              + _select(tail, flags).format(substeps=parts_substeps, **stages("xe >= 0.0")))
    literals = {name: _literal(value) for name, value in constants.items()
                if math.isfinite(value)}

    def substitute(line: str) -> str:
        code, hash_, comment = line.partition("#")
        code = _NAME.sub(lambda m: literals.get(m.group(1), m.group(1)), code)
        return code + hash_ + comment

    return "\n".join(substitute(line) for line in source.splitlines()) + "\n"


def make_steppers(p: PlantParameters) -> tuple[Callable[..., tuple], Callable[..., tuple]]:
    """``(static_step, spool_step)`` specialised to the parameter set ``p`` (validated).

    ``static_step(t, h, n_h, x, v, p1, p2, xe, F_ext) -> (n, x, v, p1, p2, a, q1, q2, fs)``:
    one step of h (s) from t (s) with the static spool opening ``xe`` (m, already limited)
    and the load ``F_ext`` (N): n = max(n_h, stiffness count) RK4 substeps (docs/plant.md,
    advance 4-5; ``n_h`` = ceil(h/h_max)) with the pressure floor after each, then the
    outputs a (m/s2), q1, q2 (m3/s), F_spring (N) at t + h (advance 8).
    ``spool_step(t, h, n_h, x, v, p1, p2, xv, vxv, xc, F_ext) -> (n, x, v, p1, p2, xv, vxv,
    a, q1, q2, fs)``: the same over six states with the second-order spool driven towards
    ``xc`` (m) (advance 3-4, 6).
    """
    constants = _constants(p)
    key = (tuple(constants.values()), tuple(_flags(p).values()))
    steppers = _cache.get(key)
    if steppers is not None:
        _cache.move_to_end(key)
        return steppers
    source = stepper_source(p)
    filename = f"<ehss RK4 steppers {abs(hash(key)):x}>"
    # registered so that tracebacks and debuggers show the generated lines
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    namespace: dict = {"sqrt": math.sqrt, "tanh": math.tanh, "ceil": math.ceil,
                       "MAX_SUBSTEPS": MAX_SUBSTEPS, "__builtins__": __builtins__}
    namespace.update((name, value) for name, value in constants.items()
                     if not math.isfinite(value))
    exec(compile(source, filename, "exec"), namespace)  # our own generated source
    steppers = (namespace["static_step"], namespace["spool_step"])
    _cache[key] = steppers
    if len(_cache) > CACHE_SIZE:
        _cache.popitem(last=False)
    return steppers
