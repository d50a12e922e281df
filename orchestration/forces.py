"""External load force profiles F_ext(t), N, on the time grid (summed into ``plant.F_ext``).

Sign as F_L in the paper's Eq. (1): positive opposes extension. Each function returns an
array of len(t). Steps and pulses switch exactly at the first grid point t_k >= t_on.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def step(t: np.ndarray, value: float, t_on: float = 0.0) -> np.ndarray:
    """``value`` N from ``t_on`` s on, zero before."""
    return np.where(t >= t_on, value, 0.0)


def pulse(t: np.ndarray, value: float, t_on: float, duration: float) -> np.ndarray:
    """``value`` N on [t_on, t_on + duration), zero elsewhere."""
    return np.where((t >= t_on) & (t < t_on + duration), value, 0.0)


def sine(t: np.ndarray, amplitude: float, frequency: float, offset: float = 0.0,
         phase: float = 0.0, t_on: float = 0.0) -> np.ndarray:
    """offset + amplitude sin(2 pi frequency (t - t_on) + phase) from ``t_on`` on; N, Hz."""
    arg = 2.0 * math.pi * frequency * (t - t_on) + phase
    return np.where(t >= t_on, offset + amplitude * np.sin(arg), 0.0)


def table(t: np.ndarray, times: Sequence[float], forces: Sequence[float]) -> np.ndarray:
    """Piecewise-linear interpolation of (times, forces), held constant outside."""
    return np.interp(t, np.asarray(times, float), np.asarray(forces, float))
