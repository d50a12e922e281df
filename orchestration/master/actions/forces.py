"""External load force profiles F_ext(t), N, on the time grid (summed into ``plant.F_ext``).

Sign as F_L in the paper's Eq. (1): positive opposes extension. Each function returns an
array of len(t). Steps and pulses switch exactly at the first grid point t_k >= t_on.
Each registered function is a force ``type`` of the scenario file's
``[[disturbance.force]]`` tables (see :mod:`orchestration.master.actions.registry`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from orchestration.master.actions.registry import (
    NON_NEGATIVE,
    POSITIVE,
    Registry,
    TableFileError,
    read_table,
)

#: The force profile types of a scenario file: samples of len(t), N.
FORCES = Registry("force")


@FORCES.register("step", t_on=NON_NEGATIVE)
def step(t: np.ndarray, *, value: float, t_on: float | None = None) -> np.ndarray:
    """``value`` N from ``t_on`` s on (None: from the start), zero before."""
    return np.where(t >= (0.0 if t_on is None else t_on), value, 0.0)


@FORCES.register("pulse", t_on=NON_NEGATIVE, duration=POSITIVE)
def pulse(t: np.ndarray, *, value: float, t_on: float, duration: float) -> np.ndarray:
    """``value`` N on [t_on, t_on + duration), zero elsewhere."""
    return np.where((t >= t_on) & (t < t_on + duration), value, 0.0)


@FORCES.register("sine", frequency=NON_NEGATIVE, t_on=NON_NEGATIVE)
def sine(t: np.ndarray, *, amplitude: float, frequency: float, offset: float = 0.0,
         phase: float = 0.0, t_on: float = 0.0) -> np.ndarray:
    """offset + amplitude sin(2 pi frequency (t - t_on) + phase) from ``t_on`` on; N, Hz."""
    arg = 2.0 * math.pi * frequency * (t - t_on) + phase
    return np.where(t >= t_on, offset + amplitude * np.sin(arg), 0.0)


def table(t: np.ndarray, times: Sequence[float], forces: Sequence[float]) -> np.ndarray:
    """Piecewise-linear interpolation of (times, forces), held constant outside."""
    return np.interp(t, np.asarray(times, float), np.asarray(forces, float))


@FORCES.register("table")
def table_file(t: np.ndarray, *, file: str, time_column: str = "t",
               force_column: str = "F") -> np.ndarray:
    """:func:`table` through the (time, force) columns of a CSV file with a header row
    (s, N); :class:`TableFileError` unless its times are strictly increasing (at least one
    row)."""
    times, forces = read_table(file, time_column, force_column)
    if len(times) < 1 or np.any(np.diff(times) <= 0):
        raise TableFileError(f"expected at least 1 row with strictly increasing "
                             f"{time_column}", file)
    return table(t, times, forces)
