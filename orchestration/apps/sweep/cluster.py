"""The Dask cluster a sweep runs on: an embedded LocalCluster, or an existing scheduler.

The embedded cluster has one single-threaded worker *process* per core on 127.0.0.1 (FMUs
loaded through pythonfmu share their process's interpreter, so processes, not threads, are
what run in parallel), no dashboard and no worker profiler, and a scheduler that marks a
task as failed the first time its worker dies (``allowed_failures=0``): the sweep engine,
not the scheduler, decides which run killed the worker (see
:mod:`orchestration.apps.sweep.engine`).
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager

import dask
from distributed import Client, LocalCluster

from orchestration.errors import UserInputError

_ADDRESS = re.compile(r"^(tcp|tls)://[A-Za-z0-9.\-\[\]:]+:\d{1,5}$")


def default_worker_count() -> int:
    """One worker per core available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@contextmanager
def open_client(scheduler: str | None = None, n_workers: int | None = None,
                connect_timeout_s: float = 10.0) -> Iterator[Client]:
    """A connected Dask client; with ``scheduler=None`` it owns a LocalCluster.

    ``scheduler`` is ``tcp://HOST:PORT`` of a running scheduler. Raises
    :class:`UserInputError` for a malformed address or one nobody answers on.
    """
    if scheduler is not None:
        if not _ADDRESS.match(scheduler):
            raise UserInputError(f"--scheduler: expected tcp://HOST:PORT, got {scheduler!r}")
        try:
            client = Client(scheduler, timeout=connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            raise UserInputError(
                f"--scheduler: no Dask scheduler answers at {scheduler} ({exc})") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=connect_timeout_s)
            except TimeoutError:
                raise UserInputError(f"--scheduler: the Dask scheduler at {scheduler} has "
                                     f"no workers") from None
            yield client
        return
    workers = n_workers or default_worker_count()
    if workers < 1:
        raise UserInputError(f"--workers: expected an integer >= 1, got {workers}")
    # no statistical profiler in the workers: it samples their stacks every 10 ms for a
    # dashboard that is not there, about a fifth of a native run's CPU time
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
            # no dashboard; its bare HTTP server on a free local port (8787 may be taken)
            scheduler_kwargs={"allowed_failures": 0, "dashboard": False,
                              "dashboard_address": "127.0.0.1:0"},
        )
    with cluster, Client(cluster) as client:
        yield client
