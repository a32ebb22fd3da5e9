"""The run pipeline, store, executors, CLI and report, for real on the synthetic domain."""

import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.conftest import external_references
from toolbox import evaluation, pipeline
from toolbox.scenario import ScenarioError, load_scenario

SCENARIO = """\
name: pipe
random_seed: 11
train: {train}
test: {test}
slots: 3
domain:
  kind: synthetic
  n_actions: 12
  n_groups: 4
  penalty: {penalty}
  delay_s: {delay}
methods:
  - {{kind: conseqopt_regressor, name: ConSeqOpt, estimator: {{kind: ridge, alpha: {alpha}}}}}
  - {{kind: conseqopt_classifier, name: classifier}}
  - {{kind: scp, name: SCP, n_rounds: 1}}
  - {{kind: sort_first_slot}}
  - {{kind: static_greedy}}
  - {{kind: random_order}}
  - {{kind: reference, action: first_action}}
report: {{recordings: 0, bootstrap_resamples: 200}}
"""

TIMING_KEYS = {"fit_s", "predict_ms_per_query", "wall_s", "compute_s_per_action", "total_wall_s",
               "code_version", "closed_loop_wall_s", "evaluated", "reused", "path",
               "compute_s_per_query", "query_latency_ms", "rollout_s", "run_date"}


def write(tmp_path, name="pipe.yaml", train=40, test=30, penalty=40.0, delay=0.0, alpha=1.0):
    path = tmp_path / name
    path.write_text(SCENARIO.format(train=train, test=test, penalty=penalty, delay=delay, alpha=alpha))
    return path


def comparable(obj):
    """Results without timings and run bookkeeping: what must be identical across runs."""
    if isinstance(obj, dict):
        return {k: comparable(v) for k, v in obj.items() if k not in TIMING_KEYS}
    if isinstance(obj, list):
        return [comparable(v) for v in obj]
    return obj


def test_train_and_test_seeds_are_disjoint():
    train = {tuple(evaluation.environment_seed(5, "train", i).generate_state(4)) for i in range(500)}
    test = {tuple(evaluation.environment_seed(5, "test", i).generate_state(4)) for i in range(500)}
    assert len(train) == 500 and len(test) == 500 and not train & test


def test_evaluation_batches_hold_consecutive_indices_of_one_block():
    todo = [("train", i) for i in (0, 1, 2, 3, 5, 8, 9)] + [("test", 0), ("test", 1)]
    assert evaluation.batches(todo, 4) == [("train", [0, 1, 2, 3]), ("train", [5]),
                                           ("train", [8, 9]), ("test", [0, 1])]
    assert evaluation.batches(todo, 1) == [(split, [i]) for split, i in todo]


def test_rerun_reuses_everything_and_learner_change_reevaluates_nothing(tmp_path):
    out = tmp_path / "out"
    first = pipeline.run(load_scenario(write(tmp_path)), out, workers=1)
    assert first["evaluation"]["evaluated"] == 70 and first["evaluation"]["reused"] == 0
    again = pipeline.run(load_scenario(write(tmp_path)), out, workers=1)
    assert again["evaluation"]["evaluated"] == 0 and again["evaluation"]["reused"] == 70
    assert comparable(again) == comparable(first)
    learner = pipeline.run(load_scenario(write(tmp_path, alpha=5.0)), out, workers=1)
    assert learner["evaluation"]["evaluated"] == 0
    more = pipeline.run(load_scenario(write(tmp_path, test=35)), out, workers=1)
    assert more["evaluation"]["evaluated"] == 5, "only the new environments"
    domain = pipeline.run(load_scenario(write(tmp_path, penalty=50.0)), out, workers=1)
    assert domain["evaluation"]["evaluated"] == 70, "a domain change re-evaluates everything"
    fresh = pipeline.run(load_scenario(write(tmp_path, penalty=50.0)), out, workers=1, fresh=True)
    assert fresh["evaluation"]["evaluated"] == 70
    assert comparable(fresh) == comparable(domain)


