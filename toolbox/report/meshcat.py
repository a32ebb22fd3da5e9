"""Drawing in Drake's Meshcat with plain data, for a domain's recordings and live views.

A :class:`Canvas` is the process's one Meshcat, cleared, drawn on with numpy arrays, RGBA
tuples and ``(x, y, z, yaw)`` poses, so a caller never touches a Drake type. It can record
an animation (timed transforms and visibility) and write everything as one self-contained
HTML file that opens from disk, with a caption, a legend and labels pinned to points of the
scene (:func:`overlay`), or be served live at :meth:`Canvas.web_url`. A :class:`CameraView`
says what meshcat's camera sees from a pose, and :func:`fit_distance` backs it off until
given points are in view.

Meshcat listens on ``localhost`` only; one instance is reused for every canvas of a process
(each instance takes a port). This file knows no domain.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatAnimation, MeshcatParams, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from toolbox.files import atomic_write_text

Colour = tuple[float, float, float, float]
"""Red, green, blue and opacity, each in [0, 1]."""

BLUE: Colour = (0.25, 0.45, 0.95, 0.45)
ORANGE: Colour = (1.0, 0.55, 0.0, 1.0)
GREEN: Colour = (0.1, 0.75, 0.25, 1.0)
RED: Colour = (0.85, 0.1, 0.1, 1.0)

FOV_Y_DEG = 75.0
"""Vertical field of view of meshcat's default perspective camera."""

_MESHCAT: Meshcat | None = None
_ANIMATED = False  # an animation was published on _MESHCAT (Delete() does not remove it)


def shared_meshcat() -> Meshcat:
    """The process's Meshcat, on ``localhost``, started on first use."""
    global _MESHCAT
    if _MESHCAT is None:
        params = MeshcatParams()
        params.host = "localhost"
        _MESHCAT = Meshcat(params)
    return _MESHCAT


