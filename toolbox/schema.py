"""The one strict base model of every scenario section.

``extra="forbid"`` turns a misspelt key into an error instead of a silently dropped value;
``strict=True`` keeps ``yes`` from becoming ``1``; ``frozen=True`` makes a loaded scenario
immutable, so that its hash (the evaluation store's key) cannot drift after loading;
``use_attribute_docstrings=True`` makes the docstring under a field its ``description`` (unless
it has one), which the README's field reference prints. Domain sections
(``toolbox/manipulation/config.py``, ``toolbox/navigation/config.py``) derive from
:class:`StrictModel` too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationInfo


class StrictModel(BaseModel):
    """Closed, strict and frozen pydantic model."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True,
                              use_attribute_docstrings=True)


def _existing_file(value: str, info: ValidationInfo) -> str:
    """Resolve ``value`` against the scenario file's folder and require that it exists."""
    base = (info.context or {}).get("base_dir")
    path = Path(value) if Path(value).is_absolute() or base is None else Path(base) / value
    if not path.is_file():
        raise ValueError(f"file not found: {path}")
    return str(path.resolve())


ExistingFile = Annotated[str, AfterValidator(_existing_file)]
"""A path to a file that must exist; relative paths are relative to the scenario file."""
