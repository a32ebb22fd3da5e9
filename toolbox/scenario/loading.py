"""Loading a scenario file, with errors that name file, line, column and key.

:func:`load_scenario` reads one YAML file and validates it as a
:class:`~toolbox.scenario.Scenario`. Every bad input raises
:class:`~toolbox.scenario.ScenarioError` with one line per problem (at most
:data:`MAX_PROBLEMS`), each ``FILE:LINE:COL: dotted.key: what was expected; found …`` with a
did-you-mean for a misspelt key or choice: pydantic's error ``loc`` is mapped onto the marks
of ``yaml.compose``, and the allowed keys at a ``loc`` come from walking the models along it.
A validator's message that starts with a dotted key path (``map.legend.0.terrain: ...``) is
located at that key. :func:`scenario_error` and :func:`scenario_errors` build the same kind
of message for checks made after loading. Lines are sorted by their position in the file, and
a misspelt required key is reported once, as the unknown key with its did-you-mean.

The file itself is read by :func:`toolbox.scenario.reading.read_yaml`, which bounds what a
hostile file can cost (size, nesting, aliases) before any Python object is built. Every value
shown in a message is cut at 80 characters and control characters are escaped, so each
problem is one line.
"""

from __future__ import annotations

import difflib
import json
import re
import typing
import weakref
from pathlib import Path

import yaml
from pydantic import ValidationError

from toolbox import registry
from toolbox.scenario.model import Scenario, ScenarioError
from toolbox.scenario.reading import MAX_SHOWN, dotted, line, read_yaml, shown
from toolbox.scenario.schema import is_model, iter_models, tag_key, tag_of, union_members

MAX_PROBLEMS = 20


def load_scenario(path, edit=None) -> Scenario:
    """Load and validate a scenario file; raise :class:`ScenarioError` on any bad input.

    ``edit``, if given, changes the file's data (a mapping, in place) before it is validated,
    e.g. to leave out a file that a command is about to write; errors still point into the file."""
    path = Path(path)
    root, data = read_yaml(path)
    if root is None:
        raise ScenarioError(line(f"{path}:1:1", "the scenario file is empty; expected a mapping of keys "
                                 f"such as {', '.join(list(Scenario.model_fields)[:6])}"))
    if not isinstance(data, dict):
        raise ScenarioError(line(_position(path, root), "the top level must be a mapping of keys; "
                                 f"found {type(data).__name__}"))
    if edit is not None:
        edit(data)
    context = {"base_dir": str(path.parent), "check_files": True}
    try:
        scenario = Scenario.model_validate_json(json.dumps(data), context=context)
    except ValidationError as exc:
        raise ScenarioError("\n".join(_problems(path, root, exc.errors()))) from None
    scenario._source = path
    return scenario


def scenario_error(scenario: Scenario, loc: tuple, message: str) -> ScenarioError:
    """A :class:`ScenarioError` pointing at ``loc`` of the file ``scenario`` came from.

    For checks that need more than the file, e.g. ``slots`` larger than the domain's library.
    """
    return scenario_errors(scenario, [(loc, message)])


def scenario_errors(scenario: Scenario, problems: list[tuple[tuple, str]]) -> ScenarioError:
    """One :class:`ScenarioError` with a located line per ``(loc, message)`` of ``problems``,
    sorted by position in the file (at most :data:`MAX_PROBLEMS` lines)."""
    path = scenario.source
    root = None
    if path is not None:
        try:
            root, _ = read_yaml(path)
        except ScenarioError:  # the file changed since it was loaded
            root = None
    if root is None:
        where = f"{path if path is not None else '<scenario>'}:1:1"
        return ScenarioError("\n".join(line(where, f"{dotted(list(loc))}: {message}")
                                       for loc, message in problems[:MAX_PROBLEMS]))
    located = []
    for loc, message in problems:
        node, keys, _ = _locate(root, loc)
        located.append((node, f"{dotted(keys)}: {message}"))
    return ScenarioError("\n".join(_sorted_lines(path, located)))


