"""The Python API of sweeps: :func:`run_sweep` does what ``ehss sweep`` does.

>>> from orchestration.apps.sweep import load_sweep, run_sweep          # doctest: +SKIP
>>> outcome = run_sweep(load_sweep("scenarios/sweeps/paper_mc.toml"), "out/mc")
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from distributed import Client

from orchestration.apps.sweep.cluster import ClusterStart
from orchestration.apps.sweep.engine import RunFunction, SweepReport, execute_sweep, sweep_meta
from orchestration.apps.sweep.sampling import RunSpec, generate_runs
from orchestration.apps.sweep.spec import SweepSpec
from orchestration.apps.sweep.store import STATUS_OK, RunRecord, SweepStore
from orchestration.apps.sweep.summary import SweepSummary, write_summary
from orchestration.apps.sweep.worker import RunBackend, execute_run


@dataclass
class SweepOutcome:
    """The result of :func:`run_sweep`: what ran, the summary, and where the store is."""

    report: SweepReport
    summary: SweepSummary
    store: SweepStore
    runs: list[RunSpec]


def base_digest(spec: SweepSpec) -> str:
    """SHA-256 over the base scenario's bytes and the sweep's fixed ``set`` overrides.

    Resuming into a directory whose digest differs is refused: the stored results would
    belong to another base scenario.
    """
    h = hashlib.sha256(spec.scenario.read_bytes())
    h.update(json.dumps(spec.fixed, sort_keys=True, default=str).encode())
    return h.hexdigest()


def default_backend(spec: SweepSpec, runs: list[RunSpec]) -> RunBackend:
    """The real backend: the co-simulation master on the project's FMUs (validated)."""
    from orchestration.apps.sweep.backend import MasterBackend

    return MasterBackend.for_sweep(spec, runs)


def run_sweep(
    spec: SweepSpec,
    out_dir: Path | str,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
    backend: RunBackend | None = None,
    run_function: RunFunction = execute_run,
    client: Client | None = None,
    on_record: Callable[[RunRecord], object] | None = None,
    log: Callable[[str], object] = lambda _msg: None,
    batch: int | None = None,
) -> SweepOutcome:
    """Run (or finish, with ``resume``) the sweep ``spec`` into ``out_dir``.

    ``scheduler`` (``tcp://HOST:PORT``) uses an existing Dask cluster; otherwise a
    LocalCluster of ``workers`` processes (default one per core) is started, unless a
    connected ``client`` is given. ``retry_failed`` also reruns recorded failures.
    ``backend`` and ``run_function`` replace the master and the worker function (tests).
    ``batch``: runs per Dask task (default: :func:`~.engine.batch_size`); what is stored
    does not depend on it. A fresh sweep's own cluster starts in the background while the
    runs are checked, and stops in the background while the summary is written.
    Bad input raises :class:`~orchestration.errors.UserInputError` before anything runs.
    """
    runs = generate_runs(spec)
    if backend is None and client is None and not resume:
        # the first run of each controller is checked before the cluster starts: a sweep
        # whose every run is refused (a misspelt key, a bad fixed value) starts none
        default_backend(spec, list({r.controller: r for r in reversed(runs)}.values()))
    # a fresh sweep has runs to do: its cluster starts while the runs are checked
    cluster = ClusterStart(scheduler, workers) if client is None and not resume else None
    try:
        backend = backend if backend is not None else default_backend(spec, runs)
        store = SweepStore(Path(out_dir))
        meta = sweep_meta(spec.source, spec.scenario, base_digest(spec), runs,
                          extra={"name": spec.name, "seed": spec.seed,
                                 "sampling": spec.sampling, "fixed": spec.fixed})
        done = store.open(meta, resume=resume)
        if retry_failed:
            done = {rid: rec for rid, rec in done.items() if rec.status == STATUS_OK}
        todo = [r for r in runs if r.run_id not in done]
        log(f"sweep {spec.name}: {len(runs)} runs, {len(runs) - len(todo)} already "
            f"recorded, {len(todo)} to run")
        if todo:
            if client is None and cluster is None:
                cluster = ClusterStart(scheduler, workers)
            own = client if client is not None else cluster.client()  # type: ignore[union-attr]
            if cluster is not None:
                log(f"cluster: {len(own.scheduler_info()['workers'])} workers at "
                    f"{own.scheduler.address}")
            report = execute_sweep(own, store, todo, backend, total=len(runs),
                                   series=spec.output.series, decimate=spec.output.decimate,
                                   run_function=run_function, progress=progress,
                                   on_record=on_record, batch=batch)
        else:
            report = SweepReport(total=len(runs), already_done=len(runs), ran=0, failed=0,
                                 suspects=0, wall_time_s=0.0)
    except BaseException:
        if cluster is not None:
            cluster.close()
        raise
    if cluster is not None:  # the cluster stops while the summary is written
        cluster.close_in_background()
    try:
        store.compact()
        summary = write_summary(store, [r.run_id for r in runs], spec.name,
                                metrics=spec.summary.metrics, rank_by=spec.summary.rank_by,
                                worst=spec.summary.worst)
    finally:
        if cluster is not None:
            cluster.close()
    return SweepOutcome(report, summary, store, runs)
