"""Faults: a dead pool worker is replaced and its tasks run again (results unchanged); pool
workers end with the run that started them; a lost Dask scheduler or worker is a clear error;
one run at a time writes an output folder."""

import contextlib
import json
import logging
import multiprocessing
import os
import re
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import psutil
import pytest

from tests.fault_tasks import calls, die_always, die_once, square
from toolbox import pipeline
from toolbox.parallel import (RETRIES, SchedulerLost, Tasks, WorkerLost, completed, make_executor,
                              window)
from toolbox.scenario import load_scenario
from toolbox.store import LOCK_NAME, RunLock, StoreLocked

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")


def _key(task: tuple) -> str:
    return f"key {task[-1]}"


def test_dead_workers_are_replaced_and_their_tasks_run_again(tmp_path):
    faulty = {2, 5}
    tasks = [(die_once if k in faulty else square, str(tmp_path), k) for k in range(10)]
    with make_executor(2) as pool:
        results = list(completed(pool, tasks, window(pool), describe=_key))
        assert 2 <= pool.pools_started <= 1 + len(faulty)
    assert sorted(results) == [k * k for k in range(10)]  # each result once, none lost
    for k in range(10):  # every task ran; none more than 1 + RETRIES times
        assert 1 <= calls(tmp_path, k) <= 1 + RETRIES


def test_a_task_that_always_kills_its_worker_is_named_after_its_last_try_alone(tmp_path):
    tasks = [(die_always if k == 3 else square, str(tmp_path), k) for k in range(8)]
    delivered = []
    with make_executor(2) as pool:
        with pytest.raises(WorkerLost) as info:
            for result in completed(pool, tasks, window(pool), describe=_key):
                delivered.append(result)
        assert pool.pools_started == 1 + RETRIES  # the first pool and one per retry
        again = pool.submit(square, str(tmp_path), 100)  # a fresh pool again: the executor works
        assert again.result(timeout=60) == 10_000 and pool.pools_started == 2 + RETRIES
    assert str(info.value) == "key 3: its worker process died on all 3 attempts, the last one alone"
    assert calls(tmp_path, 3) == 1 + RETRIES
    assert set(delivered) <= {k * k for k in range(8) if k != 3}


def test_a_foreign_process_pool_that_breaks_is_a_clear_error(tmp_path):
    tasks = [(die_always, str(tmp_path), 0), (square, str(tmp_path), 1)]
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        # it cannot be replaced, so nothing is retried: both tasks in flight are lost
        with pytest.raises(WorkerLost, match="^key 0; key 1: its worker process died$"):
            list(completed(pool, tasks, 2, describe=_key))
    assert calls(tmp_path, 0) == 1


def _spawned_workers(proc: psutil.Process) -> list[psutil.Process]:
    return [p for p in proc.children(recursive=True) if "spawn_main" in " ".join(p.cmdline())]


def _stored(db: Path) -> int:
    try:
        with sqlite3.connect(db, timeout=1) as con:
            return con.execute("SELECT COUNT(*) FROM environments").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def _cli(scenario: Path, out: Path, workers: int) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "toolbox.run", str(scenario), "--out", str(out),
                             "--workers", str(workers)], cwd=scenario.parent,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _until(condition, timeout: float, what: str, proc: subprocess.Popen | None = None):
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = condition()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the run ended before {what}: {proc.stderr.read()}")
        time.sleep(0.05)
    pytest.fail(f"no {what} within {timeout} s")


@pytest.mark.slow
def test_killing_a_pool_worker_mid_run_changes_no_result(tmp_path, caplog):
    from tests.test_pipeline import comparable, write

    caplog.set_level(logging.WARNING, logger="toolbox")
    out = tmp_path / "faulty"
    killed = []

    def kill_a_worker():
        deadline = time.time() + 120
        while _stored(out / "store.sqlite") < 10 and time.time() < deadline:
            time.sleep(0.02)
        victim = _spawned_workers(psutil.Process())[0]
        victim.kill()
        killed.append(victim.pid)

    killer = threading.Thread(target=kill_a_worker, daemon=True)
    killer.start()
    faulty = pipeline.run(load_scenario(write(tmp_path, delay=0.05)), out, workers=2)
    killer.join(timeout=10)
    assert killed and "a worker process died: started a fresh pool of 2 workers" in caplog.text
    assert faulty["evaluation"]["evaluated"] == 70 and faulty["evaluation"]["reused"] == 0
    clean = pipeline.run(load_scenario(write(tmp_path, name="clean.yaml")), tmp_path / "clean", workers=1)
    assert faulty["evaluation"]["key"] == clean["evaluation"]["key"]
    drop = ("scenario", "model", "evaluation")  # the delay (also in the saved model), counts
    assert comparable({k: v for k, v in faulty.items() if k not in drop}) == \
        comparable({k: v for k, v in clean.items() if k not in drop})


@pytest.mark.slow
def test_pool_workers_end_when_the_run_is_killed(tmp_path):
    from tests.test_pipeline import write

    proc = _cli(write(tmp_path, delay=0.5), tmp_path / "out", workers=2)
    main = psutil.Process(proc.pid)
    family: list[psutil.Process] = []
    try:
        _until(lambda: len(_spawned_workers(main)) == 2 and _stored(tmp_path / "out" / "store.sqlite"),
               120, "two busy workers", proc)
        family = main.children(recursive=True)  # the workers and multiprocessing's resource tracker
        proc.kill()
        proc.wait()
        started = time.time()
        _, alive = psutil.wait_procs(family, timeout=10)
        assert not alive, f"still running {time.time() - started:.0f} s after kill -9: {alive}"
    finally:
        proc.kill()
        for p in family:
            with contextlib.suppress(psutil.NoSuchProcess):
                p.kill()


