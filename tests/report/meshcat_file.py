"""Reading back what a meshcat static HTML file draws: its commands in replay order, the
camera it opens with, the objects and their colours, and the labels of a page overlay."""

from __future__ import annotations

import base64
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
