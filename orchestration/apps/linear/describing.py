"""The loop's response to a sine of the reference about rest, with the valve's kink at the
spool's null taken by its describing function.

At rest the leakage holds the spool a little off its null (xe0 = Kv u0, about -0.9 um in
``paper_no_load``), and the orifice equations (Eq. 2) switch branch at the null: the flow
gain dq/dxe is k_P on the point's side and k_O on the other (0.568 and 0.738 m^2/s per
edge at rest). A sine of the reference moves the spool as xe0 + A sin(w t); where A > |xe0|
it spends part of each period on the other branch, and the first harmonic of the flow is
that of a gain mixed from both (the sinusoidal-input describing function of a
piecewise-linear function whose kink is off centre):

    N = (1 - w) k_P + w k_O,    w(d) = 1/2 - (asin d + d sqrt(1 - d^2)) / pi,
    d = |xe0| / A  (w = 0 for d >= 1: the swing never crosses the null),

the fraction of the first harmonic that the other branch carries. The loop linearised
with that mix (:func:`.plant.linearize_plant`, ``other_branch=w``) gives the spool's
amplitude A = Kv |U| from its own response U of u to the reference (static valve; with
spool dynamics the spool's second-order lag of Eq. 3 scales it), so w is found by a fixed
point per frequency, from w = 1/2 (a few iterations: w moves the loop little).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .laws import LinearLaw
from .loop import LinearLoop, close_loop
from .operating_point import OperatingPoint
from .plant import linearize_plant

__all__ = ["DescribedResponse", "describing_response", "other_branch_weight"]

#: Fixed-point iterations of w per frequency, and the change of w that ends them early.
ITERATIONS, TOLERANCE = 20, 1e-6


def other_branch_weight(d: float) -> float:
    """w(d): the share of the first harmonic that the branch beyond the null carries, for
    a sine of amplitude A about a point |xe0| = d A off the null (module text)."""
    if d >= 1.0:
        return 0.0
    return 0.5 - (math.asin(d) + d * math.sqrt(1.0 - d * d)) / math.pi


@dataclass
class DescribedResponse:
    """x / x_d at ``frequencies`` [Hz] (complex ``response``), the weight ``w`` of the
    other branch and the spool amplitude ``spool_amplitude`` [m] found at each."""

    frequencies: np.ndarray
    response: np.ndarray
    w: np.ndarray
    spool_amplitude: np.ndarray


def _u_response(loop: LinearLoop, f: float) -> complex:
    """u / x_d at ``f`` [Hz] of the loop (the references of a sine, as for x)."""
    w = 2.0 * math.pi * f
    H = np.asarray(loop.closed(np.exp(1j * w * loop.h)))
    return complex(sum(H[1, k] * (1j * w) ** k for k in range(4)))


def _spool_gain(params, f: float) -> complex:
    """xe / u [m/V] of the valve at ``f`` [Hz]: Kv, with the spool's lag of Eq. 3 when it
    has dynamics (omega_v > 0)."""
    if params.omega_v <= 0.0:
        return complex(params.Kv)
    s = 2j * math.pi * f / params.omega_v
    return params.Kv / (1.0 + 2.0 * params.zeta_v * s + s * s)


def describing_response(params, point: OperatingPoint, law: LinearLaw, h: float,
                        frequencies: Sequence[float], amplitude: float) -> DescribedResponse:
    """x / x_d of the loop of ``law`` on the plant ``params`` about ``point`` (at rest) on
    the communication step ``h`` [s], for sines of the reference of ``amplitude`` [m] at
    ``frequencies`` [Hz], the valve's kink at the null by its describing function."""
    xe0 = abs(point.xv if params.omega_v > 0.0 else params.Kv * point.u)
    loops: dict[float, LinearLoop] = {}

    def loop_of(w: float) -> LinearLoop:
        key = round(w, 9)
        if key not in loops:
            loops[key] = close_loop(linearize_plant(params, point, key), law, h)
        return loops[key]

    out, weights, spools = [], [], []
    for f in frequencies:
        w, spool = 0.5, 0.0
        for _ in range(ITERATIONS):
            loop = loop_of(w)
            spool = abs(_spool_gain(params, f) * _u_response(loop, f)) * amplitude
            new = other_branch_weight(xe0 / spool if spool > 0.0 else math.inf)
            if abs(new - w) < TOLERANCE:
                w = new
                break
            w = 0.5 * (w + new)  # damped: the map is steep where the swing meets |xe0|
        loop = loop_of(w)
        out.append(complex(loop.reference_response(np.array([f]))[0]))
        weights.append(w)
        spools.append(spool)
    return DescribedResponse(np.asarray(frequencies, dtype=float), np.asarray(out),
                             np.asarray(weights), np.asarray(spools))
