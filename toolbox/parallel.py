"""One ``concurrent.futures.Executor`` interface: in-process, a local process pool, or Dask.

* ``workers=1``: :class:`InProcessExecutor` runs each task when it is submitted.
* ``workers=N``: a ``ProcessPoolExecutor`` whose workers start with the *spawn* method
  (forking after scikit-learn's k-means or Drake's threads have started deadlocked here)
  and one BLAS/OpenMP thread each, so that N workers use N cores.
* ``scheduler="tcp://HOST:PORT"``: ``distributed.Client(scheduler).get_executor()``, a Dask
  cluster behind the same interface. Workers need the project installed.

Tasks are plain data (a scenario as JSON, a split, an environment index, action ids); each
worker builds its own domain once and reuses it (:func:`toolbox.evaluation.domain_for`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait

_SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}


class InProcessExecutor(Executor):
    """Runs every task in the calling process at submission (``--workers 1``)."""

    _max_workers = 1

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - delivered through the future
            future.set_exception(exc)
        return future


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


@contextlib.contextmanager
def make_executor(workers: int | None = None, scheduler: str | None = None) -> Iterator[Executor]:
    """The executor for a run; closed (and its workers stopped) on exit."""
    if scheduler:
        from distributed import Client

        client = Client(scheduler, timeout="20s")
        try:
            yield client.get_executor(pure=False)
        finally:
            client.close()
        return
    workers = workers or default_workers()
    if workers == 1:
        yield InProcessExecutor()
        return
    saved = {k: os.environ.get(k) for k in _SINGLE_THREAD_ENV}
    os.environ.update(_SINGLE_THREAD_ENV)  # inherited by the spawned workers
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def window(executor: Executor) -> int:
    """Tasks kept in flight: enough to keep every worker busy, few enough to store as we go."""
    workers = getattr(executor, "_max_workers", None)
    if workers is None:  # Dask: as many as its workers have threads, or a generous default
        client = getattr(executor, "_client", None)
        try:
            workers = sum(w["nthreads"] for w in client.scheduler_info()["workers"].values())
        except Exception:  # noqa: BLE001 - any failure to ask just means the default
            workers = 16
    return 1 if workers == 1 else 2 * int(workers)


def completed(executor: Executor, tasks, window: int):
    """Results of ``tasks`` (tuples ``(fn, *args)``) as they complete, at most ``window`` in flight.

    An in-process executor runs each task at submission; with ``window=1`` each result is
    handed back (and stored) before the next task starts.
    """
    pending = set()
    try:
        for fn, *args in tasks:
            pending.add(executor.submit(fn, *args))
            if len(pending) >= window:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                yield future.result()
    finally:
        for future in pending:
            future.cancel()
