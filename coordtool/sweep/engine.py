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

from dask.distributed import Client, LocalCluster, as_completed

from coordtool.errors import BadConfigError, CoordtoolError
from coordtool.sweep.rows import RunStatus, SweepRow, failed_row
from coordtool.sweep.runner import error_text, run_one
from coordtool.sweep.spec import RunSpec
from coordtool.sweep.store import SweepStore

__all__ = [
    "ClusterOptions",
    "RunProgress",
    "local_cluster",
    "open_client",
    "run_specs",
    "task_key",
]

_CONNECT_TIMEOUT_S = 15.0


@dataclass(frozen=True, slots=True)
class ClusterOptions:
    """Where the runs go.

    Attributes:
        workers: size of the local cluster (processes, one thread each); None = one per core.
        scheduler: address of an existing Dask scheduler (``tcp://HOST:PORT``); then no
            local cluster is started.
        flush_s: longest time finished rows wait in memory before they are written.
        compact_every: parts written between two compactions into sweep.parquet.
    """

    workers: int | None = None
    scheduler: str | None = None
    flush_s: float = 2.0
    compact_every: int = 30

    def __post_init__(self) -> None:
        if self.workers is not None and self.scheduler is not None:
            raise BadConfigError("--workers and --scheduler: choose one")
        if self.workers is not None and self.workers < 1:
            raise BadConfigError(f"--workers {self.workers}: expected an integer >= 1")


@dataclass(frozen=True, slots=True)
class RunProgress:
    """Told after every finished run.

    Attributes:
        done: runs finished so far (this call included); total: runs submitted.
        failed: failed runs so far; last: the run that just finished.
    """

    done: int
    total: int
    failed: int
    last: RunSpec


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
                f"--scheduler {options.scheduler}: cannot connect ({err}); expected the "
                "address a running dask-scheduler prints, e.g. tcp://10.0.0.5:8786"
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


def local_cluster(n_workers: int) -> LocalCluster:
    """A LocalCluster for sweeps: worker processes with one thread each, quiet, no dashboard.

    The scheduler's HTTP server (health, metrics) takes a free port, not 8787.
    """
    with _children_ignore_ctrl_c():
        return LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True,
            dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"},
            silence_logs=logging.ERROR,
        )  # fmt: skip


def task_key(spec: RunSpec) -> str:
    """The Dask key of a run: its content id, so a resubmitted run is the same task."""
    return f"coordtool-sweep-{spec.run_id}"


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
) -> int:
    """Run every spec as one Dask task and store its rows as it finishes.

    Tasks lost with a worker are rerun by Dask; a task that still cannot finish (e.g. it
    kills every worker it lands on) is stored as a failed run. On any exit, Ctrl-C
    included, the finished rows are written and compacted into sweep.parquet.

    Args:
        specs: the runs (ids unique).
        store: where rows go.
        options: the cluster to use.
        on_run: told after every finished run (a progress bar).
        client: an open ``dask.distributed.Client`` to use instead of ``options``.

    Returns:
        The number of failed runs.
    """
    if not specs:
        store.compact()
        return 0
    if client is None:
        with open_client(options) as own:
            return run_specs(specs, store, options, on_run, own)
    by_key = {task_key(spec): spec for spec in specs}
    buffer = _Buffer(store, options)
    failed = 0
    futures = [client.submit(run_one, spec, key=task_key(spec), pure=False)
               for spec in specs]  # fmt: skip
    try:
        for done, future in enumerate(as_completed(futures), start=1):
            spec = by_key[future.key]
            try:
                rows = future.result()
            except (Exception, CancelledError) as err:  # lost for good: record, never drop
                rows = (failed_row(spec, f"task failed: {error_text(err)}", math.nan),)
            future.release()
            failed += any(row.status is RunStatus.FAILED for row in rows)
            buffer.add(rows)
            if on_run is not None:
                on_run(RunProgress(done, len(specs), failed, spec))
    finally:
        for future in futures:
            if not future.done():
                future.cancel()
        buffer.flush()
        store.compact()
    return failed
