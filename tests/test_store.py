"""The evaluation store: exact round trips, float32 features, WAL readers beside a writer,
reopening, keys that keep scenarios apart, and the lock that lets one run write a folder."""

import os
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from toolbox.store import FEATURE_DTYPE, LOCK_NAME, EnvironmentRecord, RunLock, Store, as_stored

ROOT = Path(__file__).resolve().parents[1]
IDS = ("a0", "a1", "a2", "ref")


def _record(index: int = 0, split: str = "train", shift: float = 0.0, **changes) -> EnvironmentRecord:
    rng = np.random.default_rng(index + 100 * int(shift))
    fields = dict(
        split=split, index=index, action_ids=IDS,
        cost=rng.uniform(0, 10, len(IDS)) + shift,
        success=np.array([True, False, True, False]),
        time_s=rng.uniform(0, 1, len(IDS)),
        status=("ok", "collision", "ok", "timeout"),
        X=rng.normal(size=5) / 3.0,
        F=rng.normal(size=(3, 4)) / 7.0,
        arrays={"a0": {"trajectory": rng.normal(size=(6, 7)), "times": np.linspace(0, 1, 6)},
                "a2": {"trajectory": rng.normal(size=(6, 7))}},
        info={"seed": [index, 7], "note": "é"},
        wall_s=1.25 + index,
    )
    fields.update(changes)
    return EnvironmentRecord(**fields)


def test_round_trip_keeps_outcomes_exact_and_rounds_features_to_float32(tmp_path):
    record = _record(3)
    with Store(tmp_path / "s.sqlite") as store:
        store.put("k", record)
        back = store.get("k", "train", 3, with_arrays=True)
        lean = store.get("k", "train", 3)
    assert (back.split, back.index, back.action_ids, back.status) == ("train", 3, IDS, record.status)
    assert back.info == {"seed": [3, 7], "note": "é"} and back.wall_s == 1.25 + 3
    np.testing.assert_array_equal(back.cost, record.cost)  # outcomes: full float64
    np.testing.assert_array_equal(back.time_s, record.time_s)
    assert back.cost.dtype == np.float64 and back.success.dtype == bool
    np.testing.assert_array_equal(back.success, record.success)
    for name in ("X", "F"):
        stored, original = getattr(back, name), getattr(record, name)
        assert stored.dtype == np.float64 and stored.shape == original.shape
        np.testing.assert_array_equal(stored, original.astype(np.float32).astype(np.float64))
        np.testing.assert_array_equal(stored, as_stored(original))
        assert not np.array_equal(stored, original)  # x/3, x/7 are not float32 numbers
        np.testing.assert_allclose(stored, original, rtol=1e-6)
    assert set(back.arrays) == {"a0", "a2"} and set(back.arrays["a0"]) == {"trajectory", "times"}
    for action, arrays in record.arrays.items():
        for name, value in arrays.items():
            assert back.arrays[action][name].dtype == FEATURE_DTYPE
            np.testing.assert_array_equal(back.arrays[action][name], value.astype(FEATURE_DTYPE))
    assert lean.arrays == {}
    np.testing.assert_array_equal(lean.F, back.F)


def test_as_stored_is_the_float32_rounding_the_store_applies():
    values = np.array([1 / 3, 0.1, 2.0**-30 + 1.0])
    assert as_stored(None) is None
    rounded = as_stored(values)
    assert rounded.dtype == np.float64
    np.testing.assert_array_equal(rounded, [np.float32(v) for v in values])
    assert rounded[0] != values[0] and rounded[2] == 1.0


def test_record_without_features_or_arrays(tmp_path):
    with Store(tmp_path / "s.sqlite") as store:
        store.put("k", _record(0, X=None, F=None, arrays={}, info={}))
        back = store.get("k", "train", 0, with_arrays=True)
    assert back.X is None and back.F is None and back.arrays == {} and back.info == {}


def test_have_lists_environments_stored_with_every_wanted_action(tmp_path):
    with Store(tmp_path / "s.sqlite") as store:
        store.put("k", _record(0))
        store.put("k", _record(2))
        store.put("k", _record(5, action_ids=("a0", "a1"), cost=np.ones(2), success=np.ones(2, bool),
                              time_s=np.ones(2), status=("ok", "ok"), F=None))
        store.put("k", _record(1, split="test"))
        assert store.have("k", "train", IDS) == {0, 2}
        assert store.have("k", "train", ("a0", "a1")) == {0, 2, 5}
        assert store.have("k", "train", ()) == {0, 2, 5}
        assert store.have("k", "train", IDS + ("new",)) == set()
        assert store.have("k", "test", IDS) == {1}
        assert store.have("k", "validation", IDS) == set()
        assert store.have("other", "train", IDS) == set()


