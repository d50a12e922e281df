"""The plant linearised at an operating point: A, B, C, D by complex-step differentiation of
the readable reference ``plant_fmu/physics.py`` (exact to rounding, see
:mod:`.complex_step`).

    d(dy)/dt = A dy + B dw,    dz = C dy + D dw

with the state y = [x, v, p1, p2] (and [xv, vxv] when the spool has dynamics,
``omega_v`` > 0), the inputs w = [u, F_ext] and the outputs z = [x, v, a, p1, p2, pL, q1,
q2] (:data:`OUTPUTS`), deviations from the operating point, SI units (m, m/s, Pa, m, m/s;
V, N; m, m/s, m/s^2, Pa, Pa, Pa, m^3/s, m^3/s). The right-hand side is
``HydraulicPlant.derivatives`` (Eqs. 1, 2, 5 and the spool of Eq. 3), the outputs those of
``make_rhs(..., full=True)`` and Eq. (7).

The valve's orifice equations switch branch where the spool opening xe changes sign (Eq. 2:
which chamber meets the supply): the flow gain dq/dxe differs on the two sides, a kink at
the null. ``spool_null="branch"`` (the default) linearises on the branch the point lies in.
``other_branch`` = w > 0 is for small motions about rest, where the spool sits within a
few micrometres of the null (the leakage's opening) and the sines of the valve command
cross it: the Jacobian is (1 - w) J_P + w J_O, J_P the one-sided Jacobian of the point's
branch at its opening xe0 and J_O the other branch's at the mirror opening -xe0 (every
other state and input as at the point). With w from the describing function of the kink
(:mod:`.describing`) this is the first-harmonic gain of the flow for a sine of the spool
about xe0; w = 1/2, the mean of the two slopes, is its limit for a swing much larger than
|xe0|.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.files import jsonable
from plant_fmu.parameters import PlantParameters
from plant_fmu.physics import HydraulicPlant, make_rhs

from .complex_step import FUNCTIONS, jacobian
from .operating_point import OperatingPoint

__all__ = ["INPUTS", "OUTPUTS", "LinearModel", "linearize_plant"]

#: The plant's inputs, in the columns of B and D.
INPUTS: tuple[str, ...] = ("u", "F_ext")
#: The plant's outputs, in the rows of C and D.
OUTPUTS: tuple[str, ...] = ("x", "v", "a", "p1", "p2", "pL", "q1", "q2")
#: The unit of each state, input and output name.
UNITS: dict[str, str] = {"x": "m", "v": "m/s", "a": "m/s^2", "p1": "Pa", "p2": "Pa",
                         "pL": "Pa", "q1": "m^3/s", "q2": "m^3/s", "xv": "m", "vxv": "m/s",
                         "u": "V", "F_ext": "N"}


@dataclass
class LinearModel:
    """A linear model: matrices A, B, C, D (SI) with the names of its states, inputs and
    outputs, and the operating point it was linearised at."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    operating_point: OperatingPoint

    @property
    def poles(self) -> np.ndarray:
        """The eigenvalues of A [1/s], sorted by their real part, then imaginary part."""
        poles = np.linalg.eigvals(self.A)
        return poles[np.lexsort((poles.imag, poles.real))]

    def state_space(self):
        """The model as a python-control ``StateSpace`` with named signals."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, states=list(self.states),
                          inputs=list(self.inputs), outputs=list(self.outputs), name="plant")

    def as_dict(self) -> dict[str, Any]:
        """The content of ``linear.json``: the matrices as nested lists, the names, the
        operating point, the poles as [re, im] pairs [1/s] and the units."""
        names = (*self.states, *self.inputs, *self.outputs)
        return {"A": self.A.tolist(), "B": self.B.tolist(), "C": self.C.tolist(),
                "D": self.D.tolist(), "states": list(self.states), "inputs": list(self.inputs),
                "outputs": list(self.outputs),
                "operating_point": self.operating_point.as_dict(),
                "poles": [[float(p.real), float(p.imag)] for p in self.poles],
                "units": {name: UNITS[name] for name in names}}

    def write_json(self, path: Path) -> Path:
        """Write :meth:`as_dict` to ``path`` (the folder made if needed)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(jsonable(self.as_dict()), indent=1) + "\n")
        return path


def linearize_plant(params: PlantParameters, point: OperatingPoint,
                    other_branch: float = 0.0) -> LinearModel:
    """A, B, C, D of the plant with parameters ``params`` at ``point`` (see the module).

    One complex-step evaluation per state and input (:func:`.complex_step.jacobian` of
    the map (y, w) -> (dy/dt, z)): every entry is the exact partial derivative of the
    reference equations, to rounding, of the branch the point lies in; ``other_branch``
    w in [0, 1]: mixed with weight w with the other branch's at the spool opening mirrored
    about the null (the module text).
    """
    if not 0.0 <= other_branch <= 1.0:
        raise ValueError(f"other_branch: expected a weight in [0, 1], got {other_branch!r}")
    plant = HydraulicPlant(params, functions=FUNCTIONS)
    static = params.omega_v <= 0.0
    states = ("x", "v", "p1", "p2") if static else ("x", "v", "p1", "p2", "xv", "vxv")
    n = len(states)
    rhs = make_rhs(params, FUNCTIONS)  # for the outputs: the flows and the acceleration
    eps = params.A2 / params.A1
    lim = params.spool_limit()
    t = point.t

    def f(args):
        y = list(args[:n])
        u, F_ext = args[n], args[n + 1]
        if static:
            dy = plant.derivatives(t, [*y, 0.0, 0.0], u, F_ext)[:4]
            xe = plant.static_spool(u)
        else:
            dy = plant.derivatives(t, y, u, F_ext)
            xe = y[4] if -lim <= y[4] <= lim else (lim if y[4] > lim else -lim)
        a, _, _, q1, q2, _ = rhs(t, y[0], y[1], y[2], y[3], xe, F_ext, True)
        return [*dy, y[0], y[1], a, y[2], y[3], y[2] - eps * y[3], q1, q2]

    y0 = [point.x, point.v, point.p1, point.p2] + ([] if static else [point.xv, point.vxv])
    J = jacobian(f, [*y0, point.u, point.F_ext])
    if other_branch > 0.0:  # the mirror opening: -u for the static valve (Kv sat(u) is
        mirror = [*y0, -point.u, point.F_ext]  # odd), -xv for the dynamic spool's state
        if not static:
            mirror = [*y0[:4], -point.xv, point.vxv, point.u, point.F_ext]
        J = (1.0 - other_branch) * J + other_branch * jacobian(f, mirror)
    return LinearModel(A=J[:n, :n], B=J[:n, n:], C=J[n:, :n], D=J[n:, n:], states=states,
                       inputs=INPUTS, outputs=OUTPUTS, operating_point=point)
