"""Observers of a run (the third of the master's separated parts) and real-time pacing.

Observers are called between chunks of steps (:data:`orchestration.stepping.CHUNK_STEPS`),
never inside the 1 ms loop; the record matrix itself is the master's built-in time-series
observer. :class:`ProgressBar` shows a tqdm bar once a run has taken more than a second.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from orchestration.stepping import Observer


class ProgressBar(Observer):
    """A tqdm progress bar on stderr, shown only for runs longer than ``delay`` s of wall."""

    def __init__(self, label: str = "", delay: float = 1.0):
        self.label = label
        self.delay = delay
        self.bar = None

    def on_start(self, n_steps: int) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=n_steps, desc=self.label, unit="step", delay=self.delay,
                        file=sys.stderr, leave=False, mininterval=0.2, disable=None)

    def on_chunk(self, k_done: int, record: np.ndarray) -> None:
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
