"""Obstacle structure families of the procedural scenes, laid out from a scene's random stream.

Structures are laid out in the target's frame (:class:`Frame`): ``u`` points from the robot
base to the target (in the table plane), ``v`` is ``u`` turned +90° (the robot's left when it
faces the target). :func:`structure` draws one family's boxes and its details; the order of
the draws is part of every scene's identity (scene ``i`` is the same on every machine), so a
change here changes every procedural scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolbox.manipulation.scene.config import (
    CabinetFamily,
    ClutterFamily,
    DoorWallFamily,
    RadialWallFamily,
    WallEndFamily,
)
from toolbox.manipulation.scene.shapes import Box
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only
    from toolbox.manipulation.config import ManipulationConfig


class SceneRejected(Exception):
    """Internal: this draw breaks a rejection rule; draw again."""


@dataclass(frozen=True)
class Frame:
    """The target's planar frame: origin at the target, u away from the base, v to its left."""

    origin: np.ndarray  # (2,)
    u: np.ndarray
    v: np.ndarray
    yaw: float

    def box(self, name: str, along_u: float, along_v: float, size_u: float, size_v: float,
            z_low: float, z_high: float) -> Box:
        xy = self.origin + along_u * self.u + along_v * self.v
        return Box(
            name,
            (float(xy[0]), float(xy[1]), 0.5 * (z_low + z_high)),
            (float(size_u), float(size_v), float(z_high - z_low)),
            float(self.yaw),
        )


def uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _wall_pieces(frame: Frame, name: str, distance: float, thickness: float, z0: float,
                 height: float, lateral_lo: float, lateral_hi: float) -> list[Box]:
    width = lateral_hi - lateral_lo
    if width <= 1e-3:
        return []
    return [frame.box(name, -distance, 0.5 * (lateral_lo + lateral_hi), thickness, width, z0,
                      z0 + height)]


def _door_wall(rng, fam: DoorWallFamily, frame: Frame, z0: float) -> tuple[list[Box], dict]:
    distance = uniform(rng, fam.distance_m)
    height = uniform(rng, fam.height_m)
    width = uniform(rng, fam.width_m)
    door_w = uniform(rng, fam.door_width_m)
    door_h = uniform(rng, fam.door_height_m)
    offset = uniform(rng, fam.door_offset_m)
    lo, hi = offset - 0.5 * door_w, offset + 0.5 * door_w
    boxes = _wall_pieces(frame, "wall_right", distance, fam.thickness_m, z0, height, -width / 2, lo)
    boxes += _wall_pieces(frame, "wall_left", distance, fam.thickness_m, z0, height, hi, width / 2)
    if door_h < height - 1e-3:
        boxes.append(frame.box("lintel", -distance, offset, fam.thickness_m, door_w,
                               z0 + door_h, z0 + height))
    return boxes, {"distance_m": distance, "height_m": height, "door_offset_m": offset,
                   "door_width_m": door_w, "door_height_m": door_h}


def _wall_end(rng, fam: WallEndFamily, frame: Frame, z0: float) -> tuple[list[Box], dict]:
    distance = uniform(rng, fam.distance_m)
    height = uniform(rng, fam.height_m)
    width = uniform(rng, fam.width_m)
    end = uniform(rng, fam.end_offset_m)
    side = 1.0 if rng.random() < 0.5 else -1.0  # +1: the way around is on the left (+v)
    # the wall covers the other side; its end stays ``end`` clear of the base→target line,
    # where the arm's goal posture crosses the wall's plane
    lo, hi = (-end - width, -end) if side > 0 else (end, end + width)
    boxes = _wall_pieces(frame, "wall", distance, fam.thickness_m, z0, height, lo, hi)
    return boxes, {"distance_m": distance, "height_m": height, "open_side": side,
                   "end_offset_m": end}


