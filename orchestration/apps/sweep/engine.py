"""The client side of a sweep: submit the missing runs, store each as it completes.

Algorithm (:func:`execute_sweep`):

1. Open the store; the runs without a manifest line are the ones to do (``--resume``).
2. Submit them all to the cluster (the scheduler queues them); store each outcome the
   moment it arrives, in completion order, and advance the progress bar.
3. A worker process that dies (a crashing FMU) takes with it the run it was executing *and*
   any run the scheduler had already assigned to it, and the scheduler cannot tell which
   one crashed. Every run whose worker died is therefore only a *suspect*: once every other
   run is done, the suspects are run again one at a time, with nothing else in flight. A
   suspect that kills its worker again, alone, is recorded as ``worker-died``; an innocent
   one simply completes. No run is lost and none is blamed for another's crash.

Only this process writes to the store, so there are no concurrent writers. If the cluster
itself goes away (the scheduler dies, the connection breaks), no run is blamed:
:class:`ClusterLostError` is raised and ``--resume`` finishes the sweep later.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from distributed import Client, as_completed
from distributed.client import Future
from distributed.scheduler import KilledWorker
from distributed.utils import CancelledError

from orchestration.apps.sweep.sampling import RunSpec
from orchestration.apps.sweep.store import (
    STATUS_ERROR,
    STATUS_OK,
    STATUS_WORKER_DIED,
    RunRecord,
    SweepStore,
)
from orchestration.apps.sweep.worker import RunBackend, RunJob, RunOutcome, execute_run
from orchestration.progress import Progress

#: The function a worker runs for one job (replaceable in tests, e.g. to crash a worker).
RunFunction = Callable[[RunJob], RunOutcome]


class ClusterLostError(RuntimeError):
    """The connection to the cluster broke: no run is blamed; finish with ``--resume``."""


#: What a future raises when the cluster, not the run, failed.
_CLUSTER_ERRORS = (CancelledError, OSError)


@dataclass
class SweepReport:
    """What a call to :func:`execute_sweep` did."""

    total: int
    already_done: int
    ran: int
    failed: int
    suspects: int
    wall_time_s: float


def _failure_record(run: RunSpec, status: str, reason: str, attempts: int) -> RunRecord:
    return RunRecord(run_id=run.run_id, controller=run.controller, sample=run.sample,
                     point=run.point, parameters=run.parameters, status=status,
                     reason=reason, attempts=attempts)


def _deaths(exc: KilledWorker) -> int:
    """How many workers died running the task before the scheduler gave up on it."""
    return int(getattr(exc, "allowed_failures", 0) or 0) + 1


def execute_sweep(
    client: Client,
    store: SweepStore,
    todo: Sequence[RunSpec],
    backend: RunBackend,
    *,
    total: int,
    series: bool = True,
    decimate: int = 1,
    run_function: RunFunction = execute_run,
    progress: bool = True,
    on_record: Callable[[RunRecord], Any] | None = None,
) -> SweepReport:
    """Run ``todo`` on ``client``'s cluster, storing every outcome as it completes.

    ``total`` is the size of the whole sweep (for the report). ``on_record``, if given, is
    called with each run's record right after it is stored.
    """
    start = time.perf_counter()
    failed = 0
    bar = Progress(len(todo), "sweep", "run", enabled=progress)

    def store_outcome(record: RunRecord, series: bytes | None) -> None:
        nonlocal failed
        store.record(record, series)
        if record.status != STATUS_OK:
            failed += 1
            bar.set_postfix(f"{failed} failed")
        bar.update(1)
        if on_record is not None:
            on_record(record)

    def job(run: RunSpec, attempt: int) -> RunJob:
        return RunJob(run=run, backend=backend, series=series, decimate=decimate,
                      attempt=attempt)

    suspects: list[tuple[RunSpec, int]] = []
    # Task keys unique to this call: the scheduler must never answer from an older sweep.
    token = uuid.uuid4().hex[:8]
    try:
        futures: dict[Future, RunSpec] = {}
        for run in todo:
            fut = client.submit(run_function, job(run, 1), key=f"sweep-{run.run_id}-{token}-1",
                                pure=False, retries=0)
            futures[fut] = run
        for fut in as_completed(list(futures)):
            run = futures.pop(fut)
            try:
                outcome: RunOutcome = fut.result()
            except KilledWorker as exc:
                suspects.append((run, _deaths(exc)))
                bar.set_postfix(f"{failed} failed, {len(suspects)} to run again alone")
                continue
            except _CLUSTER_ERRORS as exc:
                raise ClusterLostError(_lost(exc)) from None
            except Exception as exc:  # noqa: BLE001 - e.g. a result that fails to unpickle
                store_outcome(_failure_record(run, STATUS_ERROR, _one_line(exc), 1), None)
                continue
            finally:
                fut.release()
            store_outcome(outcome.record, outcome.series_parquet)

        for run, deaths in suspects:
            fut = client.submit(run_function, job(run, 2), key=f"sweep-{run.run_id}-{token}-solo",
                                pure=False, retries=0)
            try:
                outcome = fut.result()
            except KilledWorker as exc:
                reason = (f"the worker process died running this run alone "
                          f"({deaths + _deaths(exc)} worker deaths in all)")
                store_outcome(_failure_record(run, STATUS_WORKER_DIED, reason, 2), None)
                continue
            except _CLUSTER_ERRORS as exc:
                raise ClusterLostError(_lost(exc)) from None
            except Exception as exc:  # noqa: BLE001
                store_outcome(_failure_record(run, STATUS_ERROR, _one_line(exc), 2), None)
                continue
            finally:
                fut.release()
            store_outcome(outcome.record, outcome.series_parquet)
    finally:
        bar.close()
        store.flush()
    return SweepReport(total=total, already_done=total - len(todo), ran=len(todo),
                       failed=failed, suspects=len(suspects),
                       wall_time_s=time.perf_counter() - start)


def _lost(exc: BaseException) -> str:
    return (f"lost the Dask cluster ({_one_line(exc)}); every finished run is stored; "
            "finish the sweep with --resume")


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def sweep_meta(spec_file: Path, scenario_file: Path, scenario_digest: str,
               runs: Sequence[RunSpec], extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``sweep.json`` content: what the sweep is, and every run's id and values."""
    meta: dict[str, Any] = {
        "sweep_file": str(spec_file),
        "scenario_file": str(scenario_file),
        "scenario_digest": scenario_digest,
        "runs": [{"run_id": r.run_id, "controller": r.controller, "sample": r.sample,
                  "point": r.point, "parameters": r.parameters} for r in runs],
    }
    meta.update(extra or {})
    return meta
