"""Measured data of one experiment: a CSV file the rig recorded, checked against its scenario.

Columns (a header row, then one row per sample):

- ``time`` [s], on the scenario's grid (t = k step), strictly increasing, within
  [0, stop_time]; rows may skip grid points;
- ``u`` [V], the valve command the rig's controller gave;
- ``x`` [m], the measured piston position;
- optionally ``p1``, ``p2`` [Pa], the measured chamber pressures, and ``F_ext`` [N], the
  measured load force (it then drives the plant's ``F_ext`` in the re-run).

Every problem is one :class:`~orchestration.errors.UserInputError` naming the file, the
row (the line of the file: the header is row 1) and the column.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from orchestration.errors import UserInputError, shown

REQUIRED_COLUMNS = ("time", "u", "x")
OPTIONAL_COLUMNS = ("p1", "p2", "F_ext")
#: Measured signals compared with the simulated plant outputs of the same name.
FITTED_SIGNALS = ("x", "p1", "p2")
#: How far a time may sit from its grid point, in steps (a CSV's decimal rounding).
GRID_TOLERANCE = 1e-6


@dataclass(frozen=True)
class MeasuredData:
    """The checked samples of one CSV file: ``rows`` are the grid indices k (t = k step)
    of the samples, ``signals`` each column but ``time`` (SI units)."""

    path: Path
    time: np.ndarray
    rows: np.ndarray
    signals: dict[str, np.ndarray]

    @property
    def fitted(self) -> tuple[str, ...]:
        """The measured signals the fit compares (``x``, and the pressures if given)."""
        return tuple(s for s in FITTED_SIGNALS if s in self.signals)


def read_measured(path: Path, step: float, stop_time: float, scenario: str) -> MeasuredData:
    """Read and check ``path`` against a scenario (``scenario`` names its file) with the
    grid ``step`` [s] and ``stop_time`` [s]."""
    path = Path(path)
    try:
        frame = pd.read_csv(path, dtype=str, skipinitialspace=True, keep_default_na=False)
    except FileNotFoundError:
        raise UserInputError(f"{path}: no such file") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise UserInputError(f"{path}: not a CSV table with a header row "
                             f"({str(exc).strip()})") from None
    known = REQUIRED_COLUMNS + OPTIONAL_COLUMNS
    columns = _header(path)  # pandas renames a repeated name (x, x.1): read it as written
    for name in columns:
        if name not in known:
            raise UserInputError(f"{path}: row 1, column {shown(name)}: unknown column "
                                 f"(expected {', '.join(known)})")
    if len(set(columns)) != len(columns):
        dup = next(c for c in columns if columns.count(c) > 1)
        raise UserInputError(f"{path}: row 1, column {shown(dup)}: given twice")
    for name in REQUIRED_COLUMNS:
        if name not in columns:
            raise UserInputError(f"{path}: row 1, column {shown(name)}: missing (expected "
                                 f"the columns {', '.join(REQUIRED_COLUMNS)}, optionally "
                                 f"{', '.join(OPTIONAL_COLUMNS)})")
    frame.columns = columns
    if len(frame) < 2:
        raise UserInputError(f"{path}: row {len(frame) + 2}: expected at least 2 data rows, "
                             f"got {len(frame)}")
    values = {name: _numbers(path, name, frame[name]) for name in columns}
    t = values.pop("time")
    dt = np.diff(t)
    bad = np.flatnonzero(~(dt > 0))
    if bad.size:
        i = int(bad[0]) + 1
        raise UserInputError(f"{path}: row {i + 2}, column 'time': {float(t[i])!r} s is not "
                             f"after the previous row's {float(t[i - 1])!r} s (expected "
                             f"strictly increasing times)")
    k = np.rint(t / step)
    off = np.flatnonzero(np.abs(t / step - k) > GRID_TOLERANCE)
    if off.size:
        i = int(off[0])
        raise UserInputError(f"{path}: row {i + 2}, column 'time': {float(t[i])!r} s is not on "
                             f"the grid of {scenario} (a multiple of step = {step!r} s)")
    if t[0] < 0:
        raise UserInputError(f"{path}: row 2, column 'time': {float(t[0])!r} s is before the start "
                             f"of {scenario} (0 s)")
    late = np.flatnonzero(t > stop_time * (1 + 1e-12))
    if late.size:
        i = int(late[0])
        raise UserInputError(f"{path}: row {i + 2}, column 'time': {float(t[i])!r} s is after "
                             f"the end of {scenario} (stop_time = {stop_time!r} s; expected data "
                             f"spanning at most the scenario)")
    return MeasuredData(path, t, k.astype(np.int64), values)


def _header(path: Path) -> list[str]:
    """The column names of the header row, as written (stripped)."""
    import csv

    with open(path, newline="", encoding="utf-8", errors="replace") as f:
        row = next(csv.reader(f), [])
    return [name.strip() for name in row]


def _numbers(path: Path, name: str, column: pd.Series) -> np.ndarray:
    """The column as finite floats, or an error naming the first bad row."""
    out = pd.to_numeric(column, errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        i = int(bad[0])
        raise UserInputError(f"{path}: row {i + 2}, column {shown(name)}: "
                             f"{shown(column.iloc[i])} is not a finite number")
    return out