def test_results_content(tmp_path):
    results = pipeline.run(load_scenario(write(tmp_path)), tmp_path / "out", workers=1)
    saved = json.loads((tmp_path / "out" / "results.json").read_text())
    assert saved["sizes"] == {"train": 40, "test": 30, "n_actions": 12, "new_actions": 0,
                              "n_references": 1, "slots": 3}
    methods = saved["methods"]
    assert set(methods) >= {"ConSeqOpt", "classifier", "SCP", "sort_first_slot", "static_greedy",
                            "random_order", "reference", "oracle"}
    for name, m in methods.items():
        for metric in ("value", "failures", "best_cost", "regret"):
            d = m["slots"][metric]
            assert len(d["mean"]) == 3
            assert all(lo <= mu + 1e-9 and mu <= hi + 1e-9 for lo, mu, hi in zip(d["low"], d["mean"], d["high"]))
        assert all(g >= -1e-12 for g in m["gap_to_oracle"]["mean"]), f"{name} beats the oracle?"
        assert np.all(np.diff(m["slots"]["value"]["mean"]) >= -1e-12), "f grows with k"
        assert 0 < m["predict_ms_per_query"]["median"] <= m["predict_ms_per_query"]["p90"]
    ref = methods["reference"]["slots"]["best_cost"]["mean"]
    assert ref[0] == ref[1] == ref[2]
    assert results["library"]["test"]["references"]["first_action"]["failures"] == \
        methods["reference"]["slots"]["failures"]["mean"][0]


@pytest.mark.slow
def test_serial_pool_and_dask_give_identical_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    serial = pipeline.run(load_scenario(write(tmp_path)), tmp_path / "serial", workers=1)
    pool = pipeline.run(load_scenario(write(tmp_path)), tmp_path / "pool", workers=2)
    assert pool["evaluation"]["evaluated"] == 70
    assert comparable(pool) == comparable(serial)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        dask = pipeline.run(load_scenario(write(tmp_path)), tmp_path / "dask",
                            scheduler=cluster.scheduler_address)
    assert dask["evaluation"]["evaluated"] == 70
    assert comparable(dask) == comparable(serial)