def test_keys_keep_scenarios_apart(tmp_path):
    with Store(tmp_path / "s.sqlite") as store:
        store.put("scenario-a", _record(0, shift=0.0))
        store.put("scenario-b", _record(0, shift=50.0))
        store.put("scenario-b", _record(1, shift=50.0))
        a, b = store.get("scenario-a", "train", 0), store.get("scenario-b", "train", 0)
        assert a.cost.max() < 10 and b.cost.min() >= 50
        assert (store.count("scenario-a"), store.count("scenario-b"), store.count()) == (1, 2, 3)
        assert store.have("scenario-a", "train", IDS) == {0}
        with pytest.raises(KeyError, match="no stored evaluation for train environment 1"):
            store.get("scenario-a", "train", 1)
        with pytest.raises(KeyError, match="test environment 0"):
            store.get("scenario-a", "test", 0)


def test_putting_again_replaces_the_environment(tmp_path):
    with Store(tmp_path / "s.sqlite") as store:
        store.put("k", _record(0, shift=0.0))
        store.put("k", _record(0, shift=20.0, status=("ok",) * 4))
        back = store.get("k", "train", 0)
        assert store.count() == 1
    assert back.cost.min() >= 20 and back.status == ("ok",) * 4


def test_reopen_after_close_finds_everything(tmp_path):
    path = tmp_path / "nested" / "dir" / "s.sqlite"  # parent folders are created
    store = Store(path)
    store.put("k", _record(0))
    store.close()
    with pytest.raises(sqlite3.ProgrammingError):
        store.count()
    with Store(path) as again:
        assert again.count() == 1 and again.have("k", "train", IDS) == {0}
        np.testing.assert_array_equal(again.get("k", "train", 0).cost, _record(0).cost)
        again.put("k", _record(1))
    with Store(path) as third:
        assert third.count("k") == 2
    with sqlite3.connect(path) as raw:
        assert raw.execute("SELECT value FROM meta WHERE name='schema'").fetchone() == ("1",)


def test_wal_lets_a_reader_keep_its_snapshot_while_the_store_commits(tmp_path):
    path = tmp_path / "s.sqlite"
    with Store(path) as store:
        store.put("k", _record(0))
        reader = sqlite3.connect(path, isolation_level=None, timeout=0.5)
        try:
            assert reader.execute("PRAGMA journal_mode").fetchone() == ("wal",)
            reader.execute("BEGIN")
            assert reader.execute("SELECT COUNT(*) FROM environments").fetchone() == (1,)
            # with a rollback journal this commit would wait for the reader (60 s, then fail)
            store.put("k", _record(1))  # with a rollback journal: "database is locked"
            assert store.have("k", "train", IDS) == {0, 1}
            assert reader.execute("SELECT COUNT(*) FROM environments").fetchone() == (1,)
            reader.execute("COMMIT")
            assert reader.execute("SELECT COUNT(*) FROM environments").fetchone() == (2,)
        finally:
            reader.close()


_OTHER_PROCESS = textwrap.dedent("""
    import sys
    import numpy as np
    from toolbox.store import EnvironmentRecord, Store

    with Store(sys.argv[1]) as store:
        seen = sorted(store.have("k", "train", ["a0", "a1", "a2", "ref"]))
        cost = store.get("k", "train", 1).cost
        store.put("k", EnvironmentRecord(split="test", index=9, action_ids=("a0",),
                                         cost=np.array([cost.sum()]), success=np.array([True]),
                                         time_s=np.array([0.5]), status=("ok",)))
    print(seen)
""")


def test_another_process_reads_and_writes_while_the_store_is_open(tmp_path):
    path = tmp_path / "s.sqlite"
    with Store(path) as store:
        store.put("k", _record(0))
        store.put("k", _record(1))
        other = subprocess.run([sys.executable, "-c", _OTHER_PROCESS, str(path)], cwd=ROOT,
                               capture_output=True, text=True, timeout=120)
        assert other.returncode == 0, other.stderr
        assert other.stdout.strip() == "[0, 1]"
        # the other process's commit is visible to this open connection
        assert store.have("k", "test", ("a0",)) == {9}
        assert store.get("k", "test", 9).cost[0] == _record(1).cost.sum()


_TRY_LOCK = textwrap.dedent("""
    import sys
    from toolbox.store import RunLock, StoreLocked

    try:
        with RunLock(sys.argv[1]):
            print("got it")
    except StoreLocked as exc:
        print(exc)
""")


def _other_process_tries(out: Path) -> str:
    done = subprocess.run([sys.executable, "-c", _TRY_LOCK, str(out)], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_run_lock_is_reentrant_in_its_process_and_exclusive_against_others(tmp_path):
    out = tmp_path / "new" / "folder"  # created on first use
    with RunLock(out):
        with RunLock(out):  # the CLI and the pipeline may both take it
            assert (out / LOCK_NAME).read_text() == f"{os.getpid()}\n"
        assert f"another run (pid {os.getpid()}) is writing this folder" in _other_process_tries(out)
        with RunLock(tmp_path / "elsewhere"):  # another folder is another lock
            assert (tmp_path / "elsewhere" / LOCK_NAME).read_text() == f"{os.getpid()}\n"
    assert (out / LOCK_NAME).read_text() == ""
    assert _other_process_tries(out) == "got it"
