"""One ``concurrent.futures.Executor`` interface: in-process, a local process pool, or Dask.

* ``workers=1``: :class:`InProcessExecutor` runs each task when it is submitted.
* ``workers=N``: a :class:`WorkerPool` of up to N processes (at most ``MAX_WORKERS``),
  each started when a task is submitted and finds none idle, so a pool never starts more
  processes than it was given tasks; started with the *spawn* method
  (forking after scikit-learn's k-means or Drake's threads have started deadlocked silently)
  and one BLAS/OpenMP thread each, so that N workers use N cores. When a worker dies the
  pool is replaced by a fresh one; the workers exit when the process that started them is
  gone, even after ``kill -9``.
* ``scheduler="tcp://HOST:PORT"``: a :class:`DaskExecutor` on ``distributed.Client``, a Dask
  cluster behind the same interface. Workers need the project installed.

Tasks are plain data (a scenario as JSON, a split, an environment index, action ids); each
worker builds its own domain once and reuses it (:func:`toolbox.evaluation.domain_for`).
:class:`Tasks` awaits them: a task whose worker was lost runs again (at most :data:`RETRIES`
times), and a loss the run cannot recover from is a :class:`WorkerLost` naming the tasks.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator
from concurrent.futures import (FIRST_COMPLETED, CancelledError, Executor, Future,
                                ProcessPoolExecutor, wait)
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

from toolbox.workload import MAX_WORKERS

log = logging.getLogger("toolbox")

_SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
RETRIES = 2
"""Times a task runs again after the worker process running it died."""
LOST_WORKER_TIMEOUT_S = 120.0
"""Dask: seconds without any connected worker before a run gives up."""
POLL_S = 1.0
"""Dask: seconds between checks of the scheduler and its workers while tasks are waiting."""
_PARENT_POLL_S = 0.5


class WorkerLost(RuntimeError):
    """The processes running some tasks are gone and the run cannot go on (the message names
    the tasks, e.g. ``train environments [3, 4]``, and what was lost)."""


class SchedulerLost(WorkerLost):
    """The Dask scheduler cannot be reached (and with it every worker)."""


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


def _die_with_parent(parent_pid: int) -> None:
    """Pool worker initializer: end this worker as soon as the process that started it is gone.

    On Linux the kernel sends SIGKILL when the parent ends (``PR_SET_PDEATHSIG``; it fires
    when the parent *thread* that started the worker ends, and workers are started by the
    thread that submits, which holds the pool for the whole run). Everywhere, a daemon thread
    checks every 0.5 s that the parent is still the parent.
    """
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    if os.getppid() != parent_pid:  # the parent died before the line above
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="watch-parent", daemon=True).start()


def _watch_parent(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(_PARENT_POLL_S)
    os._exit(1)


class WorkerPool(Executor):
    """A spawn ``ProcessPoolExecutor`` that is replaced by a fresh one when it breaks.

    A pool breaks when one of its workers dies (killed, out of memory, a crash in native
    code): every task in flight fails with ``BrokenProcessPool``. The next :meth:`submit`
    starts a new pool; :class:`Tasks` submits the lost tasks again.
    """

    def __init__(self, workers: int):
        self._max_workers = workers
        self._context = multiprocessing.get_context("spawn")
        self._pool = self._new_pool()
        self.pools_started = 1

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self._max_workers, mp_context=self._context,
                                   initializer=_die_with_parent, initargs=(os.getpid(),))

    def submit(self, fn, /, *args, **kwargs) -> Future:
        try:
            return self._pool.submit(fn, *args, **kwargs)
        except BrokenProcessPool:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            self.pools_started += 1
            log.warning("a worker process died: started a fresh pool of %d workers", self._max_workers)
            return self._pool.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)


class DaskExecutor(Executor):
    """Tasks on a Dask cluster through ``distributed.Client``.

    Dask itself moves the tasks of a lost worker to the others (and gives up on a task that
    killed several workers: ``KilledWorker``). :meth:`check` turns what Dask would wait on
    forever into errors: a scheduler that is gone, or no worker for ``lost_worker_timeout_s``.
    """

    def __init__(self, client, lost_worker_timeout_s: float = LOST_WORKER_TIMEOUT_S):
        self._client = client
        self._inner = client.get_executor(pure=False)
        self.address = client.scheduler.address
        self.lost_worker_timeout_s = float(lost_worker_timeout_s)
        self._no_worker_since: float | None = None
        self._looked = 0.0

    def submit(self, fn, /, *args, **kwargs) -> Future:
        if self._client.status != "running":
            raise SchedulerLost(f"lost the connection to the Dask scheduler at {self.address}")
        return self._inner.submit(fn, *args, **kwargs)

    def _workers(self) -> dict[str, int]:
        """Threads per connected worker; notes since when there has been none (an absence is
        counted from the first look after a pause of more than 10 polls)."""
        connected = self._client.nthreads(callback_timeout=10)
        now = time.monotonic()
        if connected:
            self._no_worker_since = None
        elif self._no_worker_since is None or now - self._looked > 10 * POLL_S:
            self._no_worker_since = now
        self._looked = now
        return connected

    def threads(self) -> int:
        """Threads of the connected workers (0 when none is, or the scheduler does not answer)."""
        try:
            return sum(self._workers().values())
        except Exception:  # noqa: BLE001 - an unanswered question is no threads
            return 0

    def check(self) -> WorkerLost | None:
        if self._client.status != "running":
            return SchedulerLost(f"lost the connection to the Dask scheduler at {self.address}")
        try:
            connected = self._workers()
        except Exception as exc:  # noqa: BLE001 - any failure to answer is a lost scheduler
            return SchedulerLost(f"the Dask scheduler at {self.address} does not answer "
                                 f"({type(exc).__name__}: {exc})")
        if connected:
            return None
        if time.monotonic() - self._no_worker_since >= self.lost_worker_timeout_s:
            return WorkerLost(f"no Dask worker has been connected to {self.address} for "
                              f"{self.lost_worker_timeout_s:g} s (lost_worker_timeout_s)")
        return None

    def diagnose(self, exc: BaseException) -> WorkerLost | None:
        from distributed import KilledWorker

        if isinstance(exc, KilledWorker):
            return WorkerLost(f"Dask lost every worker that ran it ({exc})")
        if isinstance(exc, CancelledError):
            return self.check() or SchedulerLost(f"the Dask scheduler at {self.address} cancelled it")
        return None

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._inner.shutdown(wait=False)


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


@contextlib.contextmanager
def make_executor(workers: int | None = None, scheduler: str | None = None, *,
                  lost_worker_timeout_s: float = LOST_WORKER_TIMEOUT_S) -> Iterator[Executor]:
    """The executor for a run; closed (and its workers stopped) on exit.

    ``lost_worker_timeout_s``: with a Dask scheduler, how long tasks may wait with no worker
    connected before the run stops with :class:`WorkerLost`.
    """
    if scheduler:
        from distributed import Client

        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise SchedulerLost(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            yield DaskExecutor(client, lost_worker_timeout_s)
        finally:
            client.close(timeout=5 if client.status == "running" else 1)
        return
    workers = workers or default_workers()
    if not 1 <= workers <= MAX_WORKERS:
        raise ValueError(f"workers must be in [1, {MAX_WORKERS}]; found {workers}")
    if workers == 1:
        yield InProcessExecutor()
        return
    saved = {k: os.environ.get(k) for k in _SINGLE_THREAD_ENV}
    os.environ.update(_SINGLE_THREAD_ENV)  # inherited by the spawned workers
    pool = WorkerPool(workers)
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
        workers = (executor.threads() if isinstance(executor, DaskExecutor) else 0) or 16
    return 1 if workers == 1 else 2 * int(workers)


@dataclass(eq=False)
class _Task:
    number: int
    label: str
    fn: object
    args: tuple
    attempts: int = 0


def _labels(tasks: list[_Task], shown: int = 6) -> str:
    tasks = sorted(tasks, key=lambda t: t.number)
    names = "; ".join(t.label for t in tasks[:shown])
    return names + (f" and {len(tasks) - shown} more tasks" if len(tasks) > shown else "")


class Tasks:
    """Tasks on an executor, awaited as they complete.

    On a :class:`WorkerPool` a task whose worker died runs again, at most ``retries`` times;
    its last try runs alone, so that a task is only given up on when it took the worker down
    by itself. Results do not depend on which try delivered them: a task is a function of its
    arguments (each environment has its own seed). Losses that cannot be retried (Dask's, a
    foreign executor's) and tasks out of tries raise :class:`WorkerLost`.
    """

    def __init__(self, executor: Executor, retries: int = RETRIES):
        self.executor, self.retries = executor, retries
        self._queue: deque[_Task] = deque()
        self._running: dict[Future, _Task] = {}
        self._alone: _Task | None = None
        self._added = 0

    def __len__(self) -> int:
        return len(self._queue) + len(self._running)

    def add(self, label: str, fn, *args) -> None:
        """Queue ``fn(*args)`` (submitted at once unless a task is running alone)."""
        self._queue.append(_Task(self._added, label, fn, args))
        self._added += 1
        self._fill()

    def _fill(self) -> None:
        while self._queue and self._alone is None:
            task = self._queue[0]
            if task.attempts and task.attempts >= self.retries:
                if self._running:
                    return
                self._alone = task
            self._queue.popleft()
            try:
                future = self.executor.submit(task.fn, *task.args)
            except BrokenProcessPool as exc:
                raise WorkerLost(f"{task.label}: the process pool is broken ({exc})") from None
            except WorkerLost as exc:
                raise type(exc)(f"{task.label}: {exc}") from None
            self._running[future] = task

    def cancel(self) -> None:
        self._queue.clear()
        for future in self._running:
            future.cancel()
        self._running.clear()

    def as_completed(self) -> Iterator:
        """Every result, as its task completes."""
        while self:
            yield from self.some()

    def some(self) -> Iterator:
        """Wait until at least one task finishes and yield the results of those that did; a
        task's own exception is raised after them, lost tasks are queued again."""
        self._fill()
        check = getattr(self.executor, "check", None)
        while True:
            done, _ = wait(self._running, timeout=POLL_S if check else None, return_when=FIRST_COMPLETED)
            if done:
                break
            loss = check()
            if loss is not None:
                raise type(loss)(f"{_labels(list(self._queue) + list(self._running.values()))}: {loss}")
        results, errors, lost = [], [], []
        for future in done:
            task = self._running.pop(future)
            if task is self._alone:
                self._alone = None
            exc = CancelledError() if future.cancelled() else future.exception()
            if exc is None:
                results.append(future.result())
                continue
            loss = self._diagnose(exc)
            if loss is None:
                errors.append(exc)
            else:
                task.attempts += 1
                lost.append((task, loss))
        yield from results
        if errors:
            raise errors[0]
        if lost:
            self._retry(lost)

    def _diagnose(self, exc: BaseException) -> WorkerLost | None:
        if isinstance(self.executor, DaskExecutor):
            return self.executor.diagnose(exc)
        if isinstance(exc, BrokenProcessPool):
            return WorkerLost("its worker process died")
        return None

    def _retry(self, lost: list[tuple[_Task, WorkerLost]]) -> None:
        retry = isinstance(self.executor, WorkerPool)
        out = [(t, loss) for t, loss in lost if not retry or t.attempts > self.retries]
        if out:
            tasks, loss = [t for t, _ in out], out[0][1]
            tries = f" on all {tasks[0].attempts} attempts, the last one alone" if retry and self.retries else ""
            raise type(loss)(f"{_labels(tasks)}: {loss}{tries}")
        tasks = [t for t, _ in lost]
        log.warning("%s: %s; running again (attempt %d of %d)", _labels(tasks), lost[0][1],
                    max(t.attempts for t in tasks) + 1, self.retries + 1)
        self._queue.extendleft(reversed(tasks))
        self._fill()


def completed(executor: Executor, tasks, window: int, describe=None, retries: int = RETRIES):
    """Results of ``tasks`` (tuples ``(fn, *args)``) as they complete, at most ``window`` in flight.

    ``describe(task)`` names a task in errors (default: its function and position). An
    in-process executor runs each task at submission; with ``window=1`` each result is
    handed back (and stored) before the next task starts. Lost workers: see :class:`Tasks`.
    """
    running = Tasks(executor, retries)
    source = enumerate(tasks)
    try:
        while True:
            while len(running) < max(1, window):
                item = next(source, None)
                if item is None:
                    break
                i, (fn, *args) = item
                label = describe(item[1]) if describe else f"{getattr(fn, '__name__', 'task')} #{i}"
                running.add(label, fn, *args)
            if not running:
                return
            yield from running.some()
    finally:
        running.cancel()
