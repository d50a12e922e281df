"""The worker side of a sweep: one run on a Dask worker, on a runner cached per process.

A *backend* (see :class:`RunBackend`; the real one is
:class:`orchestration.apps.sweep.backend.MasterBackend`) knows how to open a runner (load the
FMUs: the expensive part) and how to run one scenario variant on it. :func:`execute_run` is
the function Dask runs: it takes the process's cached runner for the backend (opening one on
first use), runs the variant, and turns every way a run can fail into a recorded outcome:
an exception or an FMU error becomes ``error`` with the message; a NaN (reported by the
master, or a NaN or infinity left in the results or the metrics) becomes ``nan``. After a
failed run the runner is closed and the next run opens a fresh one, so a broken FMU
instance never spoils a later run. (A worker *process* that dies is handled by
the client, :mod:`orchestration.apps.sweep.engine`.)
"""

from __future__ import annotations

import io
import math
import os
import pickle
import re
import socket
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pandas as pd

from orchestration.apps.sweep.sampling import RunSpec
from orchestration.apps.sweep.store import (
    STATUS_ERROR,
    STATUS_NAN,
    STATUS_OK,
    RunRecord,
    encode_series,
)

#: A failure message that reports a NaN (the master's "plant.x is NaN at t = ...").
_NAN_WORD = re.compile(r"\bnan\b", re.IGNORECASE)


@dataclass
class BackendResult:
    """What a backend returns for one run.

    ``frame``: the recorded time series (time first, SI units), or ``None``; ``metrics``:
    scalar metrics by name; ``ok``: the run reached its stop time without an FMU error;
    ``reason``: the master's one-line message when not ok; ``passed``: the scenario's
    acceptance verdict (``None`` when it has no criteria); ``failed_rules``: the names of
    the acceptance rules that failed.
    """

    frame: pd.DataFrame | None
    metrics: dict[str, float]
    ok: bool
    reason: str = ""
    passed: bool | None = None
    failed_rules: list[str] = field(default_factory=list)


class RunBackend(Protocol):
    """How workers run scenario variants. Must be picklable (it travels to the workers)."""

    def cache_key(self) -> str:
        """Identifies the runner this backend opens (same key: the runner is reused)."""
        ...

    def open_runner(self) -> Any:
        """Load the FMUs and build a runner (once per worker process and key)."""
        ...

    def run(self, runner: Any, controller: str | None,
            overrides: dict[str, Any]) -> BackendResult:
        """Run one variant on ``runner`` (resetting its FMUs first)."""
        ...

    def close_runner(self, runner: Any) -> None:
        """Free the runner's FMU instances."""
        ...


@dataclass
class RunJob:
    """Everything a worker needs for one run (sent with the task)."""

    run: RunSpec
    backend: RunBackend
    series: bool = True
    decimate: int = 1
    attempt: int = 1


@dataclass
class RunOutcome:
    """A finished run as the worker hands it back: its record and, if stored, its series
    as the Parquet file the store writes (:func:`~orchestration.apps.sweep.store.encode_series`,
    encoded here so that the workers, not the client, pay for it)."""

    record: RunRecord
    series_parquet: bytes | None = field(default=None)

    @property
    def series(self) -> pd.DataFrame | None:
        """The stored series decoded (without the ``run_id`` column), or None."""
        if self.series_parquet is None:
            return None
        return pd.read_parquet(io.BytesIO(self.series_parquet)).drop(columns="run_id")


@dataclass
class _CachedRunner:
    runner: Any
    uses: int = 0


@dataclass
class _RunnerCache:
    """The runners of this process, one per backend key."""

    runners: dict[str, _CachedRunner] = field(default_factory=dict)
    opened: int = 0


_CACHE = _RunnerCache()
#: One run at a time per process: pythonfmu FMUs share the process's one interpreter and
#: the master's runner is not thread-safe. (The sweep's own workers have one thread; on a
#: cluster with more threads per worker the extra threads simply wait here.)
_RUN_LOCK = threading.Lock()


def cached_runner(backend: RunBackend) -> _CachedRunner:
    """This process's runner for ``backend``, opened on first use."""
    key = backend.cache_key()
    entry = _CACHE.runners.get(key)
    if entry is None:
        entry = _CachedRunner(backend.open_runner())
        _CACHE.runners[key] = entry
        _CACHE.opened += 1
    return entry


def discard_runner(backend: RunBackend) -> None:
    """Close and forget this process's runner for ``backend`` (after a failed run)."""
    entry = _CACHE.runners.pop(backend.cache_key(), None)
    if entry is not None:
        try:
            backend.close_runner(entry.runner)
        except Exception:  # noqa: BLE001 - a broken instance may fail to free; drop it
            pass


def worker_label() -> str:
    """``host:pid`` of this process: which worker ran a run."""
    return f"{socket.gethostname()}:{os.getpid()}"