def _radial_wall(rng, fam: RadialWallFamily, target_azimuth: float, start_azimuth: float,
                 z0: float) -> tuple[list[Box], dict]:
    gap = math.atan2(math.sin(target_azimuth - start_azimuth),
                     math.cos(target_azimuth - start_azimuth))
    if abs(gap) < fam.min_separation_rad:
        raise SceneRejected("start and target too close in azimuth for a radial wall")
    phi = start_azimuth + uniform(rng, fam.azimuth_fraction) * gap
    frame = Frame(np.zeros(2), np.array([math.cos(phi), math.sin(phi)]),
                   np.array([-math.sin(phi), math.cos(phi)]), phi)
    height = uniform(rng, fam.height_m)
    r_in, r_out = uniform(rng, fam.inner_radius_m), uniform(rng, fam.outer_radius_m)
    t = fam.thickness_m
    details = {"azimuth_rad": phi, "height_m": height, "inner_radius_m": r_in,
               "door_radius_m": 0.0}
    segments = [(r_in, r_out)]
    boxes: list[Box] = []
    if rng.random() < fam.door_probability:
        band = fam.door_radius_bands_m[int(rng.integers(len(fam.door_radius_bands_m)))]
        r_door = uniform(rng, band)
        w = uniform(rng, fam.door_width_m)
        h = uniform(rng, fam.door_height_m)
        lo, hi = max(r_door - w / 2, r_in), min(r_door + w / 2, r_out)
        segments = [(r_in, lo), (hi, r_out)]
        if h < height - 1e-3:
            boxes.append(frame.box("lintel", 0.5 * (lo + hi), 0.0, hi - lo, t, z0 + h, z0 + height))
        details.update(door_radius_m=r_door, door_width_m=w, door_height_m=h)
    for i, (a, b) in enumerate(segments):
        if b - a > 1e-3:
            boxes.append(frame.box(f"wall_{i}", 0.5 * (a + b), 0.0, b - a, t, z0, z0 + height))
    return boxes, details


def _cabinet(rng, fam: CabinetFamily, frame: Frame, z0: float) -> tuple[list[Box], dict]:
    w = uniform(rng, fam.inner_width_m)
    d = uniform(rng, fam.inner_depth_m)
    h = uniform(rng, fam.inner_height_m)
    t = fam.thickness_m
    opening = fam.openings[int(rng.integers(len(fam.openings)))]
    boxes = [frame.box("roof", 0.0, 0.0, d + 2 * t, w + 2 * t, z0 + h, z0 + h + t)]
    boxes.append(frame.box("back", d / 2 + t / 2, 0.0, t, w + 2 * t, z0, z0 + h))
    if opening != "front":
        boxes.append(frame.box("front", -d / 2 - t / 2, 0.0, t, w + 2 * t, z0, z0 + h))
    if opening != "left":
        boxes.append(frame.box("side_left", 0.0, w / 2 + t / 2, d, t, z0, z0 + h))
    if opening != "right":
        boxes.append(frame.box("side_right", 0.0, -w / 2 - t / 2, d, t, z0, z0 + h))
    code = {"front": 0.0, "left": 1.0, "right": -1.0}[opening]
    return boxes, {"inner_width_m": w, "inner_depth_m": d, "inner_height_m": h, "opening": code}


def _clutter_boxes(rng, n: int, size_m, height_m, radius_m, frame: Frame, z0: float,
                   target: Box, prefix: str) -> list[Box]:
    boxes: list[Box] = []
    keep_out = 0.5 * max(target.size_m[0], target.size_m[1]) + 0.04
    for i in range(n):
        for _ in range(20):
            r = uniform(rng, radius_m)
            angle = float(rng.uniform(-math.pi, math.pi))
            sx, sy = uniform(rng, size_m), uniform(rng, size_m)
            along_u, along_v = r * math.cos(angle), r * math.sin(angle)
            # keep the box's footprint off the target
            if abs(along_u) - sx / 2 > keep_out or abs(along_v) - sy / 2 > keep_out:
                break
        else:
            continue
        h = uniform(rng, height_m)
        boxes.append(frame.box(f"{prefix}{i}", along_u, along_v, sx, sy, z0, z0 + h))
    return boxes


def structure(rng, config: ManipulationConfig, family, frame: Frame, target: Box,
               z0: float, start_azimuth: float) -> tuple[list[Box], dict]:
    if isinstance(family, RadialWallFamily):
        boxes, details = _radial_wall(rng, family, frame.yaw, start_azimuth, z0)
    elif isinstance(family, DoorWallFamily):
        boxes, details = _door_wall(rng, family, frame, z0)
    elif isinstance(family, WallEndFamily):
        boxes, details = _wall_end(rng, family, frame, z0)
    elif isinstance(family, CabinetFamily):
        boxes, details = _cabinet(rng, family, frame, z0)
    elif isinstance(family, ClutterFamily):
        n = int(rng.integers(family.n_boxes[0], family.n_boxes[1] + 1))
        boxes = _clutter_boxes(rng, n, family.size_m, family.height_m, family.radius_m, frame,
                               z0, target, "clutter_")
        return boxes, {"n_boxes": float(len(boxes))}
    else:  # pragma: no cover - the union is closed
        raise ValueError(f"unknown obstacle family {family!r}")
    n = int(rng.integers(family.n_clutter[0], family.n_clutter[1] + 1))
    extra = config.obstacles.clutter
    boxes += _clutter_boxes(rng, n, extra.size_m, extra.height_m, extra.radius_m, frame, z0,
                            target, "clutter_")
    return boxes, details


__all__ = ["Frame", "SceneRejected", "structure", "uniform"]
