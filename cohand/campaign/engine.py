"""Running a campaign on Dask distributed and storing results as tasks finish.

One code path for both kinds of cluster: `connect(scheduler, workers)` gives a
`distributed.Client` on an existing scheduler (``tcp://host:8786``) or on a `LocalCluster` of
`workers` single-threaded worker processes (default: one per core). Every task is submitted at
once under its own key; each result is written by this process the moment it arrives
(`CampaignStore.write_result`), so a killed campaign keeps every task that finished, and a rerun
submits only the tasks whose key has no stored result.

Workers must run the same science code as this process: every result carries the worker's
`code_version()`, and a mismatch stops the campaign with a message naming both versions.

Each run gives its tasks a fresh temporary directory on this machine, removed when the run ends:
the worker processes that see it (a LocalCluster's, or any worker started on this machine) share
their simulated robot traces there, so no trace is simulated twice
(`experiment.sim.trace_store.TraceStore`); workers elsewhere share nothing. The rows are the same
either way.
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from cohand.campaign.forkserver import (
    FORKSERVER_PRELOAD,
    single_thread_blas,
    start_forkserver,
)
from cohand.campaign.store import CampaignStore
from experiment.campaign.cells import Task, code_version, cross, tasks
from experiment.campaign.execute import TaskResult, run_task
from experiment.campaign.spec import CampaignSpec

LOCAL_WORKER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}
"""Dask settings of LocalCluster workers: no statistical profiler (it samples the running
task's stack every 10 ms) and glibc's default heap trimming (the Nanny's 64 KiB threshold
turns a simulation's short-lived arrays into system calls: about 10 % more CPU time in
`cohand simulate`). See https://distributed.dask.org/en/stable/worker-memory.html."""

_TASK_LOCK = threading.Lock()


def run_task_serialised(task: Task, trace_dir: str | None = None) -> TaskResult:
    """`run_task` (robot traces shared in `trace_dir`) under a per-process lock: a worker's
    cached robot model holds MuJoCo state, so a worker started with several threads still runs
    one task at a time (start workers with ``--nthreads 1`` and more processes for
    throughput)."""
    with _TASK_LOCK:
        return run_task(task, trace_dir)


class CampaignInterruptedError(Exception):
    """Ctrl-C during a run; what finished is stored."""

    def __init__(self, done: int, total: int) -> None:
        super().__init__(f"interrupted with {done} of {total} tasks stored")
        self.done = done
        self.total = total


class WorkerCodeMismatchError(RuntimeError):
    """A worker runs other science code than the client."""


@dataclass
class RunSummary:
    """What one `run_campaign` call did."""

    total: int
    skipped: int
    ran: int = 0
    failed: list[tuple[str, str]] = field(default_factory=list)
    superseded: int = 0
    simulated_trials: int = 0
    wall_s: float = 0.0


@contextmanager
def single_thread_blas_here() -> Iterator[None]:
    """Within the block, one BLAS thread in this process too (and the workers', as
    `single_thread_blas`). For a command that runs a campaign from its own process (`cohand
    simulate`, `cohand campaign run`, the benchmarks): its BLAS is already loaded, so only
    threadpoolctl can limit it, and otherwise OpenBLAS's idle threads spin on the cores the
    workers need after each call. The previous limits come back when the block ends."""
    from threadpoolctl import threadpool_limits

    single_thread_blas()
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def local_cluster(workers: int) -> Any:
    """A LocalCluster of `workers` single-threaded worker processes with one BLAS thread each
    and `LOCAL_WORKER_CONFIG`."""
    import logging

    import dask.config
    from distributed import LocalCluster

    single_thread_blas()
    config = dict(LOCAL_WORKER_CONFIG)
    if "forkserver" in multiprocessing.get_all_start_methods():
        config["distributed.worker.multiprocessing-method"] = "forkserver"
    with dask.config.set(config):  # read when the workers are spawned
        if config.get("distributed.worker.multiprocessing-method") == "forkserver":
            from distributed.utils import get_mp_context

            get_mp_context().set_forkserver_preload(list(FORKSERVER_PRELOAD))
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # the HTTP routes on a free port (no clash with 8787)
            silence_logs=logging.ERROR,
        )