def first_non_finite(frame: pd.DataFrame) -> str:
    """Describe the first NaN/inf in the numeric columns (``''`` if there is none)."""
    try:  # a float frame (every master result): one look at its values
        if np.isfinite(frame.to_numpy(dtype=np.float64, copy=False)).all():
            return ""
    except (TypeError, ValueError):
        pass
    numeric = frame.select_dtypes(include=[np.number])
    if numeric.empty:
        return ""
    values = numeric.to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if not bad.any():
        return ""
    row, col = np.argwhere(bad)[0]
    where = ""
    if "time" in frame.columns:
        where = f" at t = {float(frame['time'].iloc[row]):.6g} s"
    return f"non-finite value in {numeric.columns[col]}{where}"


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def execute_run(job: RunJob) -> RunOutcome:
    """Run one sweep variant on this worker's cached runner; never raises for a run's fault.

    Returns the run's record (status ``ok``, ``error`` or ``nan`` with the reason, metrics,
    wall time, worker, and ``runner_use``: 1 when this run opened the runner) and its time
    series, decimated to every ``job.decimate``-th row, when ``job.series`` is set.
    """
    spec = job.run
    record = RunRecord(run_id=spec.run_id, controller=spec.controller, sample=spec.sample,
                       point=spec.point, parameters=spec.parameters, status=STATUS_OK,
                       worker=worker_label(), attempts=job.attempt)
    start = time.perf_counter()
    frame: pd.DataFrame | None = None
    try:
        with _RUN_LOCK:
            entry = cached_runner(job.backend)
            entry.uses += 1
            record.runner_use = entry.uses
            result = job.backend.run(entry.runner, spec.controller, spec.parameters)
        frame = result.frame
        record.metrics = {k: float(v) for k, v in result.metrics.items()}
        record.passed = result.passed
        record.failed_rules = list(result.failed_rules)
        if not result.ok:
            record.reason = " ".join((result.reason or "run failed").split())
            record.status = STATUS_NAN if _NAN_WORD.search(record.reason) else STATUS_ERROR
        else:
            bad = first_non_finite(frame) if frame is not None else ""
            if not bad:
                bad = next((f"non-finite metric {k}" for k, v in record.metrics.items()
                            if not math.isfinite(v)), "")
            if bad:
                record.status, record.reason = STATUS_NAN, bad
    except Exception as exc:  # noqa: BLE001 - every run failure is recorded, not raised
        record.status, record.reason = STATUS_ERROR, _one_line(exc)
    record.wall_time_s = time.perf_counter() - start
    if record.status != STATUS_OK:
        with _RUN_LOCK:
            discard_runner(job.backend)
    encoded = None
    if job.series and frame is not None:
        series = frame.iloc[:: job.decimate].reset_index(drop=True) if job.decimate > 1 \
            else frame
        try:
            encoded = encode_series(series, spec.run_id)
        except Exception as exc:  # noqa: BLE001 - a series Parquet cannot hold
            record.status, record.reason = STATUS_ERROR, f"series not storable: {_one_line(exc)}"
    return RunOutcome(record, encoded)


@dataclass
class RunBatch:
    """Runs that one task executes one after the other on a worker's cached runner.

    ``spool``: a file (in the sweep's output directory) to which each finished run's
    outcome is appended the moment it is known, so that a worker process that dies in the
    middle of the batch loses only its unfinished runs (:func:`read_spool`); None, or a
    file the worker cannot write, keeps the outcomes in memory only.
    """

    jobs: list[RunJob]
    spool: str | None = None


#: A spooled outcome: its length (8 bytes, little-endian), then its pickle.
_LENGTH = struct.Struct("<Q")


def execute_batch(batch: RunBatch,
                  run_function: Callable[[RunJob], RunOutcome] = execute_run
                  ) -> list[RunOutcome]:
    """Run ``batch`` in order with ``run_function`` (per run: :func:`execute_run`), and
    return the outcomes in the batch's order.

    A run already in the spool (this batch ran before on a worker that died) is not run
    again: its spooled outcome is returned. Each new outcome is appended to the spool
    before the next run starts.
    """
    done = read_spool(batch.spool) if batch.spool else {}
    spool = None
    if batch.spool:
        try:
            spool = open(batch.spool, "ab")  # noqa: SIM115 - open for the whole batch
        except OSError:
            spool = None
    outcomes = []
    try:
        for job in batch.jobs:
            outcome = done.get(job.run.run_id)
            if outcome is None:
                outcome = run_function(job)
                if spool is not None:
                    data = pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL)
                    spool.write(_LENGTH.pack(len(data)) + data)
                    spool.flush()
            outcomes.append(outcome)
    finally:
        if spool is not None:
            spool.close()
    return outcomes


def read_spool(path: str | os.PathLike[str]) -> dict[str, RunOutcome]:
    """The outcomes spooled whole in ``path``, by run id (none if it does not exist); a
    torn last record (the writer died inside it) is left out."""
    try:
        with open(path, "rb") as handle:
            data = handle.read()
    except OSError:
        return {}
    found: dict[str, RunOutcome] = {}
    at = 0
    while at + _LENGTH.size <= len(data):
        (length,) = _LENGTH.unpack_from(data, at)
        end = at + _LENGTH.size + length
        if end > len(data):
            break
        outcome = pickle.loads(data[at + _LENGTH.size:end])
        found[outcome.record.run_id] = outcome
        at = end
    return found
