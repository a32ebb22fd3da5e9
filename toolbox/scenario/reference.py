"""The scenario field reference: Markdown tables of every model a scenario file can hold.

Generated from the models themselves, starting at :class:`~toolbox.scenario.Scenario` and
following every field's type breadth-first, so the manual cannot drift from the code
(``tests/test_readme.py`` checks it). One table per model: each field's key, type, default,
constraints and meaning (its ``description``, or the docstring under it).

A default is printed as its value, calling a ``default_factory`` if there is one. A model
default is named by its class (whose own table lists its defaults) with the values that
differ from those; a list of models is summarized as its entries, and when spelling out their
values would make a long cell, by their names alone with the file that sets them.

``python -m toolbox.scenario.reference`` prints the reference; ``--readme FILE`` rewrites the
block between :data:`README_MARKERS` in FILE, the manual's page :data:`REFERENCE_PAGE`
(``python -m toolbox.scenario`` does the same). A pattern is printed as code, so that a
Markdown renderer does not read its brackets as a link.
"""

from __future__ import annotations

import inspect
import json
import re
import sys
import types
import typing
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import to_jsonable_python

from toolbox.scenario.model import Scenario
from toolbox.scenario.schema import is_model, iter_models, tag_key, tag_of, union_members

README_MARKERS = ("<!-- reference:start -->", "<!-- reference:end -->")
#: The manual's page that holds the reference, relative to the repository's root.
REFERENCE_PAGE = "docs/reference/scenario.md"

#: A list of models whose entries, values included, take more characters is shown by name.
LONG_DEFAULT = 200


def models() -> list[type[BaseModel]]:
    """Every model reachable from :class:`Scenario`, breadth-first in field order."""
    order, queue, seen = [], [Scenario], set()
    while queue:
        model = queue.pop(0)
        if model in seen:
            continue
        seen.add(model)
        order.append(model)
        for field in model.model_fields.values():
            queue.extend(m for m in iter_models(field.annotation) if m not in seen)
    return order


def class_description(model: type) -> str:
    """The first paragraph of the model's docstring as one line ("" without a docstring)."""
    doc = inspect.cleandoc(model.__dict__.get("__doc__") or "")
    return _one_line(doc.split("\n\n", 1)[0])


def reference_markdown() -> str:
    """Markdown tables of every scenario model and field, generated from the models."""
    lines = []
    for model in models():
        lines += [f"#### `{model.__name__}`", ""]
        description = class_description(model)
        if description:
            lines += [description, ""]
        lines += ["| key | type | default | constraints | meaning |", "|---|---|---|---|---|"]
        for name, field in model.model_fields.items():
            meaning = _one_line(field.description or "").replace("|", "\\|")
            lines.append(f"| `{name}` | {_type_text(field.annotation)} | "
                         f"{_default_text(model, field)} | {_constraints(field)} | {meaning} |")
        lines.append("")
    return "\n".join(lines)


def readme_with_reference(text: str) -> str:
    """``text`` (the reference page) with the block between the reference markers regenerated."""
    start, end = README_MARKERS
    head, _, rest = text.partition(start)
    _, _, tail = rest.partition(end)
    return f"{head}{start}\n{reference_markdown()}\n{end}{tail}"


def main(argv: list[str]) -> int:
    """``--readme FILE`` rewrites that file's reference block; no argument prints it."""
    if not argv:
        print(reference_markdown())
        return 0
    if argv[0] == "--readme" and len(argv) == 2:
        readme = Path(argv[1])
        readme.write_text(readme_with_reference(readme.read_text(encoding="utf-8")), encoding="utf-8")
        return 0
    print(f"usage: python -m toolbox.scenario.reference [--readme {REFERENCE_PAGE}]", file=sys.stderr)
    return 2


# --- cells ----------------------------------------------------------------------------------
def _one_line(text: str) -> str:
    """``text`` on one line; a Sphinx cross-reference becomes a code span of its last name."""
    text = re.sub(r":\w+:`~?(?:[\w.]*\.)?([^`.]+)`", r"`\1`", text)
    return " ".join(text.split())


def _type_text(annotation) -> str:
    members = union_members(annotation)
    parts = []
    for m in members:
        if is_model(m):
            tag = tag_of(m)
            parts.append(f"`{m.__name__}`" + (f" ({tag_key(m)} `{tag}`)" if tag else ""))
        elif m is type(None):
            parts.append("null")
        elif typing.get_origin(m) is Literal:
            parts.append(" \\| ".join(f"`{a}`" for a in typing.get_args(m)))
        elif typing.get_origin(m) in (list, tuple):
            parts.append(f"list of {' / '.join(_type_text(a) for a in typing.get_args(m)[:1] if a is not Ellipsis)}")
        else:
            parts.append(getattr(m, "__name__", str(m)).replace("typing.", ""))
    return " or ".join(parts)


