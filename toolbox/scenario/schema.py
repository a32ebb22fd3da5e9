"""The one strict base model of every scenario section, and walking the models' types.

``extra="forbid"`` turns a misspelt key into an error instead of a silently dropped value;
``strict=True`` keeps ``yes`` from becoming ``1``; ``allow_inf_nan=False`` rejects ``.inf``,
``1e400`` and ``.nan`` in every float field; ``frozen=True`` makes a loaded scenario
immutable, so that its hash (the evaluation store's key) cannot drift after loading;
``use_attribute_docstrings=True`` makes the docstring under a field its ``description`` (unless
it has one), which the README's field reference prints. Domain sections
(``toolbox/manipulation/config.py``, ``toolbox/navigation/config.py``) derive from
:class:`StrictModel` too.

:func:`png_size` reads an image file's header for validators of referenced files.
:func:`union_members`, :func:`iter_models`, :func:`tag_key` and :func:`tag_of` take a field's annotation apart
(unions, ``Annotated``, lists) for the loader's did-you-mean and the field reference.
"""

from __future__ import annotations

import types
import typing
import warnings
from pathlib import Path
from typing import Annotated, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationInfo

from toolbox.safe_files import MAX_REFERENCED_FILE_BYTES, FileProblem, check_regular_file


class StrictModel(BaseModel):
    """Closed, strict and frozen pydantic model."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False,
                              use_attribute_docstrings=True)


def check_files(info: ValidationInfo) -> bool:
    """Whether validators should read referenced files (``load_scenario`` asks for it).

    A model built in code only checks that its files exist; a scenario file's load also
    checks what they contain, so that a bad map fails at its key instead of mid-run.
    """
    return bool((info.context or {}).get("check_files"))


def _existing_file(value: str, info: ValidationInfo) -> str:
    """Resolve ``value`` against the scenario file's folder and require a regular file there of
    at most :data:`~toolbox.safe_files.MAX_REFERENCED_FILE_BYTES` (readers of a kind of file
    may allow less)."""
    base = (info.context or {}).get("base_dir")
    try:
        path = Path(value) if Path(value).is_absolute() or base is None else Path(base) / value
        check_regular_file(path, MAX_REFERENCED_FILE_BYTES)
        return str(path.resolve())
    except FileProblem as problem:
        if problem.missing:
            raise ValueError(f"file not found: {path}") from None
        if problem.kind is not None:
            raise ValueError(f"not a regular file: {path} (it is {problem.kind})") from None
        raise ValueError(str(problem)) from None
    except (OSError, ValueError) as error:  # a name too long, a NUL in it
        raise ValueError(f"cannot read {value!r}: {getattr(error, 'strerror', None) or error}") from None


ExistingFile = Annotated[str, AfterValidator(_existing_file)]
"""A path to a regular file that must exist (of at most 256 MiB); relative paths are relative to
the scenario file."""


def png_size(path: str) -> tuple[int, int]:
    """Width and height of a PNG file from its header, before any pixel is decoded.

    Raises ``ValueError`` with a one-line reason for anything PIL cannot open as a PNG
    (another format, a truncated header, a decompression bomb).
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings(action="ignore", category=Image.DecompressionBombWarning):
            with Image.open(path, formats=["PNG"]) as image:
                return image.size
    except (Image.DecompressionBombError, OSError, SyntaxError, ValueError, EOFError) as error:
        reason = "not a PNG image" if isinstance(error, UnidentifiedImageError) else str(error)
        raise ValueError(f"cannot read the image: {reason}") from None


# --- walking the models' annotations ---------------------------------------------------------
def is_model(obj) -> bool:
    return isinstance(obj, type) and issubclass(obj, StrictModel)


def union_members(annotation) -> list:
    """The members of a (possibly ``Annotated``) union; ``[annotation]`` for anything else."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return union_members(typing.get_args(annotation)[0])
    if origin in (Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in union_members(a)]
    return [annotation]


DISCRIMINATORS = ("kind", "shape")
"""Keys that choose a variant: ``kind`` everywhere, ``shape`` for obstacles written out."""


def tag_key(model) -> str | None:
    """The discriminator key of a tagged model (``kind`` or ``shape``; None if untagged)."""
    fields = getattr(model, "model_fields", {})
    for key in DISCRIMINATORS:
        field = fields.get(key)
        if field is not None and typing.get_origin(field.annotation) is typing.Literal:
            return key
    return None


def tag_of(model) -> str | None:
    """The discriminator literal of a tagged model (None for untagged ones)."""
    key = tag_key(model)
    if key is None:
        return None
    args = typing.get_args(model.model_fields[key].annotation)
    return str(args[0]) if args else None


def iter_models(annotation):
    """Every model an annotation can hold, inside unions and lists too."""
    for member in union_members(annotation):
        if is_model(member):
            yield member
        for arg in typing.get_args(member):
            yield from iter_models(arg)
