"""The closed loop as a linear sampled-data system, and how it is judged.

The plant (:func:`.plant.linearize_plant`) is discretised exactly for the communication
step h with its inputs held (zero-order hold, ``control.c2d(..., "zoh")``), as the master
holds them over ``fmi2DoStep``. The controller (:func:`.laws.linear_law`) runs n = h / Ts
samples per step on the measurements of the step's start and its command drives the
plant over the same step (Gauss-Seidel, controller first: docs/interfaces.md, Timing), so
the loop has no delay beyond the hold. Sensors are ideal (x_meas = x, p_meas = p;
quantisation and noise are left out).

Broken at the plant input u, the loop gain is L(z) = -K_y(z) P_u(z), with P_u from u to
the measurements and K_y from them to u. Judged with python-control:

* gain and phase margins: ``control.stability_margins(L)``; the balanced disk margin
  alpha and the simultaneous gain [dB] and phase [deg] variations it tolerates:
  ``control.disk_margins(L)``;
* S = 1 / (1 + L), T = L / (1 + L) (``control.feedback``), the sensitivity peak
  Ms = max |S(e^{j w h})| up to the Nyquist frequency;
* the bandwidth: the first frequency where |T| falls 3 dB below its low-frequency value
  (``control.bandwidth(T)``), in Hz;
* the reference response x / x_d: the closed loop from the four reference inputs, each
  weighted by its derivative's (j w)^k, since the trajectory gives x_d and its exact
  derivatives (:meth:`LinearLoop.reference_response`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .laws import INPUTS as LAW_INPUTS
from .laws import MEASUREMENTS, REFERENCES, LinearLaw
from .plant import LinearModel

__all__ = ["LinearLoop", "close_loop"]

#: Controller measurement <- plant output (project_models.DEFAULT_CONNECTIONS, ideal
#: sensors).
SENSORS: dict[str, str] = {"x_meas": "x", "v_meas": "v", "a_meas": "a", "p1_meas": "p1",
                           "p2_meas": "p2"}


@dataclass
class LinearLoop:
    """The discretised plant, the controller and the loop built from them."""

    plant: Any        # control.StateSpace, dt = h: inputs (u, F_ext), outputs MEASUREMENTS
    controller: Any   # control.StateSpace, dt = h: inputs LAW_INPUTS, output u
    closed: Any       # control.StateSpace, dt = h: inputs (x_ref.., F_ext), outputs (x, u)
    loop_gain: Any    # L(z), SISO
    h: float
    law: LinearLaw
    model: LinearModel

    @property
    def sensitivity(self):
        """S = 1 / (1 + L)."""
        import control

        return control.feedback(1, self.loop_gain)

    @property
    def complementary(self):
        """T = L / (1 + L)."""
        import control

        return control.feedback(self.loop_gain, 1)

    def frequencies(self, n: int = 2000, f_min: float = 0.1) -> np.ndarray:
        """n log-spaced frequencies [Hz] from ``f_min`` to just below the Nyquist frequency."""
        return np.logspace(math.log10(f_min), math.log10(0.999 / (2.0 * self.h)), n)

    def response(self, sys, f: np.ndarray) -> np.ndarray:
        """The frequency response of a SISO discrete ``sys`` at ``f`` [Hz] (complex)."""
        z = np.exp(2j * np.pi * np.asarray(f) * self.h)
        return np.array([complex(np.squeeze(sys(zk))) for zk in z])

    def reference_response(self, f: np.ndarray) -> np.ndarray:
        """x / x_d at ``f`` [Hz], with the references x_d, dx_d, ddx_d, dddx_d of a sine
        x_d: H = sum_k H_k(e^{j w h}) (j w)^k."""
        w = 2.0 * np.pi * np.asarray(f)
        z = np.exp(1j * w * self.h)
        out = np.zeros(len(w), dtype=complex)
        for i, zk in enumerate(z):
            H = np.asarray(self.closed(zk))  # outputs x 5 inputs
            out[i] = sum(H[0, k] * (1j * w[i]) ** k for k in range(4))
        return out

    def bandwidth(self, f: np.ndarray) -> float:
        """The first frequency [Hz] where |T| falls 3 dB below its value at the lowest
        of ``f`` [Hz], refined between two grid points (inf if it never does). The grid
        stays below the Nyquist frequency, where ``control.bandwidth``'s search of a
        discrete system does not."""
        from scipy.optimize import brentq

        T = self.complementary
        level = abs(self.response(T, f[:1])[0]) / math.sqrt(2.0)
        mag = np.abs(self.response(T, f))
        below = np.nonzero(mag < level)[0]
        if len(below) == 0:
            return math.inf
        k = int(below[0])
        if k == 0:
            return float(f[0])
        return float(brentq(lambda x: abs(self.response(T, [x])[0]) - level, f[k - 1], f[k],
                            xtol=1e-9))

    def sensitivity_peak(self) -> tuple[float, float]:
        """(Ms, its frequency [Hz]): the largest |S| on a grid of 4000 frequencies, refined
        between the grid's neighbours (a lightly damped resonance is narrow)."""
        from scipy.optimize import minimize_scalar

        f = self.frequencies(4000)
        S = self.sensitivity
        mag = np.abs(self.response(S, f))
        k = int(np.argmax(mag))
        lo, hi = f[max(k - 1, 0)], f[min(k + 1, len(f) - 1)]
        best = minimize_scalar(lambda x: -abs(self.response(S, [x])[0]), bounds=(lo, hi),
                               method="bounded", options={"xatol": 1e-9 * hi})
        if -best.fun > mag[k]:
            return float(-best.fun), float(best.x)
        return float(mag[k]), float(f[k])

    def margins(self) -> dict[str, float]:
        """Gain margin [dB] and its frequency [Hz], phase margin [deg] and its frequency
        [Hz], the sensitivity peak Ms and its frequency [Hz], the disk margin (balanced,
        with its gain [dB] and phase [deg] margins), the bandwidth [Hz], whether
        the closed loop is stable (every pole inside the unit circle) and how many poles
        lie on it (ASMC's estimates at rest: integrators no signal drives)."""
        import control

        f = self.frequencies(4000)
        w = 2.0 * math.pi * f
        L = control.frd(self.response(self.loop_gain, f), w)
        gm, pm, _sm, w_phase, w_gain, _ws = control.stability_margins(L)
        dm, dgm, dpm = control.disk_margins(self.loop_gain, w)
        Ms, Ms_hz = self.sensitivity_peak()
        bw = self.bandwidth(f)
        poles = self.closed.poles()
        to_hz = 1.0 / (2.0 * math.pi)
        return {"gain_margin_db": _db(gm), "gain_crossover_hz": float(w_gain) * to_hz,
                "phase_margin_deg": float(pm), "phase_crossover_hz": float(w_phase) * to_hz,
                "Ms": Ms, "Ms_hz": Ms_hz, "disk_margin": float(dm),
                "disk_gain_margin_db": float(dgm), "disk_phase_margin_deg": float(dpm),
                "bandwidth_hz": bw,
                "stable": bool(np.all(np.abs(poles) < 1.0 - 1e-12)),
                "poles_on_unit_circle": int(np.sum(np.abs(np.abs(poles) - 1.0) <= 1e-12)),
                "largest_pole_magnitude": float(np.max(np.abs(poles)))}