_SYMBOLS = (("ge", "≥"), ("gt", ">"), ("le", "≤"), ("lt", "<"), ("min_length", "min length"),
            ("max_length", "max length"), ("pattern", "pattern"))


def _constraints(field: FieldInfo) -> str:
    """The field's own bounds, then those of its elements (``each ≥ 0, ≤ 100``) and of the
    values of a mapping, found inside unions and ``Annotated`` types too."""
    return ", ".join(dict.fromkeys(_metadata_bounds(field.metadata) + _annotation_bounds(field.annotation)))


def _metadata_bounds(metadata) -> list[str]:
    out = []
    for meta in metadata:
        if isinstance(meta, FieldInfo):  # a Field(...) inside an Annotated type
            out += _metadata_bounds(meta.metadata)
            continue
        for name, symbol in _SYMBOLS:
            value = getattr(meta, name, None)
            if value is not None:
                out.append(f"{symbol} `{value}`" if name == "pattern" else f"{symbol} {_number(value)}")
    return out


def _annotation_bounds(annotation) -> list[str]:
    """Bounds written in the type: ``Annotated`` metadata (inside unions too), and, prefixed
    ``each``, those of a list's or tuple's elements and a mapping's values."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    out: list[str] = []
    if origin is typing.Annotated:
        out = _metadata_bounds(args[1:]) + _annotation_bounds(args[0])
    elif origin in (typing.Union, types.UnionType):
        out = [b for member in args for b in _annotation_bounds(member)]
    elif origin in (list, tuple, dict):
        elements = args[1:] if origin is dict else [a for a in args if a is not Ellipsis]
        out = [b if b.startswith("each ") else f"each {b}"
               for element in dict.fromkeys(elements) for b in _annotation_bounds(element)]
    return list(dict.fromkeys(out))


def _number(value) -> str:
    """A bound as written (``1000000.0`` as ``1e+06``, so the column stays short)."""
    if isinstance(value, float) and (abs(value) >= 1e5 or 0 < abs(value) < 1e-3):
        return f"{value:g}"
    return str(value)


def _default_text(owner: type[BaseModel], field: FieldInfo) -> str:
    if field.is_required():
        return "required"
    value = field.get_default(call_default_factory=True)
    if isinstance(value, BaseModel):
        return _model_text(value)
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, BaseModel) for v in value):
        return _models_text(owner, field, value)
    return _json(value)


def _json(value: Any) -> str:
    return f"`{json.dumps(to_jsonable_python(value))}`"


def _changed(model: BaseModel) -> dict[str, Any]:
    """The model's values that differ from its class's defaults (JSON types)."""
    return model.model_dump(mode="json", exclude_defaults=True)


def _model_text(model: BaseModel) -> str:
    changed = _changed(model)
    name = f"`{type(model).__name__}`"
    return f"{name} with {_json(changed)}" if changed else f"{name} defaults"


def _label(model: BaseModel) -> tuple[str, str]:
    """The field that names an entry of a list, and its value: ``name``, else ``kind``."""
    name = getattr(model, "name", None)
    if isinstance(name, str):
        return "name", name
    tag = tag_of(type(model))
    return (tag_key(type(model)), tag) if tag else ("", type(model).__name__)


def _models_text(owner: type[BaseModel], field: FieldInfo, entries) -> str:
    head = f"{len(entries)} entries:"
    labels, spelled = [], []
    for entry in entries:
        key, label = _label(entry)
        changed = {k: v for k, v in _changed(entry).items() if k != key}
        labels.append(f"`{label}`")
        spelled.append(f"`{label}`" + (f" {_json(changed)}" if changed else ""))
    if spelled == labels:
        return f"{head} {', '.join(labels)}, each with its defaults"
    text = f"{head} {', '.join(spelled)}"
    if len(text) <= LONG_DEFAULT:
        return text
    factory = field.default_factory
    module = getattr(factory, "__module__", None) or owner.__module__
    source = Path(*module.split(".")).with_suffix(".py").as_posix()
    named = getattr(factory, "__name__", "<lambda>") != "<lambda>"
    where = f"set by `{factory.__name__}()` in {source}" if named else f"set in {source}"
    return f"{head} {', '.join(labels)}; values {where}"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
