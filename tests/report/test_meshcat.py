"""The generic Meshcat canvas: localhost only, cleared per canvas, one offline HTML file."""

import numpy as np

from tests.conftest import external_references
from toolbox.report.meshcat import BLUE, GREEN, RED, Canvas, polyline_segments


def test_polyline_segments_join_consecutive_samples_at_a_height():
    paths = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]],
                      [[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]]])
    start, end = polyline_segments(paths, 0.5)
    assert start.shape == end.shape == (3, 4)
    np.testing.assert_allclose(start.T, [[0, 0, .5], [1, 0, .5], [5, 5, .5], [6, 5, .5]])
    np.testing.assert_allclose(end.T, [[1, 0, .5], [1, 2, .5], [6, 5, .5], [6, 6, .5]])


def _draw_terrain(canvas: Canvas, n: int) -> None:
    rows, cols = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    vertices = np.stack([rows.ravel(), cols.ravel(), np.zeros(n * n)]).astype(float)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel()
    canvas.coloured_mesh("terrain", vertices, np.stack([a, b, c]), np.full((3, n * n), 0.5))


def test_canvas_records_an_animation_into_one_offline_file(tmp_path):
    canvas = Canvas()
    assert canvas.web_url().startswith("http://localhost:")
    canvas.camera([5.0, -5.0, 5.0], [0.0, 0.0, 0.0])
    _draw_terrain(canvas, 40)
    canvas.polyline("path", np.column_stack([np.linspace(0, 3, 10), np.zeros(10), np.ones(10)]), 3.0, RED)
    start, end = polyline_segments(np.zeros((2, 4, 2)) + np.arange(4)[None, :, None], 0.1)
    canvas.segments("fan", start, end, 1.5, BLUE)
    canvas.box("body", (1.0, 0.5, 0.3), GREEN)
    canvas.cylinder("goal", 0.5, 0.2, RED)
    canvas.place("goal", [3.0, 0.0, 0.1])
    canvas.start_recording(frames_per_second=4.0)
    for t in range(8):
        canvas.place("body", [0.4 * t, 0.0, 0.2], yaw_rad=0.1 * t, time_s=0.25 * t)
        canvas.visible("fan", t % 2 == 0, 0.25 * t)
    canvas.finish_recording()
    page = canvas.write_html(tmp_path / "animation.html").read_text()
    assert len(page) > 100_000 and "<script" in page
    assert external_references(page) == []
    assert "<link" not in page.split("<script", 1)[0]

    # a new canvas starts empty: the terrain mesh and the animation are gone from its file
    empty = Canvas().write_html(tmp_path / "empty.html").read_text()
    assert len(empty) < len(page) - 20_000


def test_a_new_canvas_drops_the_last_animation(tmp_path):
    empty = len(Canvas().write_html(tmp_path / "before.html").read_text())
    canvas = Canvas()
    canvas.box("body", (1.0, 0.5, 0.3), GREEN)
    canvas.start_recording(frames_per_second=30.0)
    for t in range(600):
        canvas.place("body", [0.01 * t, 0.0, 0.2], yaw_rad=0.01 * t, time_s=t / 30.0)
    canvas.finish_recording()
    animated = len(canvas.write_html(tmp_path / "animated.html").read_text())
    after = len(Canvas().write_html(tmp_path / "after.html").read_text())
    assert animated > empty + 20_000
    assert after < empty + 2_000