def polyline_segments(paths: np.ndarray, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points ``(3, M)`` of the segments of planar paths ``(N, S, 2)`` at height z."""
    paths = np.asarray(paths, dtype=float)
    start = paths[:, :-1, :].reshape(-1, 2)
    end = paths[:, 1:, :].reshape(-1, 2)
    pad = np.full((len(start), 1), z)
    return np.hstack([start, pad]).T.copy(), np.hstack([end, pad]).T.copy()


def css(colour: Colour) -> str:
    """A colour as CSS ``rgba(...)``."""
    r, g, b, a = colour
    return f"rgba({round(255 * r)},{round(255 * g)},{round(255 * b)},{a:g})"


@dataclass(frozen=True)
class CameraView:
    """Meshcat's perspective camera at ``position`` looking at ``target`` (z up)."""

    position: np.ndarray
    target: np.ndarray

    def _frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        forward = np.asarray(self.target, float) - np.asarray(self.position, float)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0.0, 0.0])
        return forward, right, np.cross(right, forward)

    def project(self, points: np.ndarray, aspect: float) -> tuple[np.ndarray, np.ndarray]:
        """Normalized device coordinates ``(n, 2)`` (the view is [-1, 1]²) and depths ``(n,)``
        of world points ``(n, 3)`` on a view ``aspect`` = width / height."""
        forward, right, up = self._frame()
        d = np.asarray(points, float).reshape(-1, 3) - np.asarray(self.position, float)
        depth = d @ forward
        half = np.tan(np.radians(FOV_Y_DEG) / 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            ndc = np.column_stack([(d @ right) / (depth * half * aspect), (d @ up) / (depth * half)])
        return ndc, depth

    def shifted(self, shift_ndc: float, aspect: float) -> CameraView:
        """The same view moved sideways so that its target sits ``shift_ndc`` right of the
        window's centre (e.g. clear of a caption panel on the left)."""
        forward, right, _ = self._frame()
        distance = np.linalg.norm(np.asarray(self.target, float) - np.asarray(self.position, float))
        move = -shift_ndc * distance * np.tan(np.radians(FOV_Y_DEG) / 2) * aspect * right
        return CameraView(np.asarray(self.position, float) + move, np.asarray(self.target, float) + move)

    def sees(self, points: np.ndarray, aspect: float = 4 / 3, margin: float = 0.9,
             near: float = 0.05) -> np.ndarray:
        """Which points fall inside the view (within ``margin`` of its edges, beyond ``near``)."""
        ndc, depth = self.project(points, aspect)
        return (depth > near) & (np.abs(ndc) <= margin).all(axis=1)


def fit_distance(target: Sequence[float], direction: Sequence[float], points: np.ndarray,
                 aspect: float = 4 / 3, margin: float = 0.8, longest: float = 200.0) -> float:
    """The smallest distance along ``direction`` from ``target`` at which a camera looking at
    ``target`` sees every point (``longest`` if none does)."""
    target = np.asarray(target, float)
    direction = np.asarray(direction, float) / np.linalg.norm(direction)

    def ok(s: float) -> bool:
        return bool(CameraView(target + s * direction, target).sees(points, aspect, margin).all())

    low, high = 1e-3, 0.5
    while not ok(high):
        low, high = high, 2 * high
        if high > longest:
            return longest
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if ok(mid) else (mid, high)
    return high


def tube_mesh(points: np.ndarray, radius: float, sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A tube of ``radius`` around a polyline ``(n, 3)``: vertices ``(3, V)``, faces ``(3, M)``."""
    p = np.asarray(points, float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-9])
    p = p[keep]
    if len(p) < 2:
        p = np.vstack([p[:1], p[:1] + [0.0, 0.0, 1e-6]])
    tangent = np.gradient(p, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.cross(tangent[0], [0.0, 0.0, 1.0] if abs(tangent[0][2]) < 0.9 else [1.0, 0.0, 0.0])
    ring = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    rings = []
    for t in tangent:  # parallel transport: the tube does not twist
        normal = normal - (normal @ t) * t
        normal /= np.linalg.norm(normal)
        binormal = np.cross(t, normal)
        rings.append(np.outer(np.cos(ring), normal) + np.outer(np.sin(ring), binormal))
    vertices = (p[:, None, :] + radius * np.asarray(rings)).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(p) - 1), np.arange(sides), indexing="ij")
    a, b = i * sides + j, i * sides + (j + 1) % sides
    faces = np.concatenate([np.stack([a, a + sides, b + sides], axis=-1).reshape(-1, 3),
                            np.stack([a, b + sides, b], axis=-1).reshape(-1, 3)])
    return vertices.T.copy(), faces.T.astype(np.int32).copy()


OVERLAY_CSS = """
#toolbox-panel{position:fixed;left:10px;top:10px;max-width:440px;background:rgba(255,255,255,.93);
 border:1px solid #ccd;border-radius:6px;padding:8px 12px;font:12.5px/1.35 -apple-system,Segoe UI,
 Helvetica,Arial,sans-serif;color:#1d2327;z-index:10}
#toolbox-panel h1{font-size:14px;margin:0 0 4px} #toolbox-panel p{margin:2px 0}
#toolbox-panel .key{display:inline-block;margin:2px 10px 0 0;max-width:100%}
#toolbox-panel .sw{display:inline-block;width:18px;height:4px;margin:0 5px 2px 0;vertical-align:middle}
#toolbox-panel .sw.box{width:11px;height:11px} #toolbox-panel .sw.thin{height:1px}
#toolbox-panel .sw.dot{width:10px;height:10px;border-radius:50%}
#toolbox-panel button{float:right;border:0;background:none;cursor:pointer;color:#5b6670}
.toolbox-label{position:fixed;transform:translate(-50%,-120%);padding:0 5px;border-radius:8px;
 font:bold 12px/16px Helvetica,Arial,sans-serif;color:#fff;pointer-events:none;z-index:9;display:none;
 text-shadow:0 0 2px #000}
"""

OVERLAY_JS = """
(function(){
  var labels = %s, els = labels.map(function(l){
    var d = document.createElement('div'); d.className = 'toolbox-label'; d.textContent = l.text;
    d.style.background = l.colour; document.body.appendChild(d); return d; });
  function tick(){
    if (typeof viewer !== 'undefined' && viewer.camera) {
      var V = viewer.camera.position.constructor, w = window.innerWidth, h = window.innerHeight;
      viewer.camera.updateMatrixWorld();
      labels.forEach(function(l, i){
        var v, el = els[i];
        if (l.path) {
          var node = viewer.scene_tree.find(['drake'].concat(l.path.split('/')));
          v = new V(); node.object.getWorldPosition(v); v.y += l.lift;
        } else { v = new V(l.p[0], l.p[2], -l.p[1]); }
        v.project(viewer.camera);
        if (v.z > 1 || v.z < -1) { el.style.display = 'none'; return; }
        el.style.display = 'block';
        el.style.left = ((v.x + 1) / 2 * w) + 'px'; el.style.top = ((1 - v.y) / 2 * h) + 'px'; });
    }
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
})();
"""


@dataclass(frozen=True)
class Key:
    """One legend entry: a label and its colour, drawn as a ``line``, ``thin`` line, ``box`` or ``dot``."""

    label: str
    colour: Colour
    shape: str = "line"


def overlay(title: str, lines: Sequence[str], keys: Sequence[Key] = (),
            labels: Sequence[tuple[str, Sequence[float] | str, Colour]] = (), lift_m: float = 1.0) -> str:
    """HTML for a recording's page: a caption panel (title, lines of text, legend; it can be
    hidden) and labels ``(text, where, colour)`` that stay on their point as the camera moves:
    ``where`` is a world point ``xyz`` or the path of a drawn object (the label rides ``lift_m``
    above it as it moves in the animation)."""
    legend = "".join(f"<span class=key><span class='sw {html.escape(k.shape)}' style='background:"
                     f"{css(k.colour)}'></span>{html.escape(k.label)}</span>" for k in keys)
    body = "".join(f"<p>{html.escape(line)}</p>" for line in lines)
    data = json.dumps([{"text": t, "colour": css(c), "lift": lift_m,
                        **({"path": where.strip("/")} if isinstance(where, str) else {"p": [float(v) for v in where]})}
                       for t, where, c in labels])
    script = OVERLAY_JS % data.replace("</", "<\\/")
    return (f"<style>{OVERLAY_CSS}</style><div id=toolbox-panel><button title='hide' onclick=\""
            "this.parentNode.style.display='none'\">✕</button>"
            f"<h1>{html.escape(title)}</h1>{body}<div>{legend}</div></div>"
            f"<script>{script}</script>")


class Canvas:
    """The shared Meshcat with everything drawn before deleted (see the module docstring)."""

    def __init__(self) -> None:
        global _ANIMATED
        self.meshcat = shared_meshcat()
        self.meshcat.Delete()
        self.meshcat.DeleteRecording()
        if _ANIMATED:  # else the last canvas's animation would play on this one
            self.meshcat.SetAnimation(MeshcatAnimation())
            _ANIMATED = False

    def camera(self, position: Sequence[float], target: Sequence[float]) -> None:
        """Place the camera (the user can still orbit, pan and zoom from there)."""
        self.meshcat.SetCameraPose(np.asarray(position, dtype=float), np.asarray(target, dtype=float))

    def polyline(self, name: str, points: np.ndarray, width: float, colour: Colour) -> None:
        """A line through ``points`` ``(n, 3)``."""
        self.meshcat.SetLine(name, np.asarray(points, dtype=float).T, width, Rgba(*colour))

    def segments(self, name: str, start: np.ndarray, end: np.ndarray, width: float,
                 colour: Colour) -> None:
        """Separate segments from ``start[:, i]`` to ``end[:, i]`` (both ``(3, M)``)."""
        self.meshcat.SetLineSegments(name, start, end, width, Rgba(*colour))

    def coloured_mesh(self, name: str, vertices: np.ndarray, faces: np.ndarray,
                      colours: np.ndarray) -> None:
        """Triangles: ``vertices`` ``(3, V)``, ``faces`` ``(3, M)`` vertex indices and
        per-vertex ``colours`` ``(3, V)`` (RGB in [0, 1])."""
        self.meshcat.SetTriangleColorMesh(name, np.asfortranarray(vertices, dtype=float),
                                          np.asfortranarray(faces, dtype=np.int32),
                                          np.asfortranarray(colours, dtype=float))

    def box(self, name: str, size: Sequence[float], colour: Colour) -> None:
        self.meshcat.SetObject(name, Box(*(float(s) for s in size)), Rgba(*colour))

    def cylinder(self, name: str, radius: float, length: float, colour: Colour) -> None:
        self.meshcat.SetObject(name, Cylinder(radius, length), Rgba(*colour))

    def sphere(self, name: str, radius: float, colour: Colour) -> None:
        self.meshcat.SetObject(name, Sphere(radius), Rgba(*colour))

    def tube(self, name: str, points: np.ndarray, radius: float, colour: Colour) -> None:
        """A polyline ``(n, 3)`` drawn as a tube of ``radius`` m: thick at any zoom, unlike
        lines, which WebGL draws one pixel wide."""
        vertices, faces = tube_mesh(points, radius)
        self.meshcat.SetTriangleMesh(name, np.asfortranarray(vertices), np.asfortranarray(faces),
                                     Rgba(*colour))

    def hide_grid(self) -> None:
        """Hide meshcat's ground grid and axes (for scenes with their own ground)."""
        self.meshcat.SetProperty("/Grid", "visible", False)
        self.meshcat.SetProperty("/Axes", "visible", False)

    def opacity(self, name: str, value: float) -> None:
        """Scale the opacity of everything drawn under ``name`` (e.g. to see through a wall)."""
        self.meshcat.SetProperty(name, "modulated_opacity", float(value))

    def place(self, name: str, xyz: Sequence[float], yaw_rad: float | None = None,
              time_s: float | None = None) -> None:
        """Move an object to ``xyz``, turned by ``yaw_rad`` about z if given; at ``time_s`` of
        the recording if given."""
        p = [float(v) for v in xyz]
        X = RigidTransform(p) if yaw_rad is None else RigidTransform(
            RotationMatrix.MakeZRotation(float(yaw_rad)), p)
        if time_s is None:
            self.meshcat.SetTransform(name, X)
        else:
            self.meshcat.SetTransform(name, X, time_s)

    def visible(self, name: str, visible: bool, time_s: float | None = None) -> None:
        if time_s is None:
            self.meshcat.SetProperty(name, "visible", visible)
        else:
            self.meshcat.SetProperty(name, "visible", visible, time_s)

    def start_recording(self, frames_per_second: float) -> None:
        """Record the timed calls that follow (drawing itself is not replayed)."""
        self.meshcat.StartRecording(frames_per_second=frames_per_second,
                                    set_visualizations_while_recording=False)

    def finish_recording(self) -> None:
        """Stop recording and make the animation part of the scene."""
        global _ANIMATED
        self.meshcat.StopRecording()
        self.meshcat.PublishRecording()
        _ANIMATED = True

    def publish_recording_of(self, visualizer) -> None:
        """Stop the recording of a ``MeshcatVisualizer`` drawing on this canvas and make it
        the canvas's animation."""
        global _ANIMATED
        visualizer.StopRecording()
        visualizer.PublishRecording()
        _ANIMATED = True

    def write_html(self, path: str | Path, extra_html: str = "") -> Path:
        """Everything drawn (and the animation) as one self-contained HTML file, with
        ``extra_html`` (e.g. an :func:`overlay`) at the end of its body."""
        out = Path(path)
        page = self.meshcat.StaticHtml()
        if extra_html:
            cut = page.rfind("</body>")
            page = page[:cut] + extra_html + page[cut:] if cut >= 0 else page + extra_html
        atomic_write_text(out, page)
        return out

    def web_url(self) -> str:
        return self.meshcat.web_url()
