"""Drawing in Drake's Meshcat with plain data, for a domain's recordings and live views.

A :class:`Canvas` is the process's one Meshcat, cleared, drawn on with numpy arrays, RGBA
tuples and ``(x, y, z, yaw)`` poses, so a caller never touches a Drake type. It can record
an animation (timed transforms and visibility) and write everything as one self-contained
HTML file that opens from disk, or be served live at :meth:`Canvas.web_url`.

Meshcat listens on ``localhost`` only; one instance is reused for every canvas of a process
(each instance takes a port). This file knows no domain.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatAnimation, MeshcatParams, Rgba
from pydrake.math import RigidTransform, RotationMatrix

from toolbox.files import atomic_write_text

Colour = tuple[float, float, float, float]
"""Red, green, blue and opacity, each in [0, 1]."""

BLUE: Colour = (0.25, 0.45, 0.95, 0.45)
ORANGE: Colour = (1.0, 0.55, 0.0, 1.0)
GREEN: Colour = (0.1, 0.75, 0.25, 1.0)
RED: Colour = (0.85, 0.1, 0.1, 1.0)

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

    def write_html(self, path: str | Path) -> Path:
        """Everything drawn (and the animation) as one self-contained HTML file."""
        out = Path(path)
        atomic_write_text(out, self.meshcat.StaticHtml())
        return out

    def web_url(self) -> str:
        return self.meshcat.web_url()
