"""Pictures of the rover for the report (PNG, drawn with Pillow).

The overhead colour map, the cost map and the texton map of a test map; closed-loop runs of
the main methods drawn on the map (in the report's colours, with a legend); and the N
trajectories that ConSeqOpt and Green–Kelly choose from one rover state (the paper's third
figure).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from toolbox.domain import ReportContext
from toolbox.report import plots
from toolbox.report.wording import closed_loop_info

Colour = tuple[float, float, float, float]


def method_colours(results: Mapping, names) -> dict[str, Colour]:
    """RGBA in [0, 1] of each name: the report's colour of a method, else the colour the
    domain gives a built-in policy (black for Green–Kelly)."""
    report = plots.method_colours(list(results.get("methods") or {}))
    builtin = closed_loop_info(results)["colours"]
    out = {}
    for name in names:
        if name is None:
            continue
        code = report.get(name) or builtin.get(name) or "#555555"
        out[name] = (*(int(code[i:i + 2], 16) / 255.0 for i in (1, 3, 5)), 1.0)
    return out


def _rgb(colour: Colour) -> tuple[int, int, int]:
    return tuple(round(255 * c) for c in colour[:3])


def _hex(colour: Colour) -> str:
    return "#" + "".join(f"{c:02x}" for c in _rgb(colour))


def _scale(shape: tuple[int, int], target: int = 640) -> int:
    return max(1, target // max(shape))


def _save(image: np.ndarray | Image.Image, path: Path, scale: int) -> Path:
    img = image if isinstance(image, Image.Image) else Image.fromarray(image)
    if scale > 1 and not isinstance(image, Image.Image):
        img = img.resize((img.width * scale, img.height * scale), Image.NEAREST)
    img.save(path, optimize=True)
    return path


def cost_image(cost_per_m: np.ndarray) -> np.ndarray:
    """Cost map as RGB: log cost from light yellow (cheap) to dark red; lethal black."""
    finite = np.isfinite(cost_per_m)
    out = np.zeros(cost_per_m.shape + (3,), dtype=np.uint8)
    if finite.any():
        c = np.log(np.where(finite, cost_per_m, 1.0))
        lo, hi = c[finite].min(), c[finite].max()
        t = np.clip((c - lo) / (hi - lo if hi > lo else 1.0), 0, 1)
        low, high = np.array([255, 247, 188]), np.array([140, 20, 10])
        out[finite] = (low + (high - low) * t[finite, None]).astype(np.uint8)
    return out


def label_image(labels: np.ndarray) -> np.ndarray:
    rng = np.random.default_rng(3)
    palette = rng.integers(40, 255, size=(int(labels.max()) + 1, 3)).astype(np.uint8)
    return palette[labels]


def _pixels(terrain, xy: np.ndarray, scale: int) -> list[tuple[float, float]]:
    rows, cols = terrain.cell_of(np.asarray(xy, dtype=float))
    return [(float(c) * scale + scale / 2, float(r) * scale + scale / 2) for r, c in zip(rows, cols)]


def _main_methods(results: Mapping, closed: Mapping) -> list[str]:
    """The policies drawn on the runs picture: the learned methods, the fixed list, the
    baseline and the oracle (the others are in the report's tables)."""
    shown = plots.shown_methods(results) | {closed_loop_info(results)["baseline"], "oracle"}
    return [m for m in closed["methods"] if m in shown]


def navigation_pictures(domain, context: ReportContext, results: Mapping) -> list[dict]:
    out_dir = Path(context.out_dir) / "pictures"
    out_dir.mkdir(parents=True, exist_ok=True)
    assets: list[dict] = []
    terrain = domain.terrain("test", 0)
    scale = _scale(terrain.shape)
    section = "Terrain, runs and chosen trajectories"
    _save(terrain.overhead_rgb, out_dir / "overhead.png", scale)
    _save(cost_image(terrain.cost_per_m), out_dir / "cost.png", scale)
    _save(label_image(domain.texton_labels("test", 0)), out_dir / "textons.png", scale)
    assets += [
        {"kind": "image", "section": section, "path": "pictures/overhead.png",
         "caption": "Overhead colour map of test map 0 (what the texton features see)."},
        {"kind": "image", "section": section, "path": "pictures/cost.png",
         "caption": "Cost map of test map 0: log mobility cost from yellow (cheap) to dark red; black is lethal."},
        {"kind": "image", "section": section, "path": "pictures/textons.png",
         "caption": "Texton map of test map 0 (25 k-means centres of the filter-bank responses)."},
    ]
    closed_loop = results.get("closed_loop")
    if closed_loop:
        budget = max(closed_loop, key=int)
        runs = [r for r in closed_loop[budget]["runs"] if r["map_index"] == 0][:4]
        methods = _main_methods(results, closed_loop[budget])
        colours = method_colours(results, methods)
        names = closed_loop_info(results)["display_names"]
        if runs:
            img = Image.fromarray(terrain.overhead_rgb).resize(
                (terrain.shape[1] * scale, terrain.shape[0] * scale), Image.NEAREST)
            draw = ImageDraw.Draw(img)
            for run in runs:
                for name in methods:
                    path = run["results"][name].get("path_m")
                    if path and len(path) > 1:
                        draw.line(_pixels(terrain, np.asarray(path), scale), fill=_rgb(colours[name]), width=3)
                (sx, sy), (gx, gy) = (_pixels(terrain, np.array([run["start_pose"][:2]]), scale)[0],
                                      _pixels(terrain, np.array([run["goal_m"]]), scale)[0])
                draw.ellipse([sx - 6, sy - 6, sx + 6, sy + 6], outline=(255, 255, 255), width=3)
                draw.rectangle([gx - 6, gy - 6, gx + 6, gy + 6], outline=(255, 255, 0), width=3)
            _save(img, out_dir / "runs.png", 1)
            assets.append({"kind": "image", "section": section, "path": "pictures/runs.png",
                           "caption": f"Closed-loop runs on test map 0 at N = {budget} (circle: start, "
                                      "square: goal).",
                           "legend": [{"label": names.get(n, n), "colour": _hex(colours[n])} for n in methods]})
    if context.main_method is not None:
        assets += _chosen_at_one_step(domain, context, terrain, scale, out_dir, section)
    return assets


def _chosen_at_one_step(domain, context: ReportContext, terrain, scale: int, out_dir: Path,
                        section: str) -> list[dict]:
    """The paper's third figure: N paths from one state, ConSeqOpt vs. Green–Kelly."""
    n_test = context.outcomes["test"]["cost"].shape[0]
    state = index = None
    for i in range(n_test):
        candidate = context.environment("test", i)
        if candidate.map_index == 0:
            state, index = candidate, i
            break
    if state is None:
        return []
    chosen = np.asarray(context.lists[context.main_method][index])
    gk = np.asarray(domain.green_kelly_order())[: len(chosen)]
    x, y = state.pose[:2]
    window = 24.0
    assets = []
    for label, indices, colour in ((context.main_method, chosen, (30, 144, 255)),
                                   ("Green–Kelly", gk, (0, 0, 0))):
        paths = domain.candidate_paths_m(state, indices)
        img = Image.fromarray(terrain.overhead_rgb).resize(
            (terrain.shape[1] * scale, terrain.shape[0] * scale), Image.NEAREST)
        draw = ImageDraw.Draw(img)
        for p in paths:
            draw.line(_pixels(terrain, p, scale), fill=colour, width=2)
        best = int(np.argmin(context.outcomes["test"]["cost"][index, indices]))
        draw.line(_pixels(terrain, paths[best], scale), fill=(255, 215, 0), width=4)
        corner = _pixels(terrain, np.array([[x - window, y - window], [x + window, y + window]]), scale)
        box = (min(corner[0][0], corner[1][0]), min(corner[0][1], corner[1][1]),
               max(corner[0][0], corner[1][0]), max(corner[0][1], corner[1][1]))
        crop = img.crop(tuple(int(v) for v in box)).resize((420, 420), Image.NEAREST)
        name = "chosen_" + ("conseqopt" if label != "Green–Kelly" else "green_kelly") + ".png"
        crop.save(out_dir / name, optimize=True)
        assets.append({"kind": "image", "section": section, "path": f"pictures/{name}",
                       "caption": f"The {len(indices)} trajectories {label} costs from test state {index} "
                                  "(gold: the cheapest, which the rover follows)."})
    return assets

