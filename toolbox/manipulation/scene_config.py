"""Scenario section ``domain.scenes``: scenes from files instead of the procedural families.

Plain pydantic data (no Drake). ``None`` (the default) keeps the procedural scenes of
``table``/``target``/``obstacles``. :class:`MoveItProblems` reads MoveIt planning-scene and
motion-plan request YAML files (the MotionBenchMaker benchmark's format): one environment per
problem, start and goal from its request, obstacles (boxes, cylinders, spheres) from its scene.
:class:`SceneFiles` reads environments from SDFormat (``.sdf``) and Drake model-directive
(``.dmd.yaml``) files, with start and goal configurations given in the scenario.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, ValidationInfo, model_validator

from toolbox.manipulation.robot_config import FolderReference, PlainFolderReference
from toolbox.schema import ExistingFile, StrictModel, check_files
from toolbox.manipulation.bounds import MAX_NAMES, AsTuple, Joints, Names

MBM_FAMILIES = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage",
                "table_pick", "table_under_pick")


SCENE_SUFFIXES = (".sdf", ".dmd.yaml")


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
    problems: PlainFolderReference = Field(default="dataset://motionbenchmaker/panda/problems", description="Folder with one sub-folder of problem files per family: a path or dataset:// URL.")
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


def _file_entry(value: object) -> object:
    """A bare path is an entry with the list's start and goal."""
    return {"file": value} if isinstance(value, str) else value


class SceneFile(StrictModel):
    """One environment: a scene file and, optionally, its own start and goal."""

    file: ExistingFile = Field(description="An SDFormat (.sdf) or Drake model-directive (.dmd.yaml) file, relative to the scenario file; every proximity geometry in it is an obstacle.")
    start_rad: Joints | None = Field(default=None, description="Start positions of the planned joints (rad or m); None = scenes.start_rad.")
    goal_rad: Joints | None = Field(default=None, description="Goal positions of the planned joints (rad or m); None = scenes.goal_rad.")


Entries = Annotated[tuple[Annotated[SceneFile, BeforeValidator(_file_entry)], ...], AsTuple,
                    Field(max_length=MAX_NAMES)]


class SceneFiles(StrictModel):
    """Environments from scene files: SDFormat or model directives parsed by Drake (no robot
    in them), every box, cylinder, sphere and mesh (its convex hull) collision geometry an
    obstacle at its pose in the default context. An entry of ``train`` / ``test`` is a path or a mapping ``{file: ...,
    start_rad: [...], goal_rad: [...]}``; environment ``i`` of a split is its entry ``i``."""

    kind: Literal["scene_files"] = "scene_files"
    train: Entries = Field(description="Training environments: scene files (paths relative to the scenario file) or {file, start_rad, goal_rad} mappings; at most 10000 (every file is parsed before the run).")
    test: Entries = Field(description="Test environments, like train.")
    start_rad: Joints | None = Field(default=None, description="Start of every entry that gives none (planned joints, rad or m).")
    goal_rad: Joints | None = Field(default=None, description="Goal of every entry that gives none (planned joints, rad or m).")
    packages: dict[str, FolderReference] = Field(default_factory=dict, max_length=1000, description="Packages the files' package:// URLs name (e.g. a model directive's add_model file): NAME -> a folder (or its package.xml).")

    @model_validator(mode="after")
    def _complete_entries(self) -> SceneFiles:
        for split in ("train", "test"):
            if not getattr(self, split):
                raise ValueError(f"{split}: needs at least one scene file")
            for i, entry in enumerate(getattr(self, split)):
                if not entry.file.endswith(SCENE_SUFFIXES):
                    raise ValueError(f"{split}.{i}: {entry.file}: expected an SDFormat (.sdf) or "
                                     "model-directive (.dmd.yaml) file")
                for key in ("start_rad", "goal_rad"):
                    if getattr(entry, key) is None and getattr(self, key) is None:
                        raise ValueError(f"{split}.{i}: no {key}: give scenes.{key} for every "
                                         f"entry, or {key} in this entry")
        return self

    @model_validator(mode="after")
    def _scene_files_readable(self, info: ValidationInfo) -> SceneFiles:
        """As a scenario file loads: every scene file and every file it names is a regular
        file of bounded size (:mod:`toolbox.manipulation.model_files`)."""
        if not check_files(info):
            return self
        from toolbox.manipulation.model_files import check_model_files, package_folders
        from toolbox.safe_files import FileProblem

        try:
            folders = package_folders(self.packages)
        except FileProblem as problem:
            raise ValueError(f"packages: {problem}") from None
        for split in ("train", "test"):
            for i, entry in enumerate(getattr(self, split)):
                try:
                    check_model_files(entry.file, folders, "scene file")
                except FileProblem as problem:
                    raise ValueError(f"{split}.{i}.file: {problem}") from None
        return self


SceneSource = Annotated[MoveItProblems | SceneFiles, Field(discriminator="kind")]

__all__ = ["MBM_FAMILIES", "MoveItProblems", "SCENE_SUFFIXES", "SceneFile", "SceneFiles",
           "SceneSource"]
