"""The manipulation configuration as its evaluations depend on it (the evaluation key).

The key is the configuration's dump with five rules that keep it about content, not place,
history or means: files by their content (a seed library by its sha256, a fixed mesh by its
bytes, a scene file by the obstacles Drake reads from it, a problem folder of one's own by its
files' bytes), fields added after evaluations were first stored left out at their neutral
value (:data:`NEUTRAL_VALUES`), such a field left out too while the switch it belongs to is
off (:data:`INERT_WHILE`), whatever its value, and fields that choose only how the same
numbers are computed left out at every value (:data:`MEANS_ONLY`). Plain data and file reads;
Drake only parses scene files.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

#: Fields added after evaluations were first stored, each with the value at which every
#: evaluation is what it was before the field existed: at that value the field is left out of
#: the evaluation key, so stored evaluations and saved models stay valid; any other value is
#: in the key as usual. A new field with such a neutral default belongs here.
NEUTRAL_VALUES: dict[tuple[str, ...], Any] = {
    ("obstacles", "fixed"): [],
    ("table", "add_box"): True,
    ("features", "seed_clearance"): False,
    ("optimizer", "edge_samples"): 0,
    ("seeds", "goal_approach_m"): 0.0,
    ("seeds", "goal_approach_axis"): [0.0, 0.0, 1.0],
    ("optimizer", "self_collision_weight"): 0.0,
    ("optimizer", "self_collision_epsilon_m"): 0.02,
    ("optimizer", "early_stop_ends"): False,
    ("optimizer", "stall_iterations"): 0,
    ("optimizer", "stall_improvement"): 0.01,
}

#: Fields that choose how an evaluation's numbers are computed, not which: left out of the key
#: whatever their value, so stored evaluations and saved models serve every value. CHOMP's
#: ``kernel``: the compiled loops measure the numpy path's pairs in its order and agree with it
#: to rounding (tests/manipulation/optimize/test_kernels.py); ``benchmarks/seed_evaluation.py
#: --kernel both`` counts the outcomes that differ.
MEANS_ONLY: tuple[tuple[str, ...], ...] = (("optimizer", "kernel"),)

#: Fields of :data:`NEUTRAL_VALUES` that change nothing while another field (their switch)
#: has the value given here: CHOMP's stall threshold while the stall test is off, the ends'
#: rule while early stopping is off, the self-collision term's ε while the term is off, the
#: goal approach's axis while there is no approach. A value set there then changes no
#: evaluation, so it does not change the key either.
INERT_WHILE: dict[tuple[str, ...], tuple[tuple[str, ...], Any]] = {
    ("optimizer", "stall_improvement"): (("optimizer", "stall_iterations"), 0),
    ("optimizer", "early_stop_ends"): (("optimizer", "early_stop"), False),
    ("optimizer", "self_collision_epsilon_m"): (("optimizer", "self_collision_weight"), 0.0),
    ("seeds", "goal_approach_axis"): (("seeds", "goal_approach_m"), 0.0),
}
assert set(INERT_WHILE) <= set(NEUTRAL_VALUES)


def _section(config: dict, parents: list[str]) -> dict:
    for name in parents:
        config = config[name]
    return config


def _digest(chunks) -> str:
    digest = hashlib.sha256()
    for chunk in chunks:
        digest.update(chunk)
    return f"sha256:{digest.hexdigest()}"


def _scene_files_by_content(scenes: dict) -> None:
    """In the key, files of a scene source by their content, not their place: a scene file
    by the obstacles Drake reads from it (so an edited part it includes counts), a problem
    folder of one's own by its files' bytes (a dataset:// folder is pinned by its checksum).
    A file that does not parse keeps its path (the run stops on it anyway)."""
    if scenes["kind"] == "scene_files":
        from toolbox.manipulation.scene.geometry import scene_file_obstacles

        packages = tuple(sorted(scenes.pop("packages").items()))
        for split in ("train", "test"):
            for entry in scenes[split]:
                try:
                    obstacles = scene_file_obstacles(entry["file"], packages)
                except ValueError:
                    continue
                shapes = [{k: v for k, v in o.as_dict().items() if k != "file"}  # a mesh by
                          for o in obstacles]                                    # its hull
                entry["file"] = _digest([json.dumps(shapes, sort_keys=True).encode()])
    elif scenes["kind"] == "moveit_problems" and not scenes["problems"].startswith("dataset://"):
        from toolbox.datasets import family_files
        from toolbox.safe_files import read_bytes
        from toolbox.scenario.reading import MAX_FILE_BYTES

        folder = Path(scenes["problems"])
        chunks = []
        for family in sorted({*scenes["train_families"], *scenes["test_families"]}):
            try:
                listed = family_files(folder / family)
                for files in listed:
                    for path in (files.scene_file, files.request_file):
                        chunks += [f"{family}/{path.name}".encode(),
                                   read_bytes(path, MAX_FILE_BYTES, "problem file")]
            except ValueError:  # the problem's reader says what is wrong when it is read
                return
        scenes["problems"] = _digest(chunks)


def config_for_key(manipulation) -> dict:
    """The configuration as evaluations depend on it: a library file by its content (the
    sha256 beside it), not by where it lies, so a moved checkout reuses its evaluations;
    the fields of :data:`NEUTRAL_VALUES` left out at their neutral value, those of
    :data:`MEANS_ONLY` at every value."""
    config = manipulation.model_dump(mode="json")
    if config["seeds"]["library_file"] is not None:
        config["seeds"]["library_file"] = "sha256"
    if config["scenes"] is not None:
        _scene_files_by_content(config["scenes"])
    for entry in config["obstacles"]["fixed"]:  # a mesh by its bytes, not its place
        if entry.get("shape") == "mesh":
            from toolbox.manipulation.robot.model_files import MAX_MESH_BYTES
            from toolbox.safe_files import read_bytes

            entry["file"] = _digest([read_bytes(entry["file"], MAX_MESH_BYTES, "mesh file")])
    for *parents, leaf in MEANS_ONLY:
        _section(config, parents).pop(leaf, None)  # absent for another optimizer kind
    for path, (switch, off) in INERT_WHILE.items():
        *parents, leaf = path
        section = _section(config, parents)
        if leaf in section and _section(config, switch[:-1]).get(switch[-1]) == off:
            section[leaf] = NEUTRAL_VALUES[path]  # so that the rule below leaves it out
    for path, neutral in NEUTRAL_VALUES.items():
        *parents, leaf = path
        section = _section(config, parents)
        if leaf not in section and "kind" in section:
            continue  # a field of another kind (the optimizer's chomp vs kinematic_trajopt)
        if section[leaf] == neutral:
            del section[leaf]
            if not section and parents:  # a section added whole, at its neutral values
                del _section(config, parents[:-1])[parents[-1]]
    return config


__all__ = ["INERT_WHILE", "MEANS_ONLY", "NEUTRAL_VALUES", "config_for_key"]
