"""The client side of a sweep: submit the missing runs, store each as it completes.

Algorithm (:func:`execute_sweep`):

1. Open the store; the runs without a manifest line are the ones to do (``--resume``).
2. Submit them to the cluster in batches (:func:`batch_size` runs per task, in the
   order of ``todo``; the scheduler queues them), so that a worker runs a batch back to
   back on its cached FMU instances and the scheduler's cost per task is shared by many
   runs. Store the outcomes of each batch the moment it arrives, in one block
   (:meth:`~orchestration.apps.sweep.store.SweepStore.record_block`), and advance the
   progress bar by one per run.
3. A worker process that dies (a crashing FMU) takes with it the batch it was executing
   *and* any batch the scheduler had already assigned to it, and the scheduler cannot tell
   which run crashed. The runs of a dead batch that had finished are in its spool file
   (:func:`~orchestration.apps.sweep.worker.execute_batch`): they are stored as they are.
   Every other run of it is only a *suspect*: once every other run is done, the suspects
   are run again one at a time, with nothing else in flight. A suspect that kills its
   worker again, alone, is recorded as ``worker-died``; an innocent one simply completes.
   No run is lost, none is run twice once finished, and none is blamed for another's
   crash.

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
from orchestration.apps.sweep.worker import (
    RunBackend,
    RunBatch,
    RunJob,
    RunOutcome,
    execute_batch,
    execute_run,
    read_spool,
)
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


#: The most runs in one task: about a second of native runs, so that the last batches
#: still spread over the workers and a dead worker's batch is small.
MAX_BATCH = 64
#: Batches per worker a sweep is cut into at least (load balance at the end of a sweep).
BATCHES_PER_WORKER = 4


def batch_size(runs: int, workers: int) -> int:
    """Runs per task for ``runs`` runs on ``workers`` workers: at least
    :data:`BATCHES_PER_WORKER` batches per worker, at most :data:`MAX_BATCH` runs in one,
    and 1 for a small sweep."""
    return max(1, min(MAX_BATCH, runs // (max(workers, 1) * BATCHES_PER_WORKER)))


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
    batch: int | None = None,
) -> SweepReport:
    """Run ``todo`` on ``client``'s cluster, storing every outcome as it completes.

    ``total`` is the size of the whole sweep (for the report). ``on_record``, if given, is
    called with each run's record right after it is stored. ``batch``: runs per task
    (default :func:`batch_size` for the cluster's workers); the stored results do not
    depend on it.
    """
    start = time.perf_counter()
    failed = 0
    bar = Progress(len(todo), "sweep", "run", enabled=progress)
    if batch is None:
        batch = batch_size(len(todo), len(client.scheduler_info().get("workers", {})))

    def store_outcomes(outcomes: Sequence[tuple[RunRecord, bytes | None]]) -> None:
        nonlocal failed
        store.record_block(outcomes)
        for record, _series in outcomes:
            if record.status != STATUS_OK:
                failed += 1
                bar.set_postfix(f"{failed} failed")
            bar.update(1)
            if on_record is not None:
                on_record(record)

    def store_outcome(record: RunRecord, series: bytes | None) -> None:
        store_outcomes([(record, series)])

    def job(run: RunSpec, attempt: int) -> RunJob:
        return RunJob(run=run, backend=backend, series=series, decimate=decimate,
                      attempt=attempt)

    suspects: list[tuple[RunSpec, int]] = []
    # Task keys unique to this call: the scheduler must never answer from an older sweep.
    token = uuid.uuid4().hex[:8]
    try:
        futures: dict[Future, tuple[list[RunSpec], str]] = {}
        for first in range(0, len(todo), batch):
            runs = list(todo[first:first + batch])
            key = f"sweep-{runs[0].run_id}-{token}-1"
            spool = store.spool_path(key)
            fut = client.submit(execute_batch, RunBatch([job(run, 1) for run in runs],
                                                        str(spool)),
                                run_function, key=key, pure=False, retries=0)
            futures[fut] = (runs, spool)
        for fut in as_completed(list(futures)):
            runs, spool = futures.pop(fut)
            try:
                outcomes: list[RunOutcome] = fut.result()
            except KilledWorker as exc:
                finished = read_spool(spool)  # the runs the dead batch completed
                store_outcomes([(o.record, o.series_parquet) for o in finished.values()])
                suspects.extend((run, _deaths(exc)) for run in runs
                                if run.run_id not in finished)
                bar.set_postfix(f"{failed} failed, {len(suspects)} to run again alone")
                continue
            except _CLUSTER_ERRORS as exc:
                raise ClusterLostError(_lost(exc)) from None
            except Exception as exc:  # noqa: BLE001 - e.g. a result that fails to unpickle
                store_outcomes([(_failure_record(run, STATUS_ERROR, _one_line(exc), 1), None)
                                for run in runs])
                continue
            finally:
                fut.release()
                spool.unlink(missing_ok=True)
            store_outcomes([(o.record, o.series_parquet) for o in outcomes])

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
