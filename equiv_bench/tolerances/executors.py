"""Where the runs of a sweep execute: any :class:`concurrent.futures.Executor`.

Sweeps and sensitivity analyses split their runs into chunks and call ``executor.map`` over
the chunks, so results come back in submission order whatever the executor and whatever
the scheduling. A chunk computes the same function of its samples wherever it runs: the
executor decides only *where*, never *what* (which simulation path a run takes is decided
by the experiment, see :func:`equiv_bench.tolerances.runs.run_path`), and a run's result does
not depend on which chunk it is in (each run of a ``mujoco.batch`` is bit-identical to a run
of its own, and the vectorised laws are elementwise).

Kinds (``--executor``):

``local`` (default)
    Every core of this machine, by the faster way measured in
    ``benchmarks/sweep_throughput.py`` (docs/tolerances.md): for runs that step together on
    ``mujoco.batch`` (a native PD law, or any law with a vectorised form), chunks of up to
    :data:`BATCH_CHUNK` runs in this process, each batch on ``os.cpu_count()`` threads; for a
    Python-loop controller (your own, without ``torque_batch``) a process pool of
    ``os.cpu_count()`` workers.
``process``
    A :class:`~concurrent.futures.ProcessPoolExecutor` of ``os.cpu_count()`` workers, one
    thread per chunk.
``serial``
    One chunk after another in this process, one thread: the reference.
``dask``
    A dask.distributed cluster at ``--scheduler ADDRESS`` (``Client(address).get_executor()``),
    one thread per chunk; without ``--scheduler``, a local cluster of ``os.cpu_count()``
    single-threaded worker processes started for the run and closed after it. The chunks
    (a batch of plants each) are what travel to the workers.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import forkserver
from typing import Any

from equiv_bench import signals
from equiv_bench.errors import InputError

EXECUTOR_KINDS: tuple[str, ...] = ("local", "process", "serial", "dask")
#: Most runs in one batched chunk: large enough that a batch's Python work per step is small
#: against its stepping (docs/tolerances.md, scaling), small enough for progress and memory.
BATCH_CHUNK = 1024


class SerialExecutor(Executor):
    """Runs each call in the calling thread; ``map`` is lazy (one chunk at a time, for progress bars)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:
            future.set_exception(exc)
        return future

    def map(self, fn: Callable[..., Any], *iterables: Iterable[Any], timeout: float | None = None, chunksize: int = 1) -> Iterator[Any]:  # type: ignore[override]
        return (fn(*args) for args in zip(*iterables, strict=False))


@dataclass
class ExecutorPlan:
    """An executor and how to use it."""

    name: str  #: what ran the sweep, for summaries (e.g. ``local: this process, 2 threads per rollout``)
    executor: Executor
    workers: int  #: chunks that run at once
    threads_per_chunk: int  #: threads each batched chunk's ``mujoco.batch`` uses

    def chunk_sizes(self, n: int, *, threaded: bool) -> list[int]:
        """How many of ``n`` runs each chunk gets: about four chunks per worker, at most
        :data:`BATCH_CHUNK` runs per batched chunk; chunk sizes never change results."""
        if n <= 0:
            return []
        chunks = max(1, 4 * self.workers) if self.threads_per_chunk == 1 else 1
        size = math.ceil(n / chunks)
        if threaded:
            size = min(size, BATCH_CHUNK)
        size = max(size, 1)
        return [min(size, n - start) for start in range(0, n, size)]


def cpu_count() -> int:
    return os.cpu_count() or 1


def _ignore_interrupts() -> None:
    """A worker's initializer: Ctrl-C reaches the whole process group, and only the parent answers it
    (it stops the workers); a worker printing its own KeyboardInterrupt traceback would be noise."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def process_pool(workers: int | None = None) -> ProcessPoolExecutor:
    """A process pool whose workers fork from a clean server process (no threads inherited).

    The server process starts here with SIGINT blocked (:func:`equiv_bench.signals.blocked`), so it
    and every worker forked from it never answer Ctrl-C, from their first instruction on: their
    interpreter start-up and imports included (the initializer alone left a window in which the
    server, still importing its preload, printed a KeyboardInterrupt traceback)."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["equiv_bench.tolerances.runs"])
    signals.start_resource_tracker()
    with signals.blocked(frozenset({signal.SIGINT})):
        pool = ProcessPoolExecutor(max_workers=workers or cpu_count(), mp_context=ctx, initializer=_ignore_interrupts)
        forkserver.ensure_running()
    return pool


