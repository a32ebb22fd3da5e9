"""Reading a scenario file as plain YAML, bounded before any Python object is built.

:func:`read_yaml` returns the composed root node (whose marks locate every error) and the
plain data (dicts with string keys, lists, scalars), or raises
:class:`~toolbox.scenario.ScenarioError` with one line ``FILE:LINE:COL: key: problem``:

* only regular files of at most :data:`MAX_FILE_BYTES` are read
  (:func:`toolbox.safe_files.read_bytes`: a FIFO cannot block; a symlink loop, a directory or
  a device is an error at 1:1);
* the composer stops at :data:`MAX_DEPTH` levels of nesting and :data:`MAX_NODES` nodes, so
  deep nesting is no ``RecursionError``;
* aliases are expanded at every use while the data is built, within :data:`MAX_NODES` values
  and :data:`MAX_EXPANDED_CHARS` characters (an alias bomb stops in milliseconds), and a
  circular alias is an error;
* keys must be scalars and distinct; their text is the key (``~:`` is the key ``'~'``);
* only plain YAML's tags (no ``!!python/...``, ``!!binary``, ``!!set``), no merge key ``<<``
  (write the keys out; an alias still stands for a whole value), numbers of at most
  :data:`MAX_NUMBER_CHARS` characters; floats may be written ``1e-3`` (YAML 1.2).

:func:`line` is the one way to write a message line: control characters escaped, so it stays
one line, and its text cut; :func:`shown` cuts an echoed value at :data:`MAX_SHOWN`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from toolbox.safe_files import FileProblem, read_bytes
from toolbox.scenario.model import ScenarioError

MAX_FILE_BYTES = 1 << 20
MAX_DEPTH = 64
MAX_NODES = 100_000
MAX_EXPANDED_CHARS = 4 * MAX_FILE_BYTES
MAX_NUMBER_CHARS = 100
MAX_SHOWN = 80
MAX_LINE = 400
"""Characters of a message line after its ``FILE:LINE:COL:``."""

_PLAIN_TAGS = {f"tag:yaml.org,2002:{t}" for t in
               ("str", "int", "float", "bool", "null", "timestamp", "seq", "map")}
_MERGE_TAG = "tag:yaml.org,2002:merge"


def read_yaml(path: Path, what: str = "scenario file") -> tuple[yaml.Node | None, Any]:
    """The root node and plain data of a scenario file (or another YAML file, named ``what``
    in messages); ``(None, None)`` for an empty one."""
    text = _read_text(path, what)
    loader = None
    try:
        root, loader = _fast_root(text)
        if loader is None:  # the pure-Python composer, which locates every problem
            loader = _Loader(text)  # the reader rejects control characters here
            root = loader.get_single_node()
        return root, (None if root is None else _Builder(loader).data(root, []))
    except _Problem as exc:
        key = f"{dotted(exc.keys)}: " if exc.keys else ""
        raise ScenarioError(line(_where(path, exc.mark), key + exc.problem)) from None
    except yaml.reader.ReaderError as exc:  # a position, no mark
        row, col = text.count("\n", 0, exc.position) + 1, exc.position - text.rfind("\n", 0, exc.position)
        character = chr(exc.character) if isinstance(exc.character, int) else exc.character
        raise ScenarioError(line(f"{path}:{row}:{col}", f"character {character!r} is not allowed in "
                                 "YAML (write it as an escape in a double-quoted string)")) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem and not exc.context.startswith("while"):  # the composer's
            first = f" at line {exc.context_mark.line + 1}" if exc.context_mark else ""
            problem = f"{exc.context}{first}, {exc.problem}"
        raise ScenarioError(line(_where(path, mark), f"YAML syntax error: {problem}")) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(line(f"{path}:1:1", f"YAML error: {exc}")) from None
    finally:
        if loader is not None:
            loader.dispose()


def line(where: str, text: str) -> str:
    """One message line ``WHERE: TEXT``: control characters escaped, ``text`` cut at MAX_LINE."""
    return _escaped(f"{where}: {cut(text, MAX_LINE)}")


def shown(value) -> str:
    """``repr(value)``, escaped and cut at :data:`MAX_SHOWN` characters."""
    return cut(_escaped(repr(value)))


def dotted(keys: list) -> str:
    """The dotted key path of ``keys``, each key cut (``''`` for an empty one); ``<top level>`` for none."""
    return ".".join(cut(str(k)) or "''" for k in keys) if keys else "<top level>"


def cut(text: str, limit: int = MAX_SHOWN) -> str:
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _escaped(text: str) -> str:
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def _where(path: Path, mark) -> str:
    return f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else f"{path}:1:1"


def _read_text(path: Path, what: str) -> str:
    hint = "; a scenario is a small text file" if what == "scenario file" else ""
    try:
        raw = read_bytes(path, MAX_FILE_BYTES, what, hint)
    except FileProblem as exc:
        raise ScenarioError(line(f"{path}:1:1", exc.message)) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        row, col = raw.count(b"\n", 0, exc.start) + 1, exc.start - raw.rfind(b"\n", 0, exc.start)
        raise ScenarioError(line(f"{path}:{row}:{col}", f"not UTF-8 text (byte 0x{raw[exc.start]:02x})")) from None


class _Problem(Exception):
    """A problem at a mark of the file, under the key path ``keys``."""

    def __init__(self, mark, keys: list, problem: str) -> None:
        super().__init__(problem)
        self.mark, self.keys, self.problem = mark, list(keys), problem


class _Loader(yaml.SafeLoader):
    """SafeLoader whose composer stops at :data:`MAX_DEPTH` levels and :data:`MAX_NODES` nodes."""

    def __init__(self, text: str) -> None:
        super().__init__(text)
        self.nodes, self.keys = 0, []

    def compose_node(self, parent, index):
        mark = self.peek_event().start_mark
        self.nodes += 1
        if len(self.keys) >= MAX_DEPTH:
            raise _Problem(mark, self.keys, f"nested deeper than {MAX_DEPTH} levels")
        if self.nodes > MAX_NODES:
            raise _Problem(mark, self.keys, f"more than {MAX_NODES} values")
        if parent is None:  # the document's root
            return super().compose_node(parent, index)
        # index: the key node of a value, the position in a list, None for a key itself
        self.keys.append(index.value if isinstance(index, yaml.ScalarNode) else
                         index if isinstance(index, int) else "?")
        try:
            return super().compose_node(parent, index)
        finally:
            self.keys.pop()


_FLOAT_EXPONENT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
"""Floats written ``1e-3`` (YAML 1.2), which YAML 1.1's resolver reads as strings."""
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_EXPONENT, list("-+0123456789."))


