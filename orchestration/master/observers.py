"""Observers of a run: what watches the record between chunks of steps, and the pacer.

Observers are called between chunks of :data:`orchestration.master.execution.CHUNK_STEPS`
steps, never inside the 1 ms loop, and see the record only through a read-only
:class:`RecordView`; the record matrix itself is the master's built-in time-series
observer. An observer may stop the run by raising
:class:`~orchestration.master.fmi.SimulationError` from :meth:`Observer.on_chunk`:
:class:`NanCheck`, which every run has, does so at the first NaN output.
:class:`ProgressBar` shows the run's progress once it has taken more than a second.
:class:`RealtimePacer` is the one per-step hook (it makes the run take the Python loop).
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from orchestration.master.fmi import SimulationError
from orchestration.progress import Progress


class RecordView:
    """A read-only view of a run's record: ``rows[k, j]`` is column ``columns[j]`` at
    ``times[k]`` (rows 0 .. k_done are filled when an observer is called). Valid while
    the run lasts: the runner reuses the record for its next run, so an observer that
    keeps values past ``on_end`` copies them."""

    def __init__(self, record: np.ndarray, times: np.ndarray, columns: Sequence[str] = ()):
        self.rows = record.view()
        self.rows.flags.writeable = False
        self.times = times
        self.columns = columns

    def column_name(self, index: int) -> str:
        """The name of record column ``index`` (its number when the run named none)."""
        return self.columns[index] if self.columns else str(index)


class Observer:
    """Called between chunks of steps; the base class does nothing."""

    def on_start(self, n_steps: int) -> None:
        """Before the first step."""

    def on_chunk(self, k_done: int, view: RecordView) -> None:
        """After steps up to ``k_done``; raise ``SimulationError`` to stop the run."""

    def on_end(self, k_done: int) -> None:
        """After the last step (or the failure)."""


class NanCheck(Observer):
    """Stops the run at the first recorded value that is NaN (inputs are copies)."""

    def __init__(self) -> None:
        self.k_checked = 0

    def on_start(self, n_steps: int) -> None:
        self.k_checked = 0

    def on_chunk(self, k_done: int, view: RecordView) -> None:
        self.check(view, self.k_checked + 1, k_done)
        self.k_checked = k_done

    @staticmethod
    def check(view: RecordView, k_from: int, k_to: int) -> None:
        """Raise at the first row in k_from .. k_to that holds a NaN."""
        block = view.rows[k_from:k_to + 1]
        with np.errstate(over="ignore", invalid="ignore"):  # huge finite values sum to inf
            total = np.add.reduce(block, axis=None)  # one pass, no mask: NaN if any is NaN
        if total == total:
            return
        bad = np.isnan(block)
        if bad.any():
            rows, cols = np.nonzero(bad)
            first = rows == rows[0]
            named = [view.column_name(c) for c in cols[first]]
            k = k_from + int(rows[0])
            raise SimulationError(f"{', '.join(named)} is NaN at t = {view.times[k]:.6g} s",
                                  float(view.times[k]), k)


class ProgressBar(Observer):
    """The run's :class:`~orchestration.progress.Progress` in steps, shown only once the
    run has taken more than ``delay`` s of wall time (a bar on a terminal, else a plain
    line every few seconds)."""

    def __init__(self, label: str = "", delay: float = 1.0):
        self.label = label
        self.delay = delay
        self.bar: Progress | None = None

    def on_start(self, n_steps: int) -> None:
        self.bar = Progress(n_steps, self.label, "step", delay=self.delay)

    def on_chunk(self, k_done: int, view: RecordView) -> None:
        self.bar.update(k_done - self.bar.n)

    def on_end(self, k_done: int) -> None:
        if self.bar is not None:
            self.bar.close()


class RealtimePacer:
    """Paces the loop so that step k ends no earlier than t_k / factor after the start.

    A step that ends more than one step period (h / factor) behind its deadline counts as
    an overrun; ``max_lag`` is the largest lag seen, s.
    """

    def __init__(self, times: np.ndarray, factor: float):
        self.times = times.tolist()
        self.factor = factor
        self.t0 = self.times[0]
        self.period = (self.times[1] - self.times[0]) / factor if len(self.times) > 1 else 0.0
        self.start: float | None = None
        self.overruns = 0
        self.max_lag = 0.0

    def pace(self, k: int) -> None:
        now = time.perf_counter()
        if self.start is None:
            self.start = now - self.period
        deadline = self.start + (self.times[k] - self.t0) / self.factor
        if now < deadline:
            time.sleep(deadline - now)
        else:
            lag = now - deadline
            if lag > self.period:
                self.overruns += 1
            self.max_lag = max(self.max_lag, lag)
