"""The Dask cluster a sweep runs on: an embedded LocalCluster, or an existing scheduler.

The embedded cluster has one single-threaded worker *process* per core on 127.0.0.1 (FMUs
loaded through pythonfmu share their process's interpreter, so processes, not threads, are
what run in parallel), no dashboard and no worker profiler, and a scheduler that marks a
task as failed the first time its worker dies (``allowed_failures=0``): the sweep engine,
not the scheduler, decides which run killed the worker (see
:mod:`orchestration.apps.sweep.engine`). A worker that dies is restarted by its nanny, and
the cluster waits for it however long that takes (:data:`LOST_WORKER_TIMEOUT`).

:class:`ClusterStart` opens the client in a background thread, so that a sweep starts its
cluster while it checks its runs, and closes it in the background while it writes its
summary.
"""

from __future__ import annotations

import importlib
import logging
import os
import re
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import ExitStack, contextmanager

import dask
from distributed import Client, LocalCluster

from orchestration.errors import UserInputError

#: How long the embedded cluster waits for a worker that left the scheduler to come back
#: before it closes that worker's nanny (Dask's ``distributed.deploy.lost-worker-timeout``,
#: 15 s by default). A worker process that dies (a crashing FMU) is restarted by its
#: nanny, which on a loaded machine can take longer than 15 s; the cluster then closed the
#: nanny, and with it the restarted worker and the run it had just been given, which the
#: sweep recorded as ``worker-died``. The nanny restarts every worker that dies, so the
#: embedded cluster never gives one up while it runs.
LOST_WORKER_TIMEOUT = "7 days"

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
    # dashboard that is not there, about a fifth of a native run's CPU time; and no
    # closing of a worker that is being restarted (LOST_WORKER_TIMEOUT): read when a
    # worker leaves, so it holds while the cluster lives
    with dask.config.set({"distributed.worker.profile.enabled": False,
                          "distributed.deploy.lost-worker-timeout": LOST_WORKER_TIMEOUT}):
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


#: What a sweep's workers import before the first task arrives: the worker side of a run
#: (the master, the scenario layer, pandas), so that the first batch does not pay for it.
WORKER_MODULES = ("orchestration.apps.sweep.worker", "orchestration.apps.sweep.backend",
                  "orchestration.api")


def import_modules(names: Sequence[str]) -> int:
    """Import ``names`` in this process (run on each worker); returns how many."""
    for name in names:
        importlib.import_module(name)
    return len(names)


class ClusterStart:
    """:func:`open_client` entered in a background thread, and left in one.

    The caller goes on (checking the sweep's runs) while the cluster starts; then
    :meth:`client` waits for it and returns the connected client, or raises what opening
    it raised (a :class:`UserInputError` for a bad ``--scheduler``). Once the workers are
    up they import ``warm`` (:data:`WORKER_MODULES`), still in the background.
    :meth:`close_in_background` leaves the context in the same background thread and
    returns at once; :meth:`close` also waits for it. Use it as a context manager, which
    closes and waits on exit.
    """

    def __init__(self, scheduler: str | None = None, n_workers: int | None = None,
                 warm: Sequence[str] = WORKER_MODULES) -> None:
        self._stack = ExitStack()
        self._thread = ThreadPoolExecutor(1, thread_name_prefix="ehss-cluster")
        self._opened: Future[Client] = self._thread.submit(self._open, scheduler,
                                                           n_workers, tuple(warm))
        self._closed: Future[None] | None = None

    def _open(self, scheduler: str | None, n_workers: int | None,
              warm: tuple[str, ...]) -> Client:
        client = self._stack.enter_context(open_client(scheduler, n_workers))
        if warm:
            try:  # a head start only: a worker that cannot import them fails its tasks
                client.run(import_modules, warm)
            except Exception:  # noqa: BLE001 - and says why there, per run
                pass
        return client

    def client(self) -> Client:
        """The connected client, once the cluster is up."""
        return self._opened.result()

    def close_in_background(self) -> None:
        """Start closing the client (and the cluster it owns); return at once."""
        if self._closed is None:
            self._closed = self._thread.submit(self._stack.close)
            self._thread.shutdown(wait=False)

    def close(self) -> None:
        """Close the client (and the cluster it owns), and wait until it is closed."""
        self.close_in_background()
        assert self._closed is not None
        self._closed.result()

    def __enter__(self) -> ClusterStart:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
