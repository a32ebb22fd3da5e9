"""Reading back what a meshcat static HTML file draws: its commands in replay order, the
camera it opens with, the objects and their colours, and the labels of a page overlay."""

from __future__ import annotations

import base64
import itertools
import json
import re
from pathlib import Path

import msgpack
import numpy as np

from toolbox.report.meshcat import CameraView


def commands(path: str | Path) -> list[dict]:
    """The file's meshcat commands, in the order the page replays them."""
    page = Path(path).read_text(encoding="utf-8")
    return [msgpack.unpackb(base64.b64decode(m), raw=False, strict_map_key=False)
            for m in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", page)]


def _drake(three: list[float]) -> np.ndarray:
    """A three.js point (y up) in Drake's z-up world."""
    return np.array([three[0], -three[2], three[1]])


def camera(path: str | Path) -> CameraView:
    """The camera pose the page opens with (Drake's world frame)."""
    cmds = commands(path)
    position = next(c["value"] for c in cmds if c.get("type") == "set_property"
                    and c["path"] == "/Cameras/default/rotated/<object>" and c["property"] == "position")
    target = next(c["value"] for c in cmds if c.get("type") == "set_target")
    return CameraView(_drake(position), _drake(target))


def objects(path: str | Path) -> list[tuple[str, str, int]]:
    """``(path, three.js object type, colour)`` of every object set, in replay order."""
    out = []
    for c in commands(path):
        if c.get("type") == "set_object":
            obj = c["object"]
            colour = (obj.get("materials") or [{}])[0].get("color")
            out.append((c["path"], obj["object"]["type"], colour))
    return out


def labels(path: str | Path) -> list[dict]:
    """The labels of the page's overlay (:func:`toolbox.report.meshcat.overlay`)."""
    page = Path(path).read_text(encoding="utf-8")
    return json.loads(re.search(r"var labels = (\[.*?\]), els", page, re.S)[1])


def hex_colour(rgba) -> int:
    """An RGBA in [0, 1] as meshcat stores it (each channel truncated to 0..255)."""
    return int("".join(f"{int(255 * c):02x}" for c in rgba[:3]), 16)


def animations(path: str | Path) -> list[dict]:
    """The file's animation: ``{"path", "clip"}`` per animated object."""
    return next(c["animations"] for c in commands(path) if c.get("type") == "set_animation")


def stepped_paths(path: str | Path) -> list[dict]:
    """Per mover of the page's stepped paths (:mod:`toolbox.report.stepped_paths`), what its
    script draws: ``poses`` ``(T, 3)``, and per step the ``costed`` paths ``(N, S, 2)`` and
    the ``followed`` one ``(S, 2)``, in the world frame."""
    page = Path(path).read_text(encoding="utf-8")
    data = json.loads(re.search(r"<script id=toolbox-stepped-paths>\s*\(function\(\)\{\s*var D = (\{.*?\});", page, re.DOTALL)[1])

    def array(text, dtype):
        return np.frombuffer(base64.b64decode(text), dtype)

    table = array(data["paths"], "<i2").reshape(-1, data["samples"], 2) * data["scale"]
    out = []
    for mover in data["movers"]:
        poses = array(mover["poses"], "<f4").reshape(-1, 3).astype(float)
        counts, picks, followed = (array(mover[k], "<i2") for k in ("counts", "picks", "followed"))
        starts = np.concatenate([[0], np.cumsum(counts)])

        def world(paths, pose):
            c, s = np.cos(pose[2]), np.sin(pose[2])
            return paths @ np.array([[c, s], [-s, c]]) + pose[:2]

        out.append({"poses": poses,
                    "costed": [world(table[picks[a:b]], poses[t]) for t, (a, b) in enumerate(itertools.pairwise(starts))],
                    "followed": [world(table[j], poses[t]) for t, j in enumerate(followed)]})
    return out