@contextmanager
def connect(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A Dask client on `scheduler`, or on a LocalCluster of `workers` processes."""
    if scheduler is None:
        start_forkserver()  # its imports overlap this process's own
    from distributed import Client

    if scheduler is not None:
        client = Client(scheduler, timeout="30s")
        try:
            yield client
        finally:
            client.close()
        return
    cluster = local_cluster(workers if workers is not None else (os.cpu_count() or 1))
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


class Progress:
    """A one-line progress bar on a stream: done/total, elapsed and an ETA."""

    def __init__(self, total: int, done: int, stream: TextIO | None, width: int = 30) -> None:
        self.total, self.done, self.stream, self.width = total, done, stream, width
        self.start_done = done
        self.t0 = time.perf_counter()

    def step(self, n: int = 1) -> None:
        self.done += n
        self.draw()

    def draw(self) -> None:
        if self.stream is None:
            return
        elapsed = time.perf_counter() - self.t0
        ran = self.done - self.start_done
        left = self.total - self.done
        eta = f"ETA {_clock(elapsed / ran * left)}" if ran > 0 else "ETA --:--"
        filled = int(self.width * self.done / self.total) if self.total else self.width
        self.stream.write(
            f"\r[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} tasks "
            f"{_clock(elapsed)} elapsed, {eta} "
        )
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    s = round(seconds)
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


def pending_tasks(spec: CampaignSpec, store: CampaignStore) -> tuple[list[Task], int, int]:
    """(tasks still to run, tasks already stored, result files moved to superseded/)."""
    all_tasks = tasks(spec)
    by_cell: dict[str, set[str]] = {}
    for t in all_tasks:
        by_cell.setdefault(t.cell.cell_id, set()).add(t.key)
    moved = sum(store.supersede(cell_id, keys) for cell_id, keys in by_cell.items())
    done = {cell_id: store.done_keys(cell_id) for cell_id in by_cell}
    todo = [t for t in all_tasks if t.key not in done[t.cell.cell_id]]
    return todo, len(all_tasks) - len(todo), moved


def run_campaign(
    spec: CampaignSpec,
    out: Path,
    *,
    spec_text: str = "",
    scheduler: str | None = None,
    workers: int | None = None,
    stream: TextIO | None = sys.stderr,
    on_result: Callable[[TaskResult], None] | None = None,
    client: Any | None = None,
) -> RunSummary:
    """Run every task of `spec` not yet stored under `out` (see the module docstring).

    With `client` (a connected `distributed.Client`, e.g. `BackgroundCluster.client()`), the
    tasks run on it and it is left open; otherwise on `connect(scheduler, workers)`."""
    t0 = time.perf_counter()
    store = CampaignStore(out)
    cells = cross(spec)
    store.write_meta(
        {
            "name": spec.name,
            "code_version": code_version(),
            "report": {
                "window": spec.report.window,
                "power_n": list(spec.report.power_n),
                "bootstrap": spec.report.bootstrap,
                "converge_share": spec.report.converge_share,
                "seed": spec.report.seed,
            },
            "cells": [c.cell_id for c in cells],
            "spec": spec_text,
        }
    )
    store.write_cells(cells)
    todo, skipped, moved = pending_tasks(spec, store)
    summary = RunSummary(total=len(todo) + skipped, skipped=skipped, superseded=moved)
    progress = Progress(summary.total, skipped, stream)
    if not todo:
        progress.draw()
        summary.wall_s = time.perf_counter() - t0
        return summary
    from distributed import as_completed

    mine = code_version()
    given = nullcontext(client) if client is not None else connect(scheduler, workers)
    with given as dask_client, _trace_directory() as traces:
        futures = [
            dask_client.submit(
                run_task_serialised,
                t,
                traces,
                key=f"cohand-campaign-{t.key}",
                pure=False,
                retries=0,
            )
            for t in todo
        ]
        progress.draw()
        try:
            for fut in as_completed(futures):
                if fut.status == "error":
                    exc = fut.exception()
                    summary.failed.append((str(fut.key), f"{type(exc).__name__}: {exc}"))
                    progress.step()
                    continue
                result: TaskResult = fut.result()
                if result.code != mine:
                    dask_client.cancel(futures)
                    raise WorkerCodeMismatchError(
                        f"a worker runs science code {result.code}, this client {mine}; "
                        "start the workers from the same checkout"
                    )
                store.write_result(result)
                fut.release()
                summary.ran += 1
                summary.simulated_trials += result.n_simulated
                if on_result is not None:
                    on_result(result)
                progress.step()
        except KeyboardInterrupt:
            dask_client.cancel(futures)
            if stream is not None:
                stream.write("\n")
            raise CampaignInterruptedError(progress.done, summary.total) from None
    summary.wall_s = time.perf_counter() - t0
    return summary


@contextmanager
def _trace_directory() -> Iterator[str]:
    """A fresh temporary directory for the workers' shared robot traces, removed at the end.
    A task cancelled by an interruption may still be writing a trace while it is removed, so
    the removal is retried until the directory is gone (a write into a removed directory
    fails, and the store ignores it)."""
    path = tempfile.mkdtemp(prefix="cohand-traces-")
    try:
        yield path
    finally:
        for _ in range(50):
            shutil.rmtree(path, ignore_errors=True)
            if not os.path.exists(path):
                break
            time.sleep(0.02)


class BackgroundCluster:
    """A LocalCluster (as `connect(None, workers)` starts it) started on a side thread, so the
    caller can do its own set-up while the worker processes spawn.

    Use as a context manager: leaving the block (normally or on an error) closes the cluster.
    `client()` waits for the start and re-raises what the start raised. (Closing it on a side
    thread while the caller writes its outputs gains nothing: the scheduler and the nannies
    live in this process, and their shutdown competes with the caller for the interpreter.)"""

    def __init__(self, workers: int) -> None:
        start_forkserver()  # its imports overlap this process's set-up
        self._workers = workers
        self._client: Any = None
        self._cluster: Any = None
        self._error: BaseException | None = None
        self._starter = threading.Thread(
            target=self._start, name="cohand-cluster-start", daemon=True
        )
        self._starter.start()

    def _start(self) -> None:
        try:
            from distributed import Client

            self._cluster = local_cluster(self._workers)
            self._client = Client(self._cluster)
        except BaseException as exc:  # re-raised by client()
            self._error = exc

    def client(self) -> Any:
        """The connected client, once the cluster is up."""
        self._starter.join()
        if self._error is not None:
            raise self._error
        return self._client

    def __enter__(self) -> BackgroundCluster:
        return self

    def __exit__(self, *exc: object) -> None:
        self._starter.join()
        try:
            if self._client is not None:
                self._client.close()
        finally:
            if self._cluster is not None:
                self._cluster.close()


def failed_lines(failed: Sequence[tuple[str, str]], limit: int = 3) -> list[str]:
    return [f"{key}: {msg}" for key, msg in failed[:limit]]
