"""``python -m toolbox.manipulation.library SCENARIO --out FILE`` without ``--run``: it plans the
scenario's training problems with the complete planner itself (even when the scenario names
the very library file it is about to write) and the library it writes then loads."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from tests.manipulation.scene.test_moveit import write_problems
from toolbox.manipulation.library import _solve, planned_solutions
from toolbox.registry import build_domain
from toolbox.scenario import load_scenario


def _scenario(tmp_path, problems):
    path = tmp_path / "run.yaml"
    path.write_text(f"""\
name: library_run
random_seed: 3
train: 4
test: 2
slots: 2
domain:
  kind: manipulation
  scenes: {{kind: moveit_problems, problems: {problems}, train_fraction: 0.5,
            train_families: [shelf, table], test_families: [shelf, table]}}
  seeds: {{n_left: 0, n_right: 0, n_direct: 0, n_waypoints: 12, library_file: lib.json}}
  optimizer: {{kind: chomp, max_iterations: 10}}
  fallback: {{enabled: false, max_queries: 3000}}
methods:
  - {{kind: static_greedy, name: static greedy}}
report: {{recordings: 0}}
""")
    return path


def test_the_library_command_plans_the_training_problems_and_its_file_loads(tmp_path):
    scenario = _scenario(tmp_path, write_problems(tmp_path / "problems", n=4))
    solved, names, planned = planned_solutions(str(scenario), workers=1)
    assert planned.domain.seeds.library_file is None and len(names) == 7
    assert 2 <= len(solved) <= 4
    index, q_start, q_goal, path = _solve(str(scenario), 0)  # a problem's solution: the same again
    if path is not None:
        np.testing.assert_array_equal(path, solved[0][2])
        np.testing.assert_array_equal(path[[0, -1]], np.stack([q_start, q_goal]).astype(path.dtype))
    out = tmp_path / "lib.json"
    done = subprocess.run([sys.executable, "-m", "toolbox.manipulation.library", str(scenario), "--out", str(out),
                           "--seeds", "2", "--knots", "2", "--workers", "1"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"2 seeds from {len(solved)} solved training problems" in done.stdout
    assert "planning training problems: 4/4 problem in" in done.stdout  # progress off a terminal
    assert json.loads(out.read_text())["source"]["solved_training"] == len(solved)
    domain = build_domain(load_scenario(scenario).domain, 3)  # the scenario loads now, with its library
    assert domain.action_ids()[-2:] == ["data_00", "data_01"]


def test_the_library_command_refuses_a_bad_scenario_in_one_line(tmp_path):
    scenario = tmp_path / "bad.yaml"
    scenario.write_text("name: x\nrandom_seed: 1\ntrain: 2\ntest: 2\nslots: 1\ndomain: {kind: manipulation, "
                        "seeds: {n_direct: two}}\nmethods: [{kind: static_greedy}]\n")
    done = subprocess.run([sys.executable, "-m", "toolbox.manipulation.library", str(scenario), "--out",
                           str(tmp_path / "lib.json")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and f"{scenario}:6:" in done.stderr and "n_direct" in done.stderr
