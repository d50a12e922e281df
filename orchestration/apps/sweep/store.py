"""The on-disk store of a sweep: a manifest and a partitioned Parquet dataset.

Layout under the output directory::

    sweep.json                 what the sweep is: file, digests, every run's id and values
    manifest.jsonl             one JSON line per finished run (ok or failed), in finish order
    results/controller=C/RUN_ID.parquet   the run's recorded time series (hive-partitioned)

A run is stored as soon as it completes, by the one process that talks to the cluster: its
Parquet file first (written to a hidden temporary name, flushed, then renamed into place),
then its manifest line (appended and flushed; fsynced at most every :data:`SYNC_INTERVAL`
and when the sweep ends, :meth:`SweepStore.flush`, since one fsync here costs about as much
as a native run). A manifest line therefore always has its data, and a process killed at any
instant leaves either a complete run or none (the kernel keeps what was written; a power
loss can cost the last :data:`SYNC_INTERVAL` of lines, which ``--resume`` reruns): a
half-written line at the end of the manifest is cut off when the store is reopened, and a
Parquet file without its line is simply rewritten when that run is redone. ``--resume``
runs exactly the runs without a manifest line. Readers such as
``pandas.read_parquet(DIR / "results")`` ignore the hidden temporaries, and opening the
store removes those a killed write left behind.

The workers append the outcome of each finished run of their batch to a spool file of
that batch (``.spool/TASK``, :func:`~orchestration.apps.sweep.worker.execute_batch`): the
client reads it only when the batch's worker died, stores what it holds, and removes it
once the batch is handled. A spool is scratch, never part of the results: opening the
store removes every spool file a killed sweep left.
"""

from __future__ import annotations

import io
import json
import math
import os
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from orchestration.errors import UserInputError
from orchestration.files import atomic_write_bytes, atomic_write_text

MANIFEST_NAME = "manifest.jsonl"
#: Longest time between two fsyncs of the manifest while runs are stored [s].
SYNC_INTERVAL = 0.5
SWEEP_META_NAME = "sweep.json"
RESULTS_DIR = "results"
#: The workers' spool files of the batches in flight (see the module docstring).
SPOOL_DIR = ".spool"
#: Partition value used when the sweep names no controller (the scenario's own).
DEFAULT_CONTROLLER = "scenario"

STATUS_OK = "ok"
#: The run function raised, or the master reported an FMU error.
STATUS_ERROR = "error"
#: A NaN or infinity appeared in the results.
STATUS_NAN = "nan"
#: The worker process died while running this run (a crashing FMU).
STATUS_WORKER_DIED = "worker-died"


