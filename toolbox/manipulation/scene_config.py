"""Scenario section ``domain.scenes``: scenes from files instead of the procedural families.

Plain pydantic data (no Drake). ``None`` (the default) keeps the procedural scenes of
``table``/``target``/``obstacles``. :class:`MoveItProblems` reads MoveIt planning-scene and
motion-plan request YAML files (the MotionBenchMaker benchmark's format): one environment per
problem, start and goal from its request, obstacles (boxes, cylinders, spheres) from its scene.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, model_validator

from toolbox.manipulation.robot_config import FolderReference
from toolbox.schema import StrictModel

MBM_FAMILIES = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage",
                "table_pick", "table_under_pick")


def _list_to_tuple(value: object) -> object:
    return tuple(value) if isinstance(value, list) else value


Names = Annotated[tuple[str, ...], BeforeValidator(_list_to_tuple)]


class MoveItProblems(StrictModel):
    """Problem files in MoveIt's format, one folder per family (``sceneNNNN.yaml`` and
    ``requestNNNN.yaml`` pairs), split into train and test per family.

    A family in both ``train_families`` and ``test_families`` gives the first
    ``train_fraction`` of its problems (in an order shuffled once from ``split_seed`` and the
    family's name) to training and the rest to testing; a family in one list only gives all
    its problems to that split (``test_families: [cage]`` with the other six in
    ``train_families`` tests generalization to an unseen family). Environments of a split
    take the families in turn, so any count up to the split's size is a balanced sample.
    """

    kind: Literal["moveit_problems"] = "moveit_problems"
    problems: FolderReference = Field(default="dataset://motionbenchmaker/panda/problems", description="Folder with one sub-folder of problem files per family: a path or dataset:// URL.")
    train_families: Names = Field(default=MBM_FAMILIES, description="Families whose problems train.")
    test_families: Names = Field(default=MBM_FAMILIES, description="Families whose problems test.")
    train_fraction: float = Field(default=0.5, gt=0.0, lt=1.0, description="Share of a family's problems that train when the family is in both lists.")
    split_seed: int = Field(default=0, ge=0, description="Seed of the per-family shuffle before the split.")
    world_frames: Names = Field(default=("world", "/world", ""), description="Frame ids that mean the world frame in the scene files (the robot's base link is accepted too).")

    @model_validator(mode="after")
    def _some_families(self) -> MoveItProblems:
        if not self.train_families or not self.test_families:
            raise ValueError("train_families and test_families each need at least one family")
        return self


SceneSource = Annotated[MoveItProblems, Field(discriminator="kind")]

__all__ = ["MBM_FAMILIES", "MoveItProblems", "SceneSource"]
