"""Loading a scenario file, with errors that name file, line, column and key.

:func:`load_scenario` reads one YAML file (plain YAML, duplicate keys rejected) and validates
it as a :class:`~toolbox.scenario.Scenario`. Every bad input raises
:class:`~toolbox.scenario.ScenarioError` whose message starts ``FILE:LINE:COL:`` and names the
dotted key path, what was expected, what was found, and a did-you-mean for a misspelt key or
choice: pydantic's error ``loc`` is mapped onto the marks of ``yaml.compose``, and the
allowed keys at a ``loc`` come from walking the models along it. :func:`scenario_error`
builds the same kind of message for checks made after loading.
"""

from __future__ import annotations

import difflib
import json
import re
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Union

import yaml
from pydantic import ValidationError

from toolbox import registry
from toolbox.scenario import Scenario, ScenarioError
from toolbox.schema import StrictModel


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys instead of keeping the last one."""

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, yaml.Node] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                first = seen[key].start_mark
                raise yaml.constructor.ConstructorError(
                    None, None,
                    f"duplicate key {key!r} (first defined at line {first.line + 1})",
                    key_node.start_mark,
                )
            seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def load_scenario(path) -> Scenario:
    """Load and validate a scenario file; raise :class:`ScenarioError` on any bad input."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}:1:1: scenario file not found") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}:1:1: cannot read scenario file ({exc})") from None
    try:
        root = yaml.compose(text, Loader=_UniqueKeyLoader)
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        if not problem.startswith("duplicate key"):
            problem = f"YAML syntax error: {problem}"
        raise ScenarioError(f"{path}:{line}:{col}: {problem}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}:1:1: YAML error: {exc}") from None
    if data is None:
        raise ScenarioError(f"{path}:1:1: the scenario file is empty; expected a mapping of "
                            f"keys such as {', '.join(list(Scenario.model_fields)[:6])}")
    if not isinstance(data, dict):
        mark = root.start_mark
        raise ScenarioError(f"{path}:{mark.line + 1}:{mark.column + 1}: the top level must be a "
                            f"mapping of keys; found {type(data).__name__}")
    try:
        payload = json.dumps(data, default=str)
        scenario = Scenario.model_validate_json(payload, context={"base_dir": str(path.parent)})
    except ValidationError as exc:
        errors = exc.errors()
        more = f" (+{len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})" if len(errors) > 1 else ""
        raise ScenarioError(_format_error(path, root, errors[0]) + more) from None
    except TypeError as exc:  # e.g. a non-string mapping key
        raise ScenarioError(f"{path}:1:1: unsupported YAML content ({exc})") from None
    scenario._source = path
    return scenario


def scenario_error(scenario: Scenario, loc: tuple, message: str) -> ScenarioError:
    """A :class:`ScenarioError` pointing at ``loc`` of the file ``scenario`` came from.

    For checks that need more than the file, e.g. ``slots`` larger than the domain's library.
    """
    path = scenario.source
    if path is None:
        return ScenarioError(f"<scenario>:1:1: {'.'.join(map(str, loc))}: {message}")
    root = yaml.compose(path.read_text(encoding="utf-8"), Loader=_UniqueKeyLoader)
    node, keys, _ = _locate(root, loc)
    mark = node.start_mark
    return ScenarioError(f"{path}:{mark.line + 1}:{mark.column + 1}: {'.'.join(keys)}: {message}")


def _locate(root: yaml.Node, loc: tuple) -> tuple[yaml.Node, list[str], bool]:
    """Deepest YAML node along pydantic's ``loc``; the YAML key path; whether all matched."""
    node, keys, complete = root, [], True
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            match = next(((k, v) for k, v in node.value if k.value == str(part)), None)
            if match is None:
                if part in _union_tags():  # a discriminated union's tag in the loc
                    continue
                complete = False
                keys.append(str(part))
                break
            keys.append(str(part))
            node = match[1]
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int):
            if part >= len(node.value):
                complete = False
                break
            keys.append(str(part))
            node = node.value[part]
        elif part in _union_tags():
            continue
        else:
            complete = False
            keys.append(str(part))
            break
    return node, keys, complete


def _key_node(root: yaml.Node, loc: tuple) -> yaml.Node | None:
    """The key node of the last element of ``loc`` (for an unknown key)."""
    parent, _, _ = _locate(root, loc[:-1])
    if isinstance(parent, yaml.MappingNode):
        for k, _ in parent.value:
            if k.value == str(loc[-1]):
                return k
    return None