class _CLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """libyaml's parser and composer (C; it refuses nesting deeper than 1000 levels itself),
    with the plain data's resolvers."""


_CLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_EXPONENT, list("-+0123456789."))


def _fast_root(text: str):
    """``(root, loader)`` composed by libyaml when it composes ``text`` without a problem and
    the result is within :data:`MAX_DEPTH` and :data:`MAX_NODES` (counted as the Python
    composer counts them: every node once, an alias as one node); ``(None, None)`` otherwise,
    and the Python composer then reads the file and says where its problem is. About ten times
    faster than the Python composer on large files (a planning scene of 1000 primitives)."""
    if not getattr(yaml, "__with_libyaml__", False):
        return None, None
    loader = _CLoader(text)
    try:
        root = loader.get_single_node()
    except yaml.YAMLError:
        loader.dispose()
        return None, None
    if root is not None and not _within_limits(root):
        loader.dispose()
        return None, None
    return root, loader


def _within_limits(root: yaml.Node) -> bool:
    seen, count, stack = set(), 0, [(root, 0)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if depth > MAX_DEPTH or count > MAX_NODES:
            return False
        if id(node) in seen or isinstance(node, yaml.ScalarNode):
            continue  # an alias: the Python composer counts it once
        seen.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            stack.extend((item, depth + 1) for item in node.value)
        else:
            stack.extend((part, depth + 1) for pair in node.value for part in pair)
    return True


class _Builder:
    """Plain data from composed nodes: every alias expanded at its use, within the limits."""

    def __init__(self, loader: _Loader) -> None:
        self.loader, self.values, self.chars, self.open = loader, 0, 0, set()

    def data(self, node: yaml.Node, keys: list):
        self.values += 1
        if self.values > MAX_NODES:
            raise _Problem(node.start_mark, keys, f"more than {MAX_NODES} values once aliases are expanded")
        if len(keys) > MAX_DEPTH:
            raise _Problem(node.start_mark, keys, f"nested deeper than {MAX_DEPTH} levels once aliases "
                                                  "are expanded")
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, keys)
        if id(node) in self.open:
            raise _Problem(node.start_mark, keys, "circular alias: this anchored value contains an "
                                                  "alias to itself")
        self.check_tag(node, keys)
        self.open.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [self.data(item, keys + [i]) for i, item in enumerate(node.value)]
            out: dict[str, Any] = {}
            first: dict[str, yaml.Node] = {}
            for key_node, value_node in node.value:
                if key_node.tag == _MERGE_TAG:
                    raise _Problem(key_node.start_mark, keys + ["<<"], "the YAML merge key '<<' is not "
                                   "supported; write the keys out (an alias *name may stand for a whole value)")
                if not isinstance(key_node, yaml.ScalarNode):
                    kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                    raise _Problem(key_node.start_mark, keys, f"a key must be a plain scalar; found a {kind}")
                self.scalar(key_node, keys)
                key = key_node.value
                if key in first:
                    raise _Problem(key_node.start_mark, keys, f"duplicate key {shown(key)} (first "
                                   f"defined at line {first[key].start_mark.line + 1})")
                first[key] = key_node
                out[key] = self.data(value_node, keys + [key])
            return out
        finally:
            self.open.discard(id(node))

    def scalar(self, node: yaml.ScalarNode, keys: list):
        self.check_tag(node, keys)
        self.chars += len(node.value)
        if self.chars > MAX_EXPANDED_CHARS:
            raise _Problem(node.start_mark, keys, f"more than {MAX_EXPANDED_CHARS} characters once "
                                                  "aliases are expanded")
        if node.tag.endswith((":int", ":float")) and len(node.value) > MAX_NUMBER_CHARS:
            raise _Problem(node.start_mark, keys, f"number of {len(node.value)} characters is too long "
                                                  f"(at most {MAX_NUMBER_CHARS})")
        if re.search("[\ud800-\udfff]", node.value):
            raise _Problem(node.start_mark, keys, f"{shown(node.value)} holds a lone surrogate, "
                                                  "which is not Unicode text")
        try:
            value = self.loader.construct_object(node)
        except (ValueError, OverflowError, yaml.YAMLError) as exc:  # e.g. the date 2024-13-45
            reason = getattr(exc, "problem", None) or exc
            raise _Problem(node.start_mark, keys, f"cannot read {shown(node.value)}: {reason}") from None
        return value if isinstance(value, (str, int, float, bool, type(None))) else str(value)

    @staticmethod
    def check_tag(node: yaml.Node, keys: list) -> None:
        if node.tag not in _PLAIN_TAGS:
            raise _Problem(node.start_mark, keys, f"tag {shown(node.tag)} is not supported; scenario "
                                                  "files are plain YAML (strings, numbers, booleans, "
                                                  "lists, mappings)")