# --- validation errors onto the YAML ---------------------------------------------------------
def _problems(path: Path, root: yaml.Node, errors: list[dict]) -> list[str]:
    """One located line per distinct problem, sorted by position, at most :data:`MAX_PROBLEMS`.

    A required key that is missing because it is misspelt is reported once, as the unknown
    key with its did-you-mean."""
    distinct: dict[tuple, dict] = {}
    for error in errors:  # a union reports one error per member it tried, at the same node
        node, keys, _ = _locate(root, tuple(error.get("loc", ())))
        distinct.setdefault((id(node), *map(str, keys)), error)
    explained = _misspelt_keys(distinct.values())
    located = [_format_error(root, error) for error in distinct.values()
               if not (error.get("type") == "missing" and tuple(error.get("loc", ())) in explained)]
    return _sorted_lines(path, located)


def _misspelt_keys(errors) -> set[tuple]:
    """The ``loc`` of every required key that an unknown key beside it looks like."""
    explained = set()
    for error in errors:
        loc = tuple(error.get("loc", ()))
        if error.get("type") == "extra_forbidden" and loc:
            close = _close_match(str(loc[-1]), _allowed_keys(loc[:-1]))
            if close is not None:
                explained.add((*loc[:-1], close))
    return explained


def _sorted_lines(path: Path, located: list[tuple[yaml.Node, str]]) -> list[str]:
    """``FILE:LINE:COL: text`` lines in the order of their nodes in the file (ties keep their
    order), cut at :data:`MAX_PROBLEMS` with a count of the rest."""
    located = sorted(located, key=lambda item: (item[0].start_mark.line, item[0].start_mark.column))
    lines = [line(_position(path, node), text) for node, text in located[:MAX_PROBLEMS]]
    if len(located) > MAX_PROBLEMS:
        rest = len(located) - MAX_PROBLEMS
        lines[-1] += f" (+{rest} more problem{'s' if rest > 1 else ''})"
    return lines


_ENTRIES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _entry(node: yaml.MappingNode, key: str):
    """The (key node, value node) of ``key`` in a mapping node, or None (indexed once)."""
    if node not in _ENTRIES:
        _ENTRIES[node] = {k.value: (k, v) for k, v in node.value if isinstance(k, yaml.ScalarNode)}
    return _ENTRIES[node].get(key)


def _locate(root: yaml.Node, loc: tuple) -> tuple[yaml.Node, list, bool]:
    """Deepest YAML node along pydantic's ``loc``; the YAML key path; whether all matched."""
    node, keys, complete = root, [], True
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            match = _entry(node, str(part))
            if match is None:
                if part in _union_tags():  # a discriminated union's tag in the loc
                    continue
                complete = False
                keys.append(part)
                break
            keys.append(part)
            node = match[1]
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int):
            if part >= len(node.value):
                complete = False
                break
            keys.append(part)
            node = node.value[part]
        elif isinstance(part, str) and (part in _union_tags() or isinstance(node, yaml.ScalarNode)):
            continue  # a union's tag, or the name of the union member that was tried
        else:
            complete = False
            keys.append(part)
            break
    return node, keys, complete


def _key_node(root: yaml.Node, loc: tuple) -> yaml.Node | None:
    """The key node of the last element of ``loc`` (for an unknown key)."""
    parent, _, _ = _locate(root, loc[:-1])
    match = _entry(parent, str(loc[-1])) if isinstance(parent, yaml.MappingNode) else None
    return match[0] if match else None


