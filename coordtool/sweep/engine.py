"""Run sweep specs on Dask (a local cluster or an existing one), storing rows as runs finish."""

from __future__ import annotations

import logging
import math
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import CancelledError
from contextlib import contextmanager
from dataclasses import dataclass

import dask.config
from dask.distributed import Client, LocalCluster, as_completed

from coordtool.errors import BadConfigError, CoordtoolError
from coordtool.sweep.batch import Batch, plan_batches, run_batch
from coordtool.sweep.forkserver import ServerStart, start_worker_server
from coordtool.sweep.labels import Labels, check_labels, label_of
from coordtool.sweep.rows import RunStatus, SweepRow, failed_row
from coordtool.sweep.runner import error_text
from coordtool.sweep.spec import RunSpec
from coordtool.sweep.store import SweepStore
from coordtool.sweep.workers import prepare_workers

__all__ = [
    "ClusterOptions",
    "RunProgress",
    "local_cluster",
    "open_client",
    "run_specs",
]

_CONNECT_TIMEOUT_S = 15.0
_MP_METHOD = "distributed.worker.multiprocessing-method"


@dataclass(frozen=True, slots=True)
class ClusterOptions:
    """Where the runs go.

    Attributes:
        workers: size of the local cluster (processes, one thread each); None = one per core.
        scheduler: address of an existing Dask scheduler (``tcp://HOST:PORT``); then no
            local cluster is started.
        flush_s: longest time finished rows wait in memory before they are written.
        compact_every: parts written between two compactions into sweep.parquet.
        labels: (field, text) pairs: how messages name ``workers`` and ``scheduler``
            where not by these names, e.g. the command line's flags.
    """

    workers: int | None = None
    scheduler: str | None = None
    flush_s: float = 2.0
    compact_every: int = 30
    labels: Labels = ()

    def __post_init__(self) -> None:
        check_labels(self.labels, ("workers", "scheduler"))
        workers, scheduler = self.label("workers"), self.label("scheduler")
        if self.workers is not None and self.scheduler is not None:
            raise BadConfigError(f"{workers} and {scheduler}: choose one")
        if self.workers is not None and self.workers < 1:
            raise BadConfigError(f"{workers} {self.workers}: expected an integer >= 1")

    def label(self, name: str) -> str:
        """How messages name the field ``name``."""
        return label_of(self.labels, name)


@dataclass(frozen=True, slots=True)
class RunProgress:
    """Told after every finished run.

    Attributes:
        done: runs finished so far (this call included); total: runs submitted.
        failed: failed runs so far; last: the run that just finished.
        elapsed_s: time since the runs were submitted [s].
    """

    done: int
    total: int
    failed: int
    last: RunSpec
    elapsed_s: float = 0.0

    @property
    def runs_per_s(self) -> float:
        """Finished runs per second so far (NaN before any time has passed)."""
        return self.done / self.elapsed_s if self.elapsed_s > 0 else math.nan

    @property
    def eta_s(self) -> float:
        """Time left at the rate so far [s] (NaN while the rate is unknown)."""
        rate = self.runs_per_s
        return (self.total - self.done) / rate if rate > 0 else math.nan