def _format_error(path: Path, root: yaml.Node, error: dict) -> str:
    loc = tuple(error.get("loc", ()))
    kind = error.get("type", "")
    node, keys, complete = _locate(root, loc)
    if kind == "extra_forbidden":
        key_node = _key_node(root, loc)
        node = key_node or node
        allowed = _allowed_keys(loc[:-1])
        hint = _did_you_mean(str(loc[-1]), allowed)
        where = _position(path, node)
        choices = f"; allowed keys: {', '.join(allowed)}" if allowed and not hint else ""
        return f"{where}: {'.'.join(keys)}: unknown key{hint}{choices}"
    where = _position(path, node)
    dotted = ".".join(keys) or "<top level>"
    if kind == "missing":
        return f"{where}: {dotted}: required key is missing"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        if complete and isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if k.value == "kind"), node)
            where = _position(path, node)
        ctx = error.get("ctx", {})
        expected = [t.strip(" '\"") for t in str(ctx.get("expected_tags", "")).split(",")]
        expected = [t for t in expected if t]
        found = ctx.get("tag")
        if kind == "union_tag_not_found":
            return (f"{where}: {dotted}: missing 'kind' (one of {', '.join(expected)})")
        hint = _did_you_mean(str(found), expected)
        return (f"{where}: {dotted}.kind: unknown kind {found!r}{hint}; expected one of "
                f"{', '.join(expected)}")
    found = error.get("input")
    message = error.get("msg", "invalid value")
    message = re.sub(r"^Value error, ", "", message)
    hint = ""
    if isinstance(found, bool) and ("integer" in message or "number" in message or "string" in message):
        hint = " (YAML reads yes/no/on/off/true/false as booleans)"
    if isinstance(found, (dict, list)):
        found_text = type(found).__name__
    else:
        found_text = repr(found)
    if kind == "literal_error":
        expected = re.findall(r"'([^']*)'", message)
        hint = _did_you_mean(str(found), expected) + hint
    return f"{where}: {dotted}: {message}; found {found_text}{hint}"


def _position(path: Path, node: yaml.Node) -> str:
    mark = node.start_mark
    return f"{path}:{mark.line + 1}:{mark.column + 1}"


def _did_you_mean(word: str, choices: list[str]) -> str:
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


# --- walking the models along a loc (for did-you-mean) --------------------------------------
def _union_members(annotation) -> list:
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _union_members(typing.get_args(annotation)[0])
    if origin in (Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in _union_members(a)]
    return [annotation]


def _tag_of(model) -> str | None:
    field = getattr(model, "model_fields", {}).get("kind")
    if field is None:
        return None
    args = typing.get_args(field.annotation)
    return str(args[0]) if args else None


def _iter_models(annotation):
    for member in _union_members(annotation):
        if _is_model(member):
            yield member
        for arg in typing.get_args(member):
            yield from _iter_models(arg)


_TAGS: set[str] | None = None


def _forget_tags() -> None:
    global _TAGS
    _TAGS = None


registry.on_change(_forget_tags)  # a new domain brings new tags


def _union_tags() -> set[str]:
    """Every ``kind`` tag of every model reachable from :class:`Scenario`."""
    global _TAGS
    if _TAGS is None:
        tags, stack, seen = set(), [Scenario], set()
        while stack:
            model = stack.pop()
            if model in seen:
                continue
            seen.add(model)
            tag = _tag_of(model)
            if tag:
                tags.add(tag)
            for field in model.model_fields.values():
                stack.extend(_iter_models(field.annotation))
        _TAGS = tags
    return _TAGS


def _is_model(obj) -> bool:
    return isinstance(obj, type) and issubclass(obj, StrictModel)


def _allowed_keys(loc: tuple) -> list[str]:
    """Field names of the model at ``loc`` (following union tags and list indices)."""
    candidates: list = [Scenario]
    for part in loc:
        tagged = [c for c in candidates if _is_model(c) and _tag_of(c) == part]
        if tagged:  # pydantic puts a discriminated union's tag into the loc
            candidates = tagged
            continue
        following: list = []
        for cand in candidates:
            if _is_model(cand) and part in cand.model_fields:
                following += _union_members(cand.model_fields[part].annotation)
            elif typing.get_origin(cand) in (list, tuple) and isinstance(part, int):
                following += [m for a in typing.get_args(cand)[:1] for m in _union_members(a)]
        candidates = following
    keys: list[str] = []
    for cand in candidates:
        if _is_model(cand):
            keys.extend(k for k in cand.model_fields if k not in keys)
    return keys