@contextmanager
def stopping(pool: ProcessPoolExecutor) -> Iterator[ProcessPoolExecutor]:
    """The pool, shut down at exit; on an error or a signal (Ctrl-C, SIGTERM) its workers are stopped at
    once instead of finishing their chunks (which could take minutes), and their queues closed."""
    try:
        yield pool
    except BaseException:
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            p.terminate()
        for p in processes:
            p.join(timeout=2)
        raise
    else:
        pool.shutdown(wait=True)


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise InputError("<argument>", "--executor", "dask", "dask.distributed installed (pip install 'equiv-bench[dask]')") from None
    return distributed


def dask_client(scheduler: str) -> Any:
    """A ``distributed.Client`` connected to ``scheduler``; InputError if dask is missing or unreachable."""
    distributed = _distributed()
    from distributed.comm import parse_address
    from distributed.comm.registry import get_backend

    try:  # an unknown scheme before a Client exists (a failed Client stalls for 20 s as it is collected)
        get_backend(parse_address(scheduler)[0])
    except ValueError as exc:
        raise InputError("<argument>", "--scheduler", scheduler, f"a dask scheduler address such as tcp://10.0.0.5:8786 ({exc})") from None
    try:
        return distributed.Client(scheduler, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError("<argument>", "--scheduler", scheduler, f"a reachable dask scheduler ({type(exc).__name__}: {exc})") from None


@contextmanager
def local_dask(workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.LocalCluster`` of single-threaded worker processes and its client, closed at exit.

    On an error or a signal the workers are killed at once (a graceful close waits for their
    chunks and takes seconds). A signal while the cluster starts is held until it has started
    (:func:`equiv_bench.signals.held`), then stops it the same way: cut inside distributed's
    start-up it could leave worker processes behind."""
    distributed = _distributed()
    cluster = client = None
    try:
        signals.start_resource_tracker()
        with signals.held(), signals.blocked(frozenset({signal.SIGINT})):  # its processes never answer Ctrl-C, from their start
            cluster = distributed.LocalCluster(
                n_workers=workers or cpu_count(), threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=50
            )
            client = distributed.Client(cluster, set_as_default=False)
        yield client
    except BaseException:
        for nanny in list(cluster.workers.values()) if cluster is not None else []:
            process = getattr(getattr(nanny, "process", None), "process", None)  # the worker's multiprocessing process
            if process is not None and process.is_alive():
                process.kill()
        # Closing after the kill is best effort: under load it can time out, and that must not
        # replace the error or signal being raised (a TimeoutError traceback instead of exit 143).
        for closable in (client, cluster):
            if closable is not None:
                with contextlib.suppress(Exception):
                    closable.close(timeout=1)
        raise
    else:
        client.close()
        cluster.close()


@contextmanager
def open_executor(kind: str | Executor = "local", *, threaded: bool = False, scheduler: str | None = None) -> Iterator[ExecutorPlan]:
    """The executor of ``kind`` (one of :data:`EXECUTOR_KINDS`, or any Executor instance), closed at exit.

    ``threaded``: whether a chunk's runs step together on ``mujoco.batch`` threads (decides what ``local`` means).
    """
    if isinstance(kind, Executor):
        workers = getattr(kind, "_max_workers", None) or 1
        yield ExecutorPlan(f"custom: {type(kind).__name__}", kind, workers, 1)
        return
    if kind not in EXECUTOR_KINDS:
        raise InputError("<argument>", "--executor", kind, f"one of {', '.join(EXECUTOR_KINDS)}")
    if kind != "dask" and scheduler:
        raise InputError("<argument>", "--scheduler", scheduler, "no --scheduler unless --executor dask")
    n = cpu_count()
    if kind == "serial" or (kind == "local" and n == 1):
        yield ExecutorPlan("serial: this process, 1 thread", SerialExecutor(), 1, 1)
    elif kind == "local" and threaded:
        yield ExecutorPlan(f"local: this process, mujoco.batch on {n} threads", SerialExecutor(), 1, n)
    elif kind in ("local", "process"):
        with stopping(process_pool(n)) as pool:
            yield ExecutorPlan(f"{kind}: process pool of {n} workers", pool, n, 1)
    elif scheduler:
        client = dask_client(scheduler)
        try:
            threads = sum(client.nthreads().values()) or 1
            yield ExecutorPlan(f"dask: {scheduler} ({threads} worker threads)", client.get_executor(pure=False), threads, 1)
        finally:
            client.close()
    else:
        with local_dask(n) as client:
            yield ExecutorPlan(f"dask: local cluster of {n} worker processes", client.get_executor(pure=False), n, 1)
