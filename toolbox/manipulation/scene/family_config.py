"""The procedural scenes' obstacle structure families (``domain.obstacles.families``) and the
size of the extra clutter they add (``domain.obstacles.clutter``), as scenario data.

Lengths are in metres, each range a ``(low, high)`` pair drawn uniformly (:class:`RangeModel`
checks that it is ordered); a box's dimensions are positive and everything stays within
:data:`~toolbox.manipulation.bounds.MAX_SCENE_M`. The layouts are drawn in
:mod:`toolbox.manipulation.scene.families`.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from toolbox.manipulation.bounds import (AsTuple, CoordinateRange, CountRange, LengthRange, Size,
                                         SizeRange)
from toolbox.scenario.schema import StrictModel

Fraction = Annotated[float, Field(ge=-1000.0, le=1000.0)]
"""A share of an angle between two azimuths (0 to 1 between them; the cap refuses absurd ones)."""
FractionRange = Annotated[tuple[Fraction, Fraction], AsTuple]
Opening = Literal["front", "left", "right"]


def _is_range(value: object) -> bool:
    return isinstance(value, tuple) and len(value) == 2 and all(
        isinstance(v, (int, float)) for v in value)


class RangeModel(StrictModel):
    """Base of sections holding ``(low, high)`` pairs (or tuples of them): checks every such
    pair is ordered, and names the key of one that is not."""

    @model_validator(mode="after")
    def _ranges_ordered(self) -> RangeModel:
        for name, value in self:
            pairs = [((), value)] if _is_range(value) else (
                [((i,), v) for i, v in enumerate(value) if _is_range(v)]
                if isinstance(value, tuple) else [])
            for where, (low, high) in pairs:
                if low > high:
                    key = ".".join([name, *map(str, where)])
                    raise ValueError(f"{key}: must be (low, high) with low <= high; found "
                                     f"[{low:g}, {high:g}]")
        return self


class DoorWallFamily(RangeModel):
    """A tall wall between the robot and the target with a door at a random lateral offset.

    The wall is perpendicular to the base→target direction, ``distance_m`` in front of the
    target (towards the robot). When the door is lower than the wall a lintel closes the wall
    above it, so the way to the target is through the door (or around a wall end, if reachable).
    """

    kind: Literal["door_wall"] = "door_wall"
    weight: float = Field(default=1.0, ge=0.0, le=1e6, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn); at most 1e6 (weights are relative).")
    distance_m: CoordinateRange = Field(default=(0.12, 0.20), description="Range of the wall's distance in front of the target, towards the robot (negative: behind it), in metres.")
    height_m: SizeRange = Field(default=(1.3, 1.5), description="Range of the wall's height above the table top, in metres; positive (it is a box's size).")
    width_m: LengthRange = Field(default=(1.0, 1.3), description="Range of the wall's total width, centred on the base-target line, in metres; a piece narrower than 1 mm is left out.")
    thickness_m: Size = Field(default=0.05, description="Thickness of the wall and lintel boxes, in metres.")
    door_width_m: SizeRange = Field(default=(0.30, 0.40), description="Range of the door's width, in metres; positive (the lintel above a lower door is that wide).")
    door_height_m: LengthRange = Field(default=(0.8, 1.5), description="Range of the door's height above the table top, in metres; a lintel closes the wall above a lower door.")
    door_offset_m: CoordinateRange = Field(default=(-0.3, 0.3), description="Range of the door centre's lateral offset from the base-target line, in metres.")
    n_clutter: CountRange = Field(default=(0, 2), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target; each in [0, 100] (MAX_BOXES: every box costs CHOMP one distance per sphere and iteration).")


class WallEndFamily(RangeModel):
    """A tall wall between the robot and the target on one (random) side of the base→target
    line; its end stays ``end_offset_m`` clear of that line, where the goal posture crosses."""

    kind: Literal["wall_end"] = "wall_end"
    weight: float = Field(default=1.0, ge=0.0, le=1e6, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn); at most 1e6 (weights are relative).")
    distance_m: CoordinateRange = Field(default=(0.12, 0.20), description="Range of the wall's distance in front of the target, towards the robot (negative: behind it), in metres.")
    height_m: SizeRange = Field(default=(1.3, 1.5), description="Range of the wall's height above the table top, in metres; positive (it is a box's size).")
    width_m: LengthRange = Field(default=(0.7, 1.0), description="Range of the wall's width, from its end outwards on its side of the base-target line, in metres; a wall narrower than 1 mm is left out.")
    thickness_m: Size = Field(default=0.05, description="Thickness of the wall box, in metres.")
    end_offset_m: CoordinateRange = Field(default=(0.10, 0.20), description="Range of the gap between the wall's end and the base-target line, in metres.")
    n_clutter: CountRange = Field(default=(0, 2), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target; each in [0, 100] (MAX_BOXES: every box costs CHOMP one distance per sphere and iteration).")


class RadialWallFamily(RangeModel):
    """A tall wall running away from the robot base between the start hand and the target.

    The arm has to swing joint 1 across it: over the top is closed (``height_m``), the far end
    lies beyond reach, so the ways across are a door (drawn with ``door_probability``) near
    the base or far out, and the gap near the base (``inner_radius_m``). Needs a start yaw that
    differs from the target's azimuth (``start_yaw_range_rad``); scenes whose start hand and
    target are closer than ``min_separation_rad`` in azimuth are redrawn.
    """

    kind: Literal["radial_wall"] = "radial_wall"
    weight: float = Field(default=1.0, ge=0.0, le=1e6, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn); at most 1e6 (weights are relative).")
    height_m: SizeRange = Field(default=(1.3, 1.5), description="Range of the wall's height above the table top, in metres; positive (it is a box's size).")
    outer_radius_m: LengthRange = Field(default=(1.0, 1.15), description="Range of the distance of the wall's far end from the robot base, in metres.")
    thickness_m: Size = Field(default=0.05, description="Thickness of the wall and lintel boxes, in metres.")
    inner_radius_m: LengthRange = Field(default=(0.15, 0.30), description="Range of the distance of the wall's near end from the robot base (the gap near the base), in metres.")
    door_probability: float = Field(default=1.0, ge=0.0, le=1.0, description="Probability that the wall gets a door (0 = never, 1 = always).")
    door_radius_bands_m: Annotated[tuple[LengthRange, ...], AsTuple, Field(min_length=1, max_length=100)] = ((0.45, 0.75),)
    """The door's radius is drawn from one of these bands (1 to 100), chosen uniformly; the
    door must cross the wall: every band's low end plus half the narrowest door beyond the
    largest ``inner_radius_m``, its high end minus that half before the smallest
    ``outer_radius_m`` (else the wall piece beside the door would have no length)."""
    door_width_m: SizeRange = Field(default=(0.28, 0.40), description="Range of the door's width along the wall, in metres; positive.")
    door_height_m: LengthRange = Field(default=(0.6, 1.5), description="Range of the door's height above the table top, in metres; a lintel closes the wall above a lower door.")
    azimuth_fraction: FractionRange = (0.45, 0.55)
    """Where the wall stands between the start hand's azimuth (0) and the target's (1)."""
    min_separation_rad: float = Field(default=0.45, ge=0.0, le=3.141592653589793, description="Smallest azimuth gap between start hand and target, in radians; scenes with a smaller gap are redrawn. At most pi (no two azimuths are further apart).")
    n_clutter: CountRange = Field(default=(0, 2), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target; each in [0, 100] (MAX_BOXES: every box costs CHOMP one distance per sphere and iteration).")

    @model_validator(mode="after")
    def _door_crosses_the_wall(self) -> RadialWallFamily:
        if self.door_probability == 0.0:
            return self
        inner, outer, half = self.inner_radius_m[1], self.outer_radius_m[0], self.door_width_m[0] / 2
        if inner >= outer:
            return self._problem("inner_radius_m", f"its high end ({inner:g}) must be below "
                                 f"outer_radius_m's low end ({outer:g}) when the wall has a door")
        for i, (low, high) in enumerate(self.door_radius_bands_m):
            if low + half <= inner or high - half >= outer:
                return self._problem(f"door_radius_bands_m.{i}", f"the door must cross the wall: "
                                     f"[{low:g}, {high:g}] with half the narrowest door ({half:g}) "
                                     f"must lie inside ({inner:g}, {outer:g}), the largest inner "
                                     "and the smallest outer radius")
        return self

    @staticmethod
    def _problem(key: str, message: str):
        raise ValueError(f"{key}: {message}")


class CabinetFamily(RangeModel):
    """A cabinet around the target: a roof that closes the space above it, walls on three
    sides and an opening on a side drawn from ``openings``."""

    kind: Literal["cabinet"] = "cabinet"
    weight: float = Field(default=1.0, ge=0.0, le=1e6, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn); at most 1e6 (weights are relative).")
    inner_width_m: SizeRange = Field(default=(0.40, 0.55), description="Range of the cabinet's inner width, across the base-target line, in metres; positive.")
    inner_depth_m: SizeRange = Field(default=(0.40, 0.55), description="Range of the cabinet's inner depth, along the base-target line, in metres; positive.")
    inner_height_m: SizeRange = Field(default=(0.60, 0.75), description="Range of the inner height from the table top to the underside of the roof, in metres; positive.")
    thickness_m: Size = Field(default=0.04, description="Thickness of the roof and wall boxes, in metres.")
    openings: Annotated[tuple[Opening, ...], AsTuple, Field(min_length=1, max_length=100)] = ("front",)
    """Side or sides the opening may face (drawn uniformly). With a front wall the goal posture
    has to enter from the side, which the pre-grasp IK rarely finds: such draws are mostly
    rejected and cost sampling time."""
    n_clutter: CountRange = Field(default=(0, 1), description="Range (low, high, inclusive) of how many extra obstacles.clutter boxes are added near the target; each in [0, 100].")


class ClutterFamily(RangeModel):
    """Random boxes on the table near the target (the easy scenes)."""

    kind: Literal["clutter"] = "clutter"
    weight: float = Field(default=1.0, ge=0.0, le=1e6, description="Relative weight of this family in the mix of obstacles.families (0 = never drawn); at most 1e6 (weights are relative).")
    n_boxes: CountRange = Field(default=(3, 8), description="Range (low, high, inclusive) of boxes placed; a box not kept off the target in 20 tries is skipped. Each in [0, 100] (MAX_BOXES: every box costs CHOMP one distance per sphere and iteration).")
    size_m: SizeRange = Field(default=(0.05, 0.30), description="Range of each box's side lengths (x and y drawn separately), in metres; positive.")
    height_m: SizeRange = Field(default=(0.05, 0.45), description="Range of each box's height above the table top, in metres; positive.")
    radius_m: LengthRange = Field(default=(0.12, 0.40), description="Range of the distance of each box centre from the target centre, in metres.")


Family = Annotated[
    DoorWallFamily | WallEndFamily | RadialWallFamily | CabinetFamily | ClutterFamily,
    Field(discriminator="kind"),
]


class ClutterBoxes(RangeModel):
    """Size of the extra clutter boxes that a structure family may add near the target."""

    size_m: SizeRange = Field(default=(0.05, 0.15), description="Range of each box's side lengths (x and y drawn separately), in metres; positive.")
    height_m: SizeRange = Field(default=(0.05, 0.25), description="Range of each box's height above the table top, in metres; positive.")
    radius_m: LengthRange = Field(default=(0.12, 0.30), description="Range of the distance of each box centre from the target centre, in metres.")




__all__ = ["CabinetFamily", "ClutterBoxes", "ClutterFamily", "DoorWallFamily", "Family",
           "RadialWallFamily", "RangeModel", "WallEndFamily"]
