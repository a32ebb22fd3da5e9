"""A replay as large as the committed reports can ask for stays small and still holds every
step: three policies at the step limit (150 steps), each costing N = 30 of a 961-path library
every step (the learned one a different 30 each step), on a 256 x 256 map."""

from __future__ import annotations

import numpy as np

from tests.report import meshcat_file
from toolbox.navigation.map_files import TerrainMap
from toolbox.navigation.recording import Drive, RoverRun, ground_mesh, record_rover_run
from toolbox.navigation.report_assets import RECORDING_MESH_VERTICES
from toolbox.report.stepped_paths import CLOCK

MAX_BYTES = 3_000_000
STEPS, N, LEVELS, SAMPLES, LENGTH_M, CELL_M = 150, 30, 31, 21, 10.0, 0.5


def library() -> np.ndarray:
    """Paths ``(LEVELS², SAMPLES, 2)`` in the rover frame whose curvature goes linearly from k0 to k1."""
    k0, k1 = (k.ravel() for k in np.meshgrid(*2 * [np.linspace(-0.5, 0.5, LEVELS)], indexing="ij"))
    s = np.linspace(0.0, LENGTH_M, 8 * (SAMPLES - 1) + 1)
    heading = k0[:, None] * s + (k1 - k0)[:, None] * s ** 2 / (2 * LENGTH_M)
    ds = s[1] - s[0]
    xy = np.stack([np.cumsum(np.cos(heading), axis=1), np.cumsum(np.sin(heading), axis=1)], axis=-1) * ds
    xy -= xy[:, :1]
    return xy[:, ::8], heading[:, ::8]


def drive(rng, label: str, colour, orders) -> Drive:
    """A drive of ``STEPS`` steps: at each, the paths ``orders(t)`` costed, one followed a quarter of its length."""
    paths, headings = library()
    poses = [np.array([64.0, 64.0, rng.uniform(-np.pi, np.pi)])]
    candidates, chosen = [], []
    for t in range(STEPS):
        x, y, theta = poses[-1]
        c, s = np.cos(theta), np.sin(theta)
        order = orders(t)
        world = paths[order] @ np.array([[c, s], [-s, c]]) + [x, y]
        best = int(rng.integers(len(order)))
        candidates.append(world)
        chosen.append(best)
        poses.append(np.array([*world[best, 5], theta + headings[order[best], 5]]))
    return Drive(label, colour, np.array(poses), candidates, chosen, f"hits the step limit after {STEPS} steps")


def worst_case_run() -> RoverRun:
    rng = np.random.default_rng(3)
    size = 256
    rows, cols = np.mgrid[0:size, 0:size]
    overhead = np.stack([120 + 60 * np.sin(rows / 9.0), 140 + 50 * np.cos(cols / 7.0),
                         90 + 40 * np.sin((rows + cols) / 13.0)], axis=-1) + rng.normal(0, 8, (size, size, 3))
    terrain = TerrainMap(np.clip(overhead, 0, 255).astype(np.uint8), np.ones((size, size)), None, (), CELL_M)
    vertices, faces, colours = ground_mesh(terrain, RECORDING_MESH_VERTICES)
    n_paths = LEVELS ** 2
    fixed, green_kelly = rng.choice(n_paths, N, replace=False), np.arange(0, n_paths, n_paths // N)[:N]
    drives = [drive(rng, "learned", (0.84, 0.15, 0.16, 1.0), lambda t: rng.choice(n_paths, N, replace=False)),
              drive(rng, "fixed", (0.17, 0.63, 0.17, 1.0), lambda t: fixed),
              drive(rng, "Green–Kelly", (0.0, 0.0, 0.0, 1.0), lambda t: green_kelly)]
    return RoverRun(vertices, faces, colours, drives, drives[0].poses[0], np.array([100.0, 100.0]),
                    "Test run 0 (map 0), N = 30", ["why", "what"])


def test_a_replay_at_the_step_limit_with_n_30_fits_in_3_mb_and_keeps_every_step(tmp_path):
    run = worst_case_run()
    out = record_rover_run(run, tmp_path / "rover.html")
    assert out.stat().st_size <= MAX_BYTES
    drawn = {path: kind for path, kind, _ in meshcat_file.objects(out)}
    assert drawn["/drake/terrain"] == "Mesh"
    assert {f"/drake/drives/{k}/rover" for k in range(3)} | {"/drake/markers/start", "/drake/markers/goal"} <= set(drawn)
    steps = meshcat_file.stepped_paths(out)
    assert len(steps) == 3
    for drive, drawn_steps in zip(run.drives, steps):
        assert len(drawn_steps["poses"]) == STEPS + 1 and len(drawn_steps["costed"]) == STEPS
        for t in (0, STEPS // 2, STEPS - 1):  # the paths drawn at step t are the ones costed there
            np.testing.assert_allclose(drawn_steps["costed"][t], drive.candidates[t], atol=2e-3)
            np.testing.assert_allclose(drawn_steps["followed"][t], drive.candidates[t][drive.chosen[t]], atol=2e-3)
    animated = {a["path"]: a for a in meshcat_file.animations(out)}
    clock = animated[f"/drake/{CLOCK}"]["clip"]["tracks"][0]["keys"]
    assert clock[-1]["value"][0] == STEPS
    assert len(animated["/drake/drives/0/rover"]["clip"]["tracks"][0]["keys"]) == STEPS + 1
