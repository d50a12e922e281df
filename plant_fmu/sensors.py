"""Sensor model of the plant: additive Gaussian noise, then quantisation (seeded).

Standard library only; bundled into ``EhssPlant.fmu`` as ``ehss_plant_core.sensors``.
The generator is the standard library's ``random.Random(seed)`` (MT19937) and each noise
sample is ``std * z`` with z from :meth:`SensorModel.gauss`, the Box-Muller transform of
``random.gauss`` (the same draws, the same cached second value) with the portable ``log``,
``sin`` and ``cos`` of :mod:`.ehss_math` instead of the platform's libm: the same bits on
every platform (``random.gauss`` itself differs in the last bits between libms). Noise is
drawn in the channel order x, p1, p2 and only for channels whose standard deviation is
> 0, so one seed gives one sequence.
"""

from __future__ import annotations

import math
import random

from .ehss_math import cos, log, sin

__all__ = ["SensorModel", "quantise"]

#: 2 pi as Lib/random.py writes it.
TWOPI = 2.0 * math.pi


def _floor(q: float) -> float:
    """C's ``floor``: math.floor, but inf and NaN (a resolution far below the value) stay."""
    return math.floor(q) if q - q == 0.0 else q


def quantise(y: float, res: float) -> float:
    """``y`` rounded to the nearest multiple of ``res`` (halves up): res floor(y/res + 1/2).

    ``res`` <= 0 means an ideal sensor (``y`` returned unchanged). C twin: ``sample`` in
    plant_fmu/c/plant_core.c.
    """
    if res > 0.0:
        return res * _floor(y / res + 0.5)
    return y


class SensorModel:
    """Position and pressure sensors: y_meas = quantise(y + std z, res), z ~ N(0, 1).

    Units: ``x_res``, ``x_noise`` in m; ``p_res``, ``p_noise`` in Pa. ``seed`` is an integer.
    After :meth:`sample` the attributes ``x_meas`` (m), ``p1_meas``, ``p2_meas`` (Pa) hold
    the measurements.
    """

    def __init__(self, x_res: float = 0.0, x_noise: float = 0.0, p_res: float = 0.0,
                 p_noise: float = 0.0, seed: int = 1) -> None:
        self.x_res, self.x_noise = float(x_res), float(x_noise)
        self.p_res, self.p_noise = float(p_res), float(p_noise)
        self.seed = int(seed)
        #: no noise and no quantisation: the measurements are the true values
        self._ideal = not (self.x_res > 0.0 or self.x_noise > 0.0 or self.p_res > 0.0
                           or self.p_noise > 0.0)
        self.reset()

    def reset(self) -> None:
        """Re-seed the generator and clear the measurements."""
        self._rng = random.Random(self.seed)
        self._random = self._rng.random
        self._gauss_next: float | None = None
        self.x_meas = 0.0
        self.p1_meas = 0.0
        self.p2_meas = 0.0

    def gauss(self) -> float:
        """A standard normal deviate: Lib/random.py's ``gauss(0.0, 1.0)`` (Box-Muller, the
        second value cached) with :mod:`.ehss_math`'s log, sin, cos. C twin:
        ``random_gauss`` in plant_fmu/c/plant_core.c."""
        z = self._gauss_next
        self._gauss_next = None
        if z is None:
            x2pi = self._random() * TWOPI
            g2rad = math.sqrt(-2.0 * log(1.0 - self._random()))
            z = cos(x2pi) * g2rad
            self._gauss_next = sin(x2pi) * g2rad
        return 0.0 + z * 1.0

    def sample(self, x: float, p1: float, p2: float) -> tuple[float, float, float]:
        """Measure position ``x`` (m) and pressures ``p1``, ``p2`` (Pa); return
        ``(x_meas, p1_meas, p2_meas)`` (also kept in those attributes)."""
        if self._ideal:
            self.x_meas = x
            self.p1_meas = p1
            self.p2_meas = p2
            return x, p1, p2
        g = self.gauss
        if self.x_noise > 0.0:
            x = x + self.x_noise * g()
        if self.p_noise > 0.0:
            p1 = p1 + self.p_noise * g()
            p2 = p2 + self.p_noise * g()
        xr, pr = self.x_res, self.p_res
        x_meas = self.x_meas = xr * _floor(x / xr + 0.5) if xr > 0.0 else x
        p1_meas = self.p1_meas = pr * _floor(p1 / pr + 0.5) if pr > 0.0 else p1
        p2_meas = self.p2_meas = pr * _floor(p2 / pr + 0.5) if pr > 0.0 else p2
        return x_meas, p1_meas, p2_meas

    def get_state(self) -> list:
        """JSON-serialisable state: generator state (``random.Random.getstate``'s version
        and words, with the cached second deviate of :meth:`gauss`) and the last
        measurements."""
        version, internal, _ = self._rng.getstate()
        return [version, list(internal), self._gauss_next, self.x_meas, self.p1_meas,
                self.p2_meas]

    def set_state(self, state: list) -> None:
        """Restore a state from :meth:`get_state` (so the noise sequence continues exactly)."""
        version, internal, gauss_next, xm, p1m, p2m = state
        self._rng.setstate((version, tuple(internal), None))
        self._gauss_next = gauss_next
        self.x_meas, self.p1_meas, self.p2_meas = float(xm), float(p1m), float(p2m)
