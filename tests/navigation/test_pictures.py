"""The rover's report pictures: terrain maps, runs drawn on the map, the paths chosen at one
state, and what report_assets adds for recordings."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from toolbox.closed_loop import summarize_closed_loop
from toolbox.domain import ReportContext
from toolbox.navigation.domain import NavigationDomain
from toolbox.navigation.pictures import cost_image
from toolbox.navigation.report_assets import report_assets

from .helpers import small_config


@pytest.fixture(scope="module")
def domain():
    return NavigationDomain(small_config(), random_seed=11)


def test_cost_image_runs_from_cheap_yellow_to_dark_red_and_lethal_black():
    cost = np.array([[1.0, 10.0], [100.0, np.inf]])
    image = cost_image(cost)
    assert image[0, 0].tolist() == [255, 247, 188] and image[1, 0].tolist() == [140, 20, 10]
    assert image[1, 1].tolist() == [0, 0, 0]
    assert image[0, 1].tolist() == [197, 133, 99]  # halfway in log cost


def _context(tmp_path, domain, n_recordings: int) -> ReportContext:
    n_test, n_paths = 4, domain.library.n_paths
    states = [domain.environment("test", i) for i in range(n_test)]
    cost = np.array([[e.cost for e in domain.evaluate(s, domain.action_ids())] for s in states])
    lists = np.tile(np.arange(5), (n_test, 1))
    policy = lambda features, n: np.arange(n_paths)  # noqa: E731
    return ReportContext(out_dir=tmp_path, action_ids=tuple(domain.action_ids()), n_library=n_paths,
                         outcomes={"test": {"cost": cost, "success": cost < cost.max()}},
                         lists={"learned": lists}, main_method="learned", n_recordings=n_recordings,
                         environment=lambda split, i: states[i], arrays=None,
                         policies={"learned": policy})


def test_report_assets_draw_the_terrain_the_runs_and_the_chosen_paths(tmp_path, domain):
    closed = domain.closed_loop("test", [0, 1, 2], {"learned": lambda f, n: np.arange(n)}, 5)
    closed["summary"] = summarize_closed_loop(closed, "green_kelly", resamples=100)
    results = {"closed_loop": {"5": closed}, "sizes": {"slots": 5}, "closed_loop_info": domain.closed_loop_info,
               "methods": {"learned": {"kind": "conseqopt_regressor", "role": "learned"}}}
    assets = report_assets(domain, _context(tmp_path, domain, n_recordings=0), results)
    paths = [a["path"] for a in assets]
    assert paths == ["pictures/overhead.png", "pictures/cost.png", "pictures/textons.png",
                     "pictures/runs.png", "pictures/chosen_conseqopt.png",
                     "pictures/chosen_green_kelly.png"]
    terrain = domain.terrain("test", 0)
    scale = max(1, 640 // max(terrain.shape))
    overhead = Image.open(tmp_path / "pictures" / "overhead.png")
    assert overhead.size == (terrain.shape[1] * scale, terrain.shape[0] * scale)
    assert Image.open(tmp_path / "pictures" / "chosen_conseqopt.png").size == (420, 420)
    runs = assets[3]
    assert runs["caption"] == "Closed-loop runs on test map 0 at N = 5 (circle: start, square: goal)."
    # a legend in display names and the report's colours; random order is not drawn
    assert runs["legend"] == [{"label": "learned", "colour": "#1f77b4"}, {"label": "Green–Kelly", "colour": "#000000"},
                              {"label": "oracle (whole library)", "colour": "#7f7f7f"}]
    drawn = np.asarray(Image.open(tmp_path / "pictures" / "runs.png").convert("RGB")).reshape(-1, 3)
    assert (drawn == [31, 119, 180]).all(axis=1).any() and not (drawn == [227, 119, 194]).all(axis=1).any()
    assert assets[4]["caption"].startswith("The 5 trajectories learned costs from test state 0")
    assert {a["section"] for a in assets} == {"Terrain, runs and chosen trajectories"}

    # without closed-loop results there is no runs picture; a recording comes when asked for
    again = report_assets(domain, _context(tmp_path, domain, n_recordings=1), {"sizes": {"slots": 5}})
    assert "pictures/runs.png" not in [a["path"] for a in again]
    assert again[-1]["kind"] == "recording" and again[-1]["path"] == "recordings/rover_test_000.html"