@dataclass
class RunRecord:
    """What is stored about one finished run (everything but the time series)."""

    run_id: str
    controller: str | None
    sample: int
    point: int
    parameters: dict[str, Any]
    status: str
    reason: str = ""
    metrics: dict[str, float | None] = field(default_factory=dict)
    passed: bool | None = None
    failed_rules: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    worker: str = ""
    attempts: int = 1
    runner_use: int = 0
    series_file: str = ""

    def to_json(self) -> str:
        """One manifest line (no newline), with non-finite numbers written as null."""
        row = {k: _finite_or_none(v) for k, v in self.__dict__.items()}
        row["metrics"] = {k: _finite_or_none(v) for k, v in self.metrics.items()}
        return json.dumps(row, separators=(",", ":"), allow_nan=False)

    @classmethod
    def from_json(cls, line: str) -> RunRecord:
        """Parse a manifest line written by :meth:`to_json`."""
        return cls(**json.loads(line))


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes, hex."""
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


class SweepStore:
    """Manifest + Parquet dataset under ``root``; only one process may write at a time."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.manifest_path = self.root / MANIFEST_NAME
        self.meta_path = self.root / SWEEP_META_NAME
        self.results_dir = self.root / RESULTS_DIR
        self.spool_dir = self.root / SPOOL_DIR
        self._synced = -math.inf  # time of the manifest's last fsync (monotonic clock)
        self._unsynced = False

    # -- opening ---------------------------------------------------------------------------

    def open(self, meta: Mapping[str, Any], resume: bool) -> dict[str, RunRecord]:
        """Prepare the directory for writing; return the runs already recorded.

        ``meta`` describes the sweep (``scenario_digest`` must match on resume). Without
        ``resume`` the directory must not hold any recorded run yet. Raises
        :class:`UserInputError`.
        """
        if self.meta_path.exists():
            old = json.loads(self.meta_path.read_text(encoding="utf-8"))
            recorded = len(self.manifest_lines())
            if not resume and recorded:
                raise UserInputError(
                    f"{self.root}: already holds a sweep with {recorded} recorded runs "
                    f"({old.get('sweep_file')}); pass --resume to finish it, or choose "
                    "another output directory")
            if old.get("scenario_digest") != meta.get("scenario_digest"):
                raise UserInputError(
                    f"{self.root}: the base scenario {meta.get('scenario_file')} changed "
                    "since this sweep began; its results would mix two scenarios, so use "
                    "another output directory")
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            self.results_dir.mkdir(exist_ok=True)
        except OSError as exc:
            raise UserInputError(f"{self.root}: cannot use as the sweep's output directory "
                                 f"({exc.strerror})") from None
        atomic_write_text(self.meta_path, json.dumps(meta, indent=1, sort_keys=True))
        self._remove_temporaries()
        self.spool_dir.mkdir(exist_ok=True)
        self._repair_manifest_tail()
        done = self.read_manifest()
        return {rid: rec for rid, rec in done.items() if self._has_data(rec)}

    def _repair_manifest_tail(self) -> None:
        """Cut a half-written last line (the writer was killed inside ``write``)."""
        if not self.manifest_path.exists():
            return
        data = self.manifest_path.read_bytes()
        if data and not data.endswith(b"\n"):
            keep = data.rfind(b"\n") + 1
            with self.manifest_path.open("r+b") as fh:
                fh.truncate(keep)
                fh.flush()
                os.fsync(fh.fileno())

    def _remove_temporaries(self) -> None:
        """Delete what a killed sweep left that is no result: the hidden temporaries of
        interrupted atomic writes (``.NAME.PID.ID.tmp``, :func:`orchestration.files.
        atomic_path`) in the store and its partitions, and the workers' spool files."""
        folders = [self.root, self.results_dir,
                   *(p for p in self.results_dir.glob("controller=*") if p.is_dir())]
        for folder in folders:
            for tmp in folder.glob(".*.tmp"):
                tmp.unlink(missing_ok=True)
        if self.spool_dir.is_dir():
            for spool in self.spool_dir.iterdir():
                spool.unlink(missing_ok=True)

    def spool_path(self, task: str) -> Path:
        """The spool file of the batch ``task`` (see the module docstring)."""
        return self.spool_dir / task

    def _has_data(self, rec: RunRecord) -> bool:
        return not rec.series_file or (self.root / rec.series_file).is_file()

    # -- writing ---------------------------------------------------------------------------

    def series_path(self, controller: str | None, run_id: str) -> Path:
        """Where a run's time series goes (a hive partition per controller)."""
        return self.results_dir / f"controller={controller or DEFAULT_CONTROLLER}" / \
            f"{run_id}.parquet"

    def record(self, rec: RunRecord, series: pd.DataFrame | bytes | None) -> None:
        """Store one finished run: its series (if any), then its manifest line.

        ``series`` is the run's time series, or the Parquet file :func:`encode_series` made
        of it (a worker encodes it, so that this process only writes the bytes)."""
        self.record_block([(rec, series)])

    def record_block(self, runs: Iterable[tuple[RunRecord, pd.DataFrame | bytes | None]]
                     ) -> None:
        """Store finished runs as :meth:`record` does one, in one block: every series
        first, then all their manifest lines in one write (a kill in between leaves
        series without their lines: those runs are simply redone)."""
        lines = []
        for rec, series in runs:
            if series is not None:
                path = self.series_path(rec.controller, rec.run_id)
                path.parent.mkdir(parents=True, exist_ok=True)
                data = series if isinstance(series, bytes) \
                    else encode_series(series, rec.run_id)
                atomic_write_bytes(path, data)
                rec.series_file = path.relative_to(self.root).as_posix()
            lines.append(rec.to_json() + "\n")
        if not lines:
            return
        with self.manifest_path.open("a", encoding="utf-8") as fh:
            fh.write("".join(lines))
            fh.flush()
            now = time.monotonic()
            self._unsynced = now - self._synced < SYNC_INTERVAL
            if not self._unsynced:
                os.fsync(fh.fileno())
                self._synced = now

    def flush(self) -> None:
        """fsync the manifest if a line was appended since the last fsync."""
        if self._unsynced and self.manifest_path.exists():
            with self.manifest_path.open("a", encoding="utf-8") as fh:
                os.fsync(fh.fileno())
            self._unsynced = False
            self._synced = time.monotonic()

    def compact(self) -> None:
        """Rewrite the manifest with one line per run (the last one wins), atomically."""
        records = self.read_manifest()
        text = "".join(rec.to_json() + "\n" for rec in records.values())
        atomic_write_text(self.manifest_path, text)

    # -- reading ---------------------------------------------------------------------------

    def read_manifest(self) -> dict[str, RunRecord]:
        """Every recorded run by id (the last line of a run wins), in first-finish order."""
        records: dict[str, RunRecord] = {}
        if not self.manifest_path.exists():
            return records
        with self.manifest_path.open(encoding="utf-8") as fh:
            for line in fh:
                if not line.endswith("\n"):
                    break  # a torn last line: not a finished run
                rec = RunRecord.from_json(line)
                records[rec.run_id] = rec
        return records

    def manifest_lines(self) -> list[str]:
        """The run ids of the manifest's complete lines, in order, repeats kept."""
        if not self.manifest_path.exists():
            return []
        with self.manifest_path.open(encoding="utf-8") as fh:
            return [json.loads(line)["run_id"] for line in fh if line.endswith("\n")]

    def manifest_frame(self, run_ids: Iterable[str] | None = None) -> pd.DataFrame:
        """The manifest as a table: one row per run, ``param.*`` and ``metric.*`` columns."""
        records = self.read_manifest()
        wanted = list(records) if run_ids is None else [r for r in run_ids if r in records]
        rows = []
        for rid in wanted:
            rec = records[rid]
            row = {k: v for k, v in rec.__dict__.items()
                   if k not in ("parameters", "metrics", "failed_rules")}
            row["failed_rules"] = "; ".join(rec.failed_rules)
            row["controller"] = rec.controller or DEFAULT_CONTROLLER
            row.update({f"param.{k}": v for k, v in rec.parameters.items()})
            row.update({f"metric.{k}": (math.nan if v is None else v)
                        for k, v in rec.metrics.items()})
            rows.append(row)
        return pd.DataFrame(rows)

    def read_series(self, run_id: str) -> pd.DataFrame:
        """One run's stored time series."""
        rec = self.read_manifest()[run_id]
        if not rec.series_file:
            raise KeyError(f"run {run_id} has no stored series")
        return pd.read_parquet(self.root / rec.series_file)


def encode_series(series: pd.DataFrame, run_id: str) -> bytes:
    """The Parquet file of a run's series as stored: a first column ``run_id``, then the
    series' columns (time first, SI units), no index."""
    frame = series.copy(deep=False)
    frame.insert(0, "run_id", run_id)
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    return buffer.getvalue()