@contextmanager
def open_client(options: ClusterOptions) -> Iterator[Client]:
    """A Dask client: to ``options.scheduler``, or to a new LocalCluster closed on exit.

    Raises:
        CoordtoolError: the scheduler cannot be reached.
    """
    if options.scheduler is not None:
        try:
            client = Client(options.scheduler, timeout=_CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as err:
            raise CoordtoolError(
                f"{options.label('scheduler')} {options.scheduler}: cannot connect ({err}); "
                "expected the address a running dask-scheduler prints, e.g. tcp://10.0.0.5:8786"
            ) from err
        with client:
            yield client
        return
    n_workers = options.workers or os.cpu_count() or 1
    with local_cluster(n_workers) as cluster, Client(cluster) as client:
        yield client


@contextmanager
def _children_ignore_ctrl_c() -> Iterator[None]:
    """Processes started inside ignore SIGINT (Ctrl-C reaches the whole process group):
    this process alone handles it, and closes them. Ctrl-C while they start is dropped."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _keep_our_preload() -> None:
    """Dask's ``get_mp_context``, the first time it gives the forkserver method, imports
    numpy, pandas and lz4 here to name them in the server's preload list (pandas alone is
    about 0.3 s of CPU, on the cluster's start); our server runs with its own list already."""
    import distributed.utils as dask_utils

    if getattr(dask_utils, "_forkserver_preload_set", None) is False:
        dask_utils._forkserver_preload_set = True


@contextmanager
def local_cluster(
    n_workers: int, on_server: Callable[[ServerStart], None] | None = None
) -> Iterator[LocalCluster]:
    """A LocalCluster for sweeps: worker processes with one thread each, quiet, no dashboard.

    Quiet: Dask's log lines below CRITICAL are not shown (a busy worker closed at Ctrl-C
    logs a failed heartbeat); what fails reaches the user as failed rows or one error line.

    The workers fork from a server that has coordtool's runner imported: a fork of this
    process where that is safe (``start_worker_server``; call it before any thread starts),
    else a new interpreter that imports it once. A worker restarted after a crash forks from
    it too (the start method holds while the cluster lives). The scheduler's HTTP server
    (health, metrics) takes a free port, not 8787. Closed on exit.

    Args:
        n_workers: worker processes.
        on_server: told how the workers' server was found or started (a benchmark's figure).
    """
    server = start_worker_server()
    if on_server is not None:
        on_server(server)
    _keep_our_preload()
    with dask.config.set({_MP_METHOD: "forkserver"}):
        with _children_ignore_ctrl_c():
            cluster = LocalCluster(
                n_workers=n_workers, threads_per_worker=1, processes=True,
                dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"},
                silence_logs=logging.CRITICAL,  # a worker closed mid-heartbeat logs an error
            )  # fmt: skip
        with cluster:
            yield cluster


class _Buffer:
    """Finished rows held briefly, written as one part file per flush."""

    def __init__(self, store: SweepStore, options: ClusterOptions) -> None:
        self.store, self.options = store, options
        self.rows: list[SweepRow] = []
        self.last_flush = time.monotonic()
        self.parts = 0

    def add(self, rows: Sequence[SweepRow]) -> None:
        self.rows.extend(rows)
        if time.monotonic() - self.last_flush >= self.options.flush_s:
            self.flush()

    def flush(self) -> None:
        self.store.append(self.rows)
        self.parts += bool(self.rows)
        self.rows = []
        self.last_flush = time.monotonic()
        if self.parts >= self.options.compact_every:
            self.store.compact()
            self.parts = 0


def run_specs(
    specs: Sequence[RunSpec],
    store: SweepStore,
    options: ClusterOptions,
    on_run: Callable[[RunProgress], None] | None = None,
    client: Client | None = None,
    workers: int | None = None,
) -> int:
    """Run the specs as Dask tasks (short runs batched) and store rows as they finish.

    Before anything is submitted, every worker checks it can read the sweep's files and
    builds its robots. Tasks lost with a worker are rerun by Dask; a batch that still
    cannot finish is split into single runs, and a run that cannot finish alone (e.g. it
    kills every worker it lands on) is stored as a failed run. On any exit, Ctrl-C
    included, the finished rows are written and compacted into sweep.parquet.

    Args:
        specs: the runs (ids unique).
        store: where rows go.
        options: the cluster to use.
        on_run: told after every finished run (a progress bar).
        client: an open ``dask.distributed.Client`` to use instead of ``options``.
        workers: the workers ``prepare_workers`` already made ready on ``client`` (then
            they are not checked again); None checks them here.

    Returns:
        The number of failed runs.

    Raises:
        CoordtoolError: a worker cannot read a file of the sweep (nothing is submitted).
    """
    if not specs:
        store.compact()
        return 0
    if client is None:
        with open_client(options) as own:
            return run_specs(specs, store, options, on_run, own)
    if workers is None:
        workers = prepare_workers(client, specs)
    batches = {batch.key: batch for batch in plan_batches(specs, max(1, workers))}
    buffer = _Buffer(store, options)
    failed = done = 0
    start = time.perf_counter()
    futures = [client.submit(run_batch, b.specs, key=key, pure=False)
               for key, b in batches.items()]  # fmt: skip
    pending = as_completed(futures)
    try:
        for future in pending:
            batch = batches[future.key]
            try:
                results = future.result()
            except (Exception, CancelledError) as err:  # lost for good
                future.release()
                if len(batch.specs) > 1:  # alone, the other runs of the batch may finish
                    for spec in batch.specs:
                        single = Batch(f"coordtool-sweep-{spec.run_id}-1", (spec,))
                        batches[single.key] = single
                        futures.append(client.submit(run_batch, single.specs, key=single.key,
                                                     pure=False))  # fmt: skip
                        pending.add(futures[-1])
                    continue
                results = ((failed_row(batch.specs[0], f"task failed: {error_text(err)}",
                                       math.nan),),)  # fmt: skip
            future.release()
            for spec, rows in zip(batch.specs, results, strict=True):
                done += 1
                failed += any(row.status is RunStatus.FAILED for row in rows)
                buffer.add(rows)
                if on_run is not None:
                    elapsed = time.perf_counter() - start
                    on_run(RunProgress(done, len(specs), failed, spec, elapsed))
    finally:
        for future in futures:
            if not future.done():
                future.cancel()
        buffer.flush()
        store.compact()
    return failed
