"""The one part of an SRDF file the toolbox reads: ``<disable_collisions link1= link2=/>``."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

from toolbox.domain import ConfigError
from toolbox.safe_files import FileProblem, read_bytes

MAX_SRDF_BYTES = 4 * 1024 * 1024


def disabled_pairs(path: Path) -> list[tuple[str, str]]:
    """The link pairs whose collisions the SRDF disables, in file order."""
    path = Path(path)
    try:
        data = read_bytes(path, MAX_SRDF_BYTES, "SRDF file")
    except FileProblem as problem:
        raise ConfigError(("robot", "srdf"), str(problem)) from None
    try:
        root = ElementTree.fromstring(data)  # the stdlib parser expands no external entities
    except ElementTree.ParseError as error:
        line, column = error.position
        raise ConfigError(("robot", "srdf"), f"{path}:{line}:{column + 1}: {error}") from None
    pairs = []
    for element in root.iter("disable_collisions"):
        a, b = element.get("link1"), element.get("link2")
        if not a or not b:
            raise ConfigError(("robot", "srdf"), f"{path}: a disable_collisions element "
                              "lacks link1 or link2")
        pairs.append((a, b))
    return pairs