def _cli(args, cwd, **kw):
    return subprocess.run([sys.executable, "-m", "toolbox.run", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300, **kw)


@pytest.mark.slow
def test_kill_9_mid_evaluation_then_resume_is_identical(tmp_path):
    scenario = write(tmp_path, train=40, test=30, delay=0.04)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "toolbox.run", str(scenario), "--out", str(out),
                             "--workers", "1"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    db = out / "store.sqlite"
    deadline = time.time() + 120
    stored = 0
    while time.time() < deadline and proc.poll() is None:
        if db.exists():
            try:
                with sqlite3.connect(db, timeout=1) as con:
                    stored = con.execute("SELECT COUNT(*) FROM environments").fetchone()[0]
            except sqlite3.OperationalError:
                stored = 0
            if stored >= 15:
                break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert 15 <= stored < 70
    assert not (out / "results.json").exists()
    resumed = _cli([scenario, "--out", out, "--workers", "1"], tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    results = json.loads((out / "results.json").read_text())
    assert 0 < results["evaluation"]["evaluated"] <= 70 - 15
    assert results["evaluation"]["reused"] >= 15
    clean = _cli([scenario, "--out", tmp_path / "clean", "--workers", "1"], tmp_path)
    assert clean.returncode == 0, clean.stderr
    assert comparable(results) == comparable(json.loads((tmp_path / "clean" / "results.json").read_text()))


def test_cli_writes_offline_report_and_regenerates_it(tmp_path):
    scenario = write(tmp_path)
    done = _cli([scenario, "--out", tmp_path / "r", "--workers", "1"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "ConSeqOpt" in done.stdout and "report:" in done.stdout
    assert (tmp_path / "r" / "run.log").read_text().strip()
    html = (tmp_path / "r" / "index.html").read_text()
    assert not external_references(html)
    assert "<link" not in html and "@import" not in html
    assert "Failures vs. slots" in html and "Plotly.newPlot" in html
    (tmp_path / "r" / "index.html").unlink()
    regen = subprocess.run([sys.executable, "-m", "toolbox.report", str(tmp_path / "r")],
                           capture_output=True, text=True, timeout=120)
    assert regen.returncode == 0, regen.stderr
    assert (tmp_path / "r" / "index.html").exists()


def test_cli_bad_input_exit_2_one_line_and_nothing_lost(tmp_path):
    scenario = write(tmp_path)
    ok = _cli([scenario, "--out", tmp_path / "r", "--workers", "1"], tmp_path)
    assert ok.returncode == 0
    before = (tmp_path / "r" / "results.json").read_bytes()
    broken = tmp_path / "broken.yaml"
    broken.write_text(scenario.read_text().replace("n_groups: 4", "n_grups: 4"))
    bad = _cli([broken, "--out", tmp_path / "r"], tmp_path)
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
    assert "broken.yaml:9:3: domain.n_grups: unknown key (did you mean 'n_groups'?)" in bad.stderr
    assert (tmp_path / "r" / "results.json").read_bytes() == before
    too_many = write(tmp_path, name="slots.yaml")
    too_many.write_text(too_many.read_text().replace("slots: 3", "slots: 13"))
    bad = _cli([too_many, "--out", tmp_path / "r"], tmp_path)
    assert bad.returncode == 2 and "slots.yaml:5:8: slots: must be <= the library size (12 actions)" in bad.stderr
    assert (tmp_path / "r" / "results.json").read_bytes() == before
    missing = _cli([tmp_path / "absent.yaml"], tmp_path)
    assert missing.returncode == 2 and "scenario file not found" in missing.stderr


def test_new_actions_are_listed_without_retraining(tmp_path):
    path = write(tmp_path)
    text = path.read_text().replace("slots: 3\n", "slots: 3\nnew_actions: 3\n").replace(
        "  - {kind: scp, name: SCP, n_rounds: 1}\n",
        "  - {kind: conseqopt_regressor, name: with new, predict_with_new_actions: true}\n")
    path.write_text(text)
    results = pipeline.run(load_scenario(path), tmp_path / "out", workers=1)
    assert results["sizes"]["n_actions"] == 9 and results["sizes"]["new_actions"] == 3
    for name, m in results["methods"].items():
        lists = np.asarray(m["test_lists"])
        if name == "with new":
            assert (lists[lists < 12] >= 9).any(), "new actions get listed"
            assert set(m["new_actions"]["picked"]) == {results["action_ids"][j] for j in (9, 10, 11)}
        elif name == "oracle":  # the best of everything the scene offers, new actions included
            assert lists.max() >= 9
        elif m["kind"] != "reference":
            assert lists.max() < 9, f"{name} lists an action it never saw"


def test_dagger_on_a_domain_without_closed_loop_is_a_located_error(tmp_path):
    path = write(tmp_path)
    path.write_text(path.read_text() + "evaluation: {dagger_rounds: 1}\n")
    with pytest.raises(ScenarioError, match=re.escape("evaluation.dagger_rounds")) as info:
        pipeline.run(load_scenario(path), tmp_path / "out", workers=1)
    assert "pipe.yaml:" in str(info.value) and "no closed loop" in str(info.value)


def test_domain_that_cannot_be_built_is_a_located_error(tmp_path):
    path = write(tmp_path)
    path.write_text(path.read_text().replace("n_groups: 4", "n_groups: 13"))
    bad = _cli([path, "--out", tmp_path / "r"], tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "pipe.yaml:9:13: domain.n_groups: must be <= n_actions (12)" in bad.stderr


def test_a_second_run_on_the_same_folder_stops_at_once(tmp_path):
    scenario, out = write(tmp_path, delay=0.2), tmp_path / "r"
    first = subprocess.Popen([sys.executable, "-m", "toolbox.run", str(scenario), "--out", str(out),
                              "--workers", "1"], cwd=tmp_path, stderr=subprocess.DEVNULL)
    lock, deadline = out / "store.sqlite.lock", time.time() + 60
    while not (lock.exists() and lock.read_text().strip() == str(first.pid)) and time.time() < deadline:
        time.sleep(0.05)
    second = _cli([scenario, "--out", out, "--workers", "1"], tmp_path)
    still_running = first.poll() is None  # the second run did not wait for the first to end
    first.kill()
    first.wait()
    assert second.returncode == 2 and still_running
    assert second.stderr == (f"{out}: another run (pid {first.pid}) is writing this folder; "
                             "wait for it to end or use another output folder\n")