_HOLDER = textwrap.dedent("""
    import sys
    from toolbox.store import RunLock

    with RunLock(sys.argv[1]):
        print("held", flush=True)
        sys.stdin.read()
""")


def test_a_second_run_on_a_folder_stops_at_once_and_a_killed_run_frees_it(tmp_path):
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(out)], cwd=ROOT, text=True,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        assert holder.stdout.readline() == "held\n"
        with pytest.raises(StoreLocked) as info:  # at once: the holder keeps the lock until told
            with RunLock(out):
                pytest.fail("two runs hold the folder")
        assert str(info.value) == (f"{out}: another run (pid {holder.pid}) is writing this folder; "
                                   "wait for it to end or use another output folder")
        assert "\n" not in str(info.value)
    finally:
        holder.kill()  # SIGKILL: no clean-up runs, the kernel releases the lock
        holder.wait()
    assert (out / LOCK_NAME).read_text() == f"{holder.pid}\n"  # a stale pid blocks nothing
    with RunLock(out):
        assert (out / LOCK_NAME).read_text() == f"{os.getpid()}\n"
    assert (out / LOCK_NAME).read_text() == ""


def _dask(*args: str, cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}
    return subprocess.Popen([str(DASK), *args], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True, env=env)


def _listening(proc: subprocess.Popen) -> set[str]:
    root = psutil.Process(proc.pid)
    return {c.laddr.ip for p in [root, *root.children(recursive=True)]
            for c in p.net_connections("inet") if c.status == psutil.CONN_LISTEN}


def _listening_here() -> set[tuple]:
    return {tuple(c.laddr) for c in psutil.Process().net_connections("inet")
            if c.status == psutil.CONN_LISTEN}


def _sleeping(executor) -> Tasks:
    tasks = Tasks(executor)
    for k in range(3):
        tasks.add(f"sleep {30 + k}", time.sleep, 30 + k)
    return tasks


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def _cluster(tmp_path: Path, name: str):
    """A scheduler and one worker started with the README's commands on 127.0.0.1."""
    file = tmp_path / f"{name}.json"
    scheduler = _dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address",
                      "127.0.0.1:0", "--scheduler-file", str(file), cwd=tmp_path)
    _until(file.exists, 60, "scheduler file")
    address = json.loads(file.read_text())["address"]
    worker = _dask("worker", address, "--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0",
                   "--nworkers", "1", "--nthreads", "1", cwd=tmp_path)
    return scheduler, worker, address


@pytest.mark.slow
def test_lost_dask_workers_and_scheduler_are_clear_errors(tmp_path, capfd):
    pytest.importorskip("distributed")
    procs = []
    try:
        # 1. a task that kills its worker: Dask gives up on it, or (when the nanny restarts the
        # worker slowly) the lost-worker timeout fires first; either way one clear WorkerLost
        scheduler, worker, address = _cluster(tmp_path, "first")
        procs += [worker, scheduler]
        before = _listening_here()
        with make_executor(scheduler=address, lost_worker_timeout_s=2) as executor:
            _until(lambda: executor.threads() == 1, 60, "Dask worker")
            assert _listening(scheduler) | _listening(worker) == {"127.0.0.1"}
            assert _listening_here() == before  # the client opens no port
            killer = Tasks(executor)
            killer.add("exit 3", os._exit, 3)  # kills a worker twice: more than the 1 failure allowed
            with pytest.raises(WorkerLost, match=r"^exit 3: (Dask lost every worker that ran it \(.+\)"
                                                 r"|no Dask worker has been connected to .+ for 2 s "
                                                 r"\(lost_worker_timeout_s\))$"):
                next(killer.as_completed())
        # 2. every worker lost, then 3. the scheduler lost: on a fresh cluster
        scheduler, worker, address = _cluster(tmp_path, "second")
        procs += [worker, scheduler]
        with make_executor(scheduler=address, lost_worker_timeout_s=2) as executor:
            _until(lambda: executor.threads() == 1, 60, "Dask worker")
            tasks = _sleeping(executor)
            _until(lambda: any(executor._client.processing().values()), 30, "a running task")
            _stop(worker)
            started = time.perf_counter()
            with pytest.raises(WorkerLost) as lost:
                next(tasks.as_completed())
            assert 2 <= time.perf_counter() - started < 10
        assert str(lost.value) == (f"sleep 30; sleep 31; sleep 32: no Dask worker has been connected "
                                   f"to {address} for 2 s (lost_worker_timeout_s)")
        with make_executor(scheduler=address, lost_worker_timeout_s=60) as executor:
            tasks = _sleeping(executor)
            _stop(scheduler)
            started = time.perf_counter()
            with pytest.raises(SchedulerLost, match=r"^(sleep 3[012](; )?)+: lost the connection to "
                                                    rf"the Dask scheduler at {re.escape(address)}$"):
                next(tasks.as_completed())
            assert time.perf_counter() - started < 5
        assert time.perf_counter() - started < 10  # and the client closes without waiting
    finally:
        for proc in procs:
            _stop(proc)
    assert "CancelledError" not in capfd.readouterr().err
