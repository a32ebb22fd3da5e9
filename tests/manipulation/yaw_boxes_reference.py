"""The yaw-only box obstacles and their signed distance as the toolbox first had them: kept as
the reference the obstacle module is checked against, bit for bit (tests and benchmark only).

Every obstacle of a scene (the table, the target, walls, roofs, clutter) is a box with a yaw
about the world z axis. CHOMP and the features need the distance from many points to all
boxes at once: :func:`signed_distance` does that in one vectorized call and returns the
gradient too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Box:
    """A box of full extents ``size_m`` centred at ``center_m``, turned ``yaw_rad`` about z."""

    name: str
    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float]
    yaw_rad: float = 0.0

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "center_m": list(self.center_m),
            "size_m": list(self.size_m),
            "yaw_rad": self.yaw_rad,
        }


@dataclass(frozen=True)
class BoxSet:
    """Boxes stacked into arrays for vectorized distance queries."""

    centers: np.ndarray  # (K, 3)
    half_sizes: np.ndarray  # (K, 3)
    rotations: np.ndarray  # (K, 3, 3), R_WB

    @staticmethod
    def from_boxes(boxes: Sequence[Box]) -> BoxSet:
        if not boxes:
            return BoxSet(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)))
        yaw = np.array([b.yaw_rad for b in boxes])
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.zeros((len(boxes), 3, 3))
        rot[:, 0, 0], rot[:, 0, 1] = c, -s
        rot[:, 1, 0], rot[:, 1, 1] = s, c
        rot[:, 2, 2] = 1.0
        return BoxSet(
            np.array([b.center_m for b in boxes], dtype=float),
            0.5 * np.array([b.size_m for b in boxes], dtype=float),
            rot,
        )

    def __len__(self) -> int:
        return len(self.centers)


def signed_distance(
    points: np.ndarray, boxes: BoxSet, with_gradient: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """Signed distance from every point to every box (negative inside).

    ``points``: (..., 3). Returns ``d`` of shape (..., K) and, if asked, the gradient with
    respect to the point, shape (..., K, 3). Boxes turn about z only, which keeps the frame
    change to a few broadcast products (this is CHOMP's hot path).
    """
    p = np.asarray(points, dtype=float)
    lead = p.shape[:-1]
    flat = p.reshape(-1, 3)
    cos, sin = boxes.rotations[:, 0, 0], boxes.rotations[:, 1, 0]
    rx = flat[:, 0:1] - boxes.centers[:, 0]
    ry = flat[:, 1:2] - boxes.centers[:, 1]
    rz = flat[:, 2:3] - boxes.centers[:, 2]
    lx = cos * rx + sin * ry
    ly = cos * ry - sin * rx
    qx = np.abs(lx) - boxes.half_sizes[:, 0]
    qy = np.abs(ly) - boxes.half_sizes[:, 1]
    qz = np.abs(rz) - boxes.half_sizes[:, 2]
    px, py, pz = np.maximum(qx, 0.0), np.maximum(qy, 0.0), np.maximum(qz, 0.0)
    outside = np.sqrt(px * px + py * py + pz * pz)
    q_max = np.maximum(np.maximum(qx, qy), qz)
    d = outside + np.minimum(q_max, 0.0)
    if not with_gradient:
        return d.reshape(*lead, len(boxes)), None
    sx, sy, sz = np.sign(lx), np.sign(ly), np.sign(rz)
    is_out = outside > 1e-12
    inv = np.where(is_out, 1.0 / np.where(is_out, outside, 1.0), 0.0)
    # outside: direction of the positive part; inside: the face of the largest q
    gx = np.where(is_out, px * inv, (qx == q_max)) * sx
    gy = np.where(is_out, py * inv, (qy == q_max) & (qx != q_max)) * sy
    gz = np.where(is_out, pz * inv, (qz == q_max) & (qx != q_max) & (qy != q_max)) * sz
    grad = np.empty(flat.shape[:1] + (len(boxes), 3))
    grad[..., 0] = cos * gx - sin * gy
    grad[..., 1] = sin * gx + cos * gy
    grad[..., 2] = gz
    return d.reshape(*lead, len(boxes)), grad.reshape(*lead, len(boxes), 3)


def signed_distance_gradient(points: np.ndarray, boxes: BoxSet, box_index: np.ndarray) -> np.ndarray:
    """Gradient of the signed distance of ``points[m]`` to box ``box_index[m]``, (M, 3).

    For sparse use: CHOMP only needs it for the sphere–box pairs within its margin.
    """
    c = boxes.centers[box_index]
    h = boxes.half_sizes[box_index]
    cos, sin = boxes.rotations[box_index, 0, 0], boxes.rotations[box_index, 1, 0]
    r = points - c
    lx = cos * r[:, 0] + sin * r[:, 1]
    ly = cos * r[:, 1] - sin * r[:, 0]
    local = np.stack([lx, ly, r[:, 2]], axis=1)
    q = np.abs(local) - h
    pos = np.maximum(q, 0.0)
    outside = np.sqrt(np.sum(pos * pos, axis=1))
    is_out = outside > 1e-12
    g_out = pos / np.where(is_out, outside, 1.0)[:, None]
    g_in = np.zeros_like(q)
    g_in[np.arange(len(q)), np.argmax(q, axis=1)] = 1.0
    g = np.where(is_out[:, None], g_out, g_in) * np.where(local >= 0.0, 1.0, -1.0)
    out = np.empty_like(g)
    out[:, 0] = cos * g[:, 0] - sin * g[:, 1]
    out[:, 1] = sin * g[:, 0] + cos * g[:, 1]
    out[:, 2] = g[:, 2]
    return out


def boxes_to_sdf(boxes: Sequence[Box], model_name: str = "scene", note: str = "") -> str:
    """A static SDFormat model with one collision + visual box per obstacle."""
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- {note} -->" if note else "<!-- toolbox manipulation scene -->",
        '<sdf version="1.9">',
        f'  <model name="{model_name}">',
        "    <static>true</static>",
        '    <link name="obstacles">',
    ]
    for box in boxes:
        x, y, z = box.center_m
        sx, sy, sz = box.size_m
        pose = f"<pose>{x:.6f} {y:.6f} {z:.6f} 0 0 {box.yaw_rad:.6f}</pose>"
        geometry = f"<geometry><box><size>{sx:.6f} {sy:.6f} {sz:.6f}</size></box></geometry>"
        colour = "0.2 0.7 0.2 1" if box.name == "target" else (
            "0.55 0.4 0.25 1" if box.name == "table" else "0.45 0.5 0.7 1"
        )
        lines.append(f'      <collision name="{box.name}">{pose}{geometry}</collision>')
        lines.append(
            f'      <visual name="{box.name}">{pose}{geometry}'
            f"<material><diffuse>{colour}</diffuse></material></visual>"
        )
    lines += ["    </link>", "  </model>", "</sdf>", ""]
    return "\n".join(lines)
