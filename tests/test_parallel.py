"""The executors: in-process runs at submission and delivers exceptions through the future;
a pool of N spawned workers with one BLAS thread each, the parent's environment restored."""

import ctypes
import os
import signal
import sys
import threading

import pytest

from toolbox import parallel
from toolbox.parallel import (InProcessExecutor, WorkerPool, completed, default_workers,
                              make_executor)

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

#: set by a test in the parent process; a spawned worker imports this module afresh
MARK = None


def worker_facts(value: int) -> dict:
    return {"value": value * value, "pid": os.getpid(), "mark": MARK,
            "env": {k: os.environ.get(k) for k in THREAD_VARIABLES}}


def fail(message: str) -> None:
    raise ValueError(message)


def guards() -> dict:
    """What ends this worker with its parent: the parent-death signal and the watching thread."""
    death_signal = None
    if sys.platform.startswith("linux"):
        value = ctypes.c_int(-1)
        ctypes.CDLL(None).prctl(2, ctypes.byref(value), 0, 0, 0)  # PR_GET_PDEATHSIG
        death_signal = value.value
    return {"signal": death_signal, "threads": [t.name for t in threading.enumerate()],
            "parent": os.getppid()}


def test_in_process_executor_runs_at_submission_and_returns_through_the_future():
    calls = []

    def task(a, b, *, scale):
        calls.append((a, b, scale))
        return (a + b) * scale

    executor = InProcessExecutor()
    future = executor.submit(task, 2, 3, scale=10)
    assert calls == [(2, 3, 10)]  # already ran, before anyone asked for the result
    assert future.done() and future.result() == 50 and future.exception() is None
    assert list(executor.map(lambda x: x + 1, [1, 2, 3])) == [2, 3, 4]


def test_in_process_executor_delivers_exceptions_through_the_future():
    future = InProcessExecutor().submit(fail, "bad environment 3")
    assert future.done()
    assert isinstance(future.exception(), ValueError)
    with pytest.raises(ValueError, match="bad environment 3"):
        future.result()


def test_one_worker_is_in_process():
    with make_executor(1) as executor:
        assert isinstance(executor, InProcessExecutor)
        assert executor.submit(worker_facts, 4).result()["pid"] == os.getpid()


def test_default_is_one_worker_per_usable_core(monkeypatch):
    monkeypatch.setattr(parallel, "default_workers", lambda: 1)
    with make_executor() as executor:  # workers=None: default_workers()
        assert isinstance(executor, InProcessExecutor)


def test_default_workers_counts_the_cores_this_process_may_use(monkeypatch):
    if hasattr(os, "sched_getaffinity"):
        assert default_workers() == len(os.sched_getaffinity(0))
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {3})
        monkeypatch.setattr(os, "cpu_count", lambda: 64)
        assert default_workers() == 1  # the affinity mask, not the machine's core count
        monkeypatch.delattr(os, "sched_getaffinity")
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert default_workers() == 6
    monkeypatch.setattr(os, "cpu_count", lambda: None)  # unknown
    assert default_workers() == 1


def test_two_workers_are_spawned_processes_with_one_thread_each(monkeypatch):
    monkeypatch.setattr(f"{__name__}.MARK", "set in the parent")
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    monkeypatch.setenv("MKL_NUM_THREADS", "5")
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    with make_executor(2) as executor:
        assert isinstance(executor, WorkerPool) and executor._max_workers == 2
        facts = [f.result(timeout=120) for f in [executor.submit(worker_facts, i) for i in range(6)]]
        with pytest.raises(ValueError, match="in a worker"):
            executor.submit(fail, "in a worker").result(timeout=120)
    assert [f["value"] for f in facts] == [i * i for i in range(6)]
    pids = {f["pid"] for f in facts}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    assert all(f["mark"] is None for f in facts)  # spawned: the module was imported afresh
    assert all(f["env"] == {k: "1" for k in THREAD_VARIABLES} for f in facts)
    # the parent's own settings are back, an unset one unset again
    assert os.environ["OMP_NUM_THREADS"] == "7" and os.environ["MKL_NUM_THREADS"] == "5"
    assert "OPENBLAS_NUM_THREADS" not in os.environ
    with pytest.raises(RuntimeError):  # the pool was shut down on exit
        executor.submit(worker_facts, 1)


def test_environment_is_restored_when_the_run_fails(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    with pytest.raises(KeyError, match="boom"):
        with make_executor(2):
            assert os.environ["OMP_NUM_THREADS"] == "1"
            raise KeyError("boom")
    assert os.environ["OMP_NUM_THREADS"] == "3" and "MKL_NUM_THREADS" not in os.environ


def test_pool_workers_are_bound_to_the_process_that_started_them():
    with make_executor(2) as executor:
        facts = executor.submit(guards).result(timeout=120)
    assert facts["parent"] == os.getpid() and "watch-parent" in facts["threads"]
    if sys.platform.startswith("linux"):
        assert facts["signal"] == signal.SIGKILL
    assert "watch-parent" not in [t.name for t in threading.enumerate()]  # only in the workers


def test_completed_hands_each_result_back_before_the_next_in_process_task_starts():
    events = []

    def task(i):
        events.append(f"run {i}")
        return i

    for result in completed(InProcessExecutor(), [(task, i) for i in range(3)], window=1):
        events.append(f"got {result}")
    assert events == ["run 0", "got 0", "run 1", "got 1", "run 2", "got 2"]


def test_a_task_error_comes_after_the_results_delivered_with_it_and_stops_the_rest():
    ran = []

    def task(i):
        ran.append(i)
        if i == 1:
            raise ValueError("bad environment 1")
        return i

    got = []
    with pytest.raises(ValueError, match="^bad environment 1$"):  # the task's own error, as raised
        for result in completed(InProcessExecutor(), [(task, i) for i in range(6)], window=3):
            got.append(result)
    assert sorted(got) == [0, 2] and ran == [0, 1, 2]