def _db(gain: float) -> float:
    return 20.0 * math.log10(gain) if gain > 0.0 and math.isfinite(gain) else float(gain)


def close_loop(model: LinearModel, law: LinearLaw, h: float) -> LinearLoop:
    """The sampled loop of the plant ``model`` and the controller ``law`` on the
    communication step ``h`` [s] (a whole multiple n of the law's Ts)."""
    import control

    n = round(h / law.Ts)
    if n < 1 or abs(n * law.Ts - h) > 1e-9 * h:
        raise ValueError(f"communication step {h!r} s is not a whole multiple of Ts = "
                         f"{law.Ts!r} s")
    rows = [model.outputs.index(SENSORS[name]) for name in MEASUREMENTS]
    plant_c = control.ss(model.A, model.B, model.C[rows], model.D[rows])
    plant_d = control.c2d(plant_c, h, "zoh")
    plant = control.ss(plant_d.A, plant_d.B, plant_d.C, plant_d.D, h,
                       inputs=["u", "F_ext"], outputs=list(MEASUREMENTS), name="plant")
    controller = law.state_space(n)
    # the loop gain at the plant input: u -> measurements -> -u
    P_u = control.ss(plant.A, plant.B[:, :1], plant.C, plant.D[:, :1], h)
    K = controller
    K_y = control.ss(K.A, K.B[:, :5], K.C, K.D[:, :5], h)
    L = -control.series(P_u, K_y)
    closed = control.interconnect(
        [plant, controller], inplist=[*REFERENCES, "F_ext"], outlist=["x_meas", "u"],
        connections=None, inputs=[*REFERENCES, "F_ext"], outputs=["x", "u"],
        dt=h, name="loop")
    return LinearLoop(plant=plant, controller=controller, closed=closed,
                      loop_gain=control.ss(L.A, L.B, L.C, L.D, h), h=h, law=law, model=model)


assert set(LAW_INPUTS) == set(MEASUREMENTS) | set(REFERENCES)