def _format_error(root: yaml.Node, error: dict) -> tuple[yaml.Node, str]:
    """The node a validation error is about and its message (``dotted.key: ...``)."""
    loc = tuple(error.get("loc", ()))
    kind = error.get("type", "")
    node, keys, complete = _locate(root, loc)
    if kind == "extra_forbidden":
        node = _key_node(root, loc) or node
        allowed = _allowed_keys(loc[:-1])
        hint = _did_you_mean(str(loc[-1]), allowed)
        choices = f"; allowed keys: {', '.join(allowed)}" if allowed and not hint else ""
        return node, f"{dotted(keys)}: unknown key{hint}{choices}"
    path_text = dotted(keys)
    if kind == "missing":
        return node, f"{path_text}: required key is missing"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        ctx = error.get("ctx", {})
        key = str(ctx.get("discriminator", "'kind'")).strip(" '\"")
        if complete and isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if k.value == key), node)
        expected = [t.strip(" '\"") for t in str(ctx.get("expected_tags", "")).split(",")]
        expected = [t for t in expected if t] or _allowed_tags(loc, key)
        if kind == "union_tag_not_found":
            return node, f"{path_text}: missing {key!r} (one of {', '.join(expected)})"
        found = ctx.get("tag")
        hint = _did_you_mean(str(found), expected)
        return node, (f"{path_text}.{key}: unknown {key} {shown(found)}{hint}; expected one of "
                      f"{', '.join(expected)}")
    found = error.get("input")
    message = re.sub(r"^Value error, ", "", error.get("msg", "invalid value"))
    if kind == "value_error" and (inner := re.match(r"^([\w.]+): (.+)$", message, re.S)):
        sub = [int(p) if p.isdigit() else p for p in inner[1].split(".")]
        sub_node, _, _ = _locate(root, loc + tuple(sub))
        if sub_node is not node:  # the validator named a key below its model, and it is there
            return sub_node, f"{dotted(keys + sub)}: {inner[2]}"
    if kind == "finite_number":
        message = "must be finite"
    hint = ""
    if isinstance(found, bool) and ("integer" in message or "number" in message or "string" in message):
        hint = " (YAML reads yes/no/on/off/true/false as booleans)"
    found_text = type(found).__name__ if isinstance(found, (dict, list)) else shown(found)
    if kind == "literal_error":
        hint = _did_you_mean(str(found), re.findall(r"'([^']*)'", message)) + hint
    return node, f"{path_text}: {message}; found {found_text}{hint}"


def _position(path: Path, node: yaml.Node) -> str:
    mark = node.start_mark
    return f"{path}:{mark.line + 1}:{mark.column + 1}"


def _close_match(word: str, choices: list[str]) -> str | None:
    """The choice ``word`` most likely misspells, or None."""
    if len(word) > MAX_SHOWN:
        return None
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return close[0] if close else None


def _did_you_mean(word: str, choices: list[str]) -> str:
    close = _close_match(word, choices)
    return f" (did you mean {close!r}?)" if close is not None else ""


# --- walking the models along a loc (for did-you-mean) --------------------------------------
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
            tag = tag_of(model)
            if tag:
                tags.add(tag)
            for field in model.model_fields.values():
                stack.extend(iter_models(field.annotation))
        _TAGS = tags
    return _TAGS


def _allowed_keys(loc: tuple) -> list[str]:
    """Field names of the model at ``loc`` (following union tags and list indices)."""
    keys: list[str] = []
    for cand in _models_at(loc):
        keys.extend(k for k in cand.model_fields if k not in keys)
    return keys


def _allowed_tags(loc: tuple, key: str) -> list[str]:
    """The variants (values of the discriminator ``key``) the union at ``loc`` accepts."""
    return [tag_of(m) for m in _models_at(loc) if tag_key(m) == key]


def _models_at(loc: tuple) -> list:
    """The models a value at ``loc`` may be (following union tags and list indices)."""
    candidates: list = [Scenario]
    for part in loc:
        tagged = [c for c in candidates if is_model(c) and tag_of(c) == part]
        if tagged:  # pydantic puts a discriminated union's tag into the loc
            candidates = tagged
            continue
        following: list = []
        for cand in candidates:
            if is_model(cand) and part in cand.model_fields:
                following += union_members(cand.model_fields[part].annotation)
            elif typing.get_origin(cand) in (list, tuple) and isinstance(part, int):
                following += [m for a in typing.get_args(cand)[:1] for m in union_members(a)]
        candidates = following
    return [cand for cand in candidates if is_model(cand)]
