"""What a bundle's ``.skops`` file may hold, checked on its ``schema.json`` before skops builds it.

skops describes the object it saved as a tree of nodes in ``schema.json``; each node names a
``__loader__`` (the node class that builds it) and a ``__module__`` and ``__class__`` (the type
it builds, or for a method the class whose method it is). Several node classes call what a
node names: a reduce-style node calls its type with arguments from the file, a function node
returns the named function, a type node imports the named module. :func:`check_schema` walks
the tree itself, iteratively with :data:`MAX_DEPTH` and :data:`MAX_NODES` caps, and accepts a
node only when its loader and its exact qualified name are a pair of
:data:`~toolbox.bundle.types.ALLOWED`; a loader outside the list (a function, a partial, an
operator, a constructor-from-reduce node, a bytes node...) is refused whatever it names.
On top of the names, each node must have the keys its loader reads with the types it reads;
a dict's keys are rebuilt only as ``str``; the nodes that call something (the loss, the tree,
the random generator) must have the exact shape of arguments skops writes for them, within
caps; an array node names its own ``.npy`` member and holds no objects; an attribute set on
an object may not hide one of its class's methods; and a node whose ``__id__`` repeats an
earlier one's (skops then reuses the earlier node) must be equal to it but for the ids inside
it and the names of array members of equal content, so no node stands for a different one and
no node contains itself. The protocol must be :data:`~toolbox.bundle.types.PROTOCOL` (an older
one would select skops' older node classes).
"""

from __future__ import annotations

import importlib
import json
from typing import Any

from toolbox.bundle.read import ArrayHeader, BundleError
from toolbox.bundle.types import ALLOWED, PROTOCOL

MAX_DEPTH = 64
"""Deepest nesting of nodes (the committed reports' files and every kind's reach 15)."""
MAX_NODES = 100_000
"""Most nodes walked in ``schema.json`` (a forest has about 53 per tree; for a real model the
:data:`~toolbox.bundle.read.MAX_SCHEMA_BYTES` cap comes first)."""
MAX_JSON_CHARS = 1 << 20
MAX_ID = 1 << 64
MAX_TREE_FEATURES = 1 << 24
MAX_TREE_OUTPUTS = 1 << 20

_COMMON = {"__class__", "__module__", "__loader__", "__id__"}
_KEYS = {"DictNode": {"content", "key_types"}, "ListNode": {"content"}, "TupleNode": {"content"},
         "JsonNode": {"content", "is_json"}, "TypeNode": set(), "NdArrayNode": {"type", "file"},
         "ObjectNode": {"content"}, "MethodNode": {"content"}, "LossNode": {"__reduce__", "content"},
         "TreeNode": {"__reduce__", "content"}, "RandomGeneratorNode": {"content"}}
_NODE_KEYS = {loader: frozenset(_COMMON | keys) for loader, keys in _KEYS.items()}
_ROOT_KEYS = {loader: keys | {"protocol", "_skops_version"} for loader, keys in _NODE_KEYS.items()}
_ALLOWED_NAMES = frozenset(name for _, name in ALLOWED)
_ROLE_LOADERS = {"value": frozenset(_KEYS) - {"TypeNode"}, "key_types": {"ListNode"}, "type": {"TypeNode"}}
_TREE_STATE = {"max_depth", "node_count", "nodes", "values"}
_BIT_GENERATOR = {"bit_generator", "state", "has_uint32", "uinteger"}
_SEED_SEQUENCE = {"entropy", "spawn_key", "pool_size", "n_children_spawned"}
_UINT128 = 1 << 128


def check_schema(schema: Any, headers: dict[str, ArrayHeader], root_classes: tuple[str, ...],
                 where) -> list[str]:
    """The qualified names ``schema`` builds, once every node of it is checked.

    Parameters
    ----------
    schema : the parsed ``schema.json``
    headers : the ``.npy`` members of the file and what they hold
    root_classes : the classes the root object may be (the method kind's estimator)
    where : the file, for messages

    Raises
    ------
    BundleError
        A node outside :data:`ALLOWED` (all of them named, sorted), or a node of the wrong shape.
    """
    walk = _Walk(headers, where)
    walk.run(schema)
    if walk.refused:
        names = sorted(walk.refused)
        more = f" and {len(names) - 5} more" if len(names) > 5 else ""
        raise BundleError(f"{where}: holds types outside the allow-list: {names[:5]}{more}")
    root = f"{schema.get('__module__')}.{schema.get('__class__')}"
    if schema.get("__loader__") != "ObjectNode" or root not in root_classes:
        raise BundleError(f"{where}: holds a {root}, not the {' or '.join(root_classes)} of its "
                          "method's kind")
    return sorted(walk.names)


class _Walk:
    """One iterative walk of a schema: :meth:`run` checks every node once in each role it has.

    A role is what the parent reads the node as: ``value`` (any value node), ``key_types`` (a
    dict's list of key types), ``type`` (one key type) or a loader name (a node of that loader).
    """

    def __init__(self, headers: dict[str, ArrayHeader], where):
        self.headers, self.where = headers, where
        self.refused: set[str] = set()
        self.names: set[str] = set()
        self.first: dict[int, dict] = {}
        self.done: set[tuple[int, bool]] = set()
        self.count = 0

    def fail(self, problem: str):
        raise BundleError(f"{self.where}: schema.json: {problem}")

    def run(self, schema: Any) -> None:
        if not isinstance(schema, dict):
            self.fail("is not a skops node")
        if type(schema.get("protocol")) is not int or schema["protocol"] != PROTOCOL:
            self.fail(f"protocol {str(schema.get('protocol'))[:20]!r}; this toolbox reads skops "
                      f"protocol {PROTOCOL}")
        if not isinstance(schema.get("_skops_version"), str):
            self.fail("has no _skops_version")
        stack = [(schema, "value", 0)]
        try:
            while stack:
                stack.extend(self.node(*stack.pop()))
        except RecursionError:  # comparing two nodes of one id nested beyond Python's limit
            self.fail("nodes nested too deeply to compare")

    def node(self, state: Any, role: str, depth: int) -> list:
        """Check one node in ``role``; the children to check next."""
        if depth > MAX_DEPTH:
            self.fail(f"nodes nested deeper than {MAX_DEPTH} levels")
        self.count += 1
        if self.count > MAX_NODES:
            self.fail(f"more than {MAX_NODES} nodes")
        if type(state) is not dict:
            self.fail(f"a node is a {type(state).__name__}, not an object")
        loader, module, cls = state.get("__loader__"), state.get("__module__"), state.get("__class__")
        if type(loader) is not str or type(module) is not str or type(cls) is not str:
            self.fail("a node without __loader__, __module__ and __class__ strings")
        name = f"{module}.{cls}"
        if loader == "MethodNode":
            content = state.get("content")
            name = f"{name}.{content.get('func') if type(content) is dict else None}"
        if (loader, name) not in ALLOWED:
            self.refused.add(f"{name} as {loader}" if name in _ALLOWED_NAMES else name)
            return []
        node_id = state["__id__"] if "__id__" in state else None
        if type(node_id) is not int or not 0 < node_id < MAX_ID:
            self.fail(f"a {name} node has the __id__ {str(node_id)[:40]!r}")
        if state.keys() != (_ROOT_KEYS if depth == 0 else _NODE_KEYS)[loader]:
            self.fail(f"a {loader} of {name} has the keys {sorted(state)[:8]}")
        first = self.first.setdefault(node_id, state)
        if first is not state and first != state and not self.same(first, state):
            self.fail(f"two different nodes share the __id__ {node_id}")
        if loader not in _ROLE_LOADERS.get(role, (role,)):
            wanted = " or ".join(sorted(_ROLE_LOADERS.get(role, (role,))))
            self.fail(f"a {loader} of {name} where a {wanted} belongs")
        seen = (node_id, role == "key_types")  # only a list's children depend on its role
        if seen in self.done:
            return []
        self.done.add(seen)
        self.names.add(name)
        return getattr(self, loader)(state, name, role, depth + 1)

    # -- one method per loader: check its own keys, return its children with their roles ----
    def DictNode(self, state, name, role, depth):
        content, key_types = state["content"], state["key_types"]
        if not isinstance(content, dict):
            self.fail("a dict node's content is not an object")
        if not (isinstance(key_types, dict) and isinstance(key_types.get("content"), list)
                and len(key_types["content"]) == len(content)):
            self.fail("a dict node's key_types is not a list of one type per key")
        return [(value, "value", depth) for value in content.values()] + [(key_types, "key_types", depth)]

    def ListNode(self, state, name, role, depth):
        return [(item, "type" if role == "key_types" else "value", depth) for item in self._items(state)]

    def TupleNode(self, state, name, role, depth):
        return [(item, "value", depth) for item in self._items(state)]

    def _items(self, state) -> list:
        if not isinstance(state["content"], list):
            self.fail(f"a {state['__loader__']}'s content is not a list")
        return state["content"]

    def JsonNode(self, state, name, role, depth):
        self.json_value(state)
        return []

    def json_value(self, state):
        """The scalar a JSON node holds (str, int, float, bool or None)."""
        text = state.get("content")
        if state.get("is_json") is not True or not isinstance(text, str) or len(text) > MAX_JSON_CHARS:
            self.fail(f"a JSON node's content is not a JSON text of at most {MAX_JSON_CHARS} characters")
        try:
            value = json.loads(text)
        except (ValueError, RecursionError) as exc:
            self.fail(f"a JSON node holds {text[:40]!r} ({str(exc)[:80]})")
        if value is not None and type(value) not in (str, int, float, bool):
            self.fail("a JSON node holds a container; skops writes containers as their own nodes")
        return value

    def TypeNode(self, state, name, role, depth):
        return []

    def NdArrayNode(self, state, name, role, depth):
        file = state["file"]
        if state["type"] != "numpy" or file != f"{state['__id__']}.npy":
            self.fail(f"an array node reads {str(file)[:40]!r}, not its own <__id__>.npy member")
        header = self.headers.get(file)
        if header is None:
            self.fail(f"an array node reads the member {file}, which the file does not hold")
        if name != "numpy.ndarray" and header.shape != ():
            self.fail(f"a {name} scalar node reads an array of shape {header.shape}")
        return []

    def ObjectNode(self, state, name, role, depth):
        attrs = state["content"]
        if isinstance(attrs, dict) and (attrs.get("__loader__"), attrs.get("content")) \
                == ("JsonNode", "null"):
            return [(attrs, "JsonNode", depth)]  # an object without attributes
        if not isinstance(attrs, dict) or not isinstance(attrs.get("content"), dict):
            self.fail(f"a {name} object's attributes are not a dict node")
        try:
            cls = getattr(importlib.import_module(state["__module__"]), state["__class__"])
        except (ImportError, AttributeError):
            self.fail(f"{name} does not exist in this installation")
        for key in attrs["content"]:
            defined = _static(cls, key)
            if key.startswith("__") or callable(defined) \
                    or isinstance(defined, (staticmethod, classmethod, property)):
                self.fail(f"a {name} object sets the attribute {key[:40]!r}, which would hide "
                          "what its class defines")
        return [(attrs, "DictNode", depth)]

    def MethodNode(self, state, name, role, depth):
        content = state["content"]
        owner = content.get("obj")
        own_class = (state["__module__"], state["__class__"])
        if set(content) != {"func", "obj"} or not isinstance(owner, dict) \
                or (owner.get("__module__"), owner.get("__class__")) != own_class:
            self.fail(f"the method node {name} is not bound to an object of its class")
        return [(owner, "ObjectNode", depth)]

    def LossNode(self, state, name, role, depth):
        args, attrs = self._reduce(state)
        if args["content"] != [] or attrs["content"] != {}:
            self.fail(f"the loss {name} has arguments or a state; skops writes it with neither")
        return [(args, "TupleNode", depth), (attrs, "DictNode", depth)]

    def TreeNode(self, state, name, role, depth):
        args, attrs = self._reduce(state)
        if len(args["content"]) not in (3, 4) or set(attrs["content"]) != _TREE_STATE:
            self.fail("a tree node's arguments are not (n_features, n_classes, n_outputs[, n_categories]) "
                      f"or its state is not {sorted(_TREE_STATE)}")
        n_features, n_classes, n_outputs, *n_categories = args["content"]
        if not (self._int(n_features, 1, MAX_TREE_FEATURES) and self._int(n_outputs, 1, MAX_TREE_OUTPUTS)):
            self.fail(f"a tree's n_features is not in [1, {MAX_TREE_FEATURES}] or its n_outputs not "
                      f"in [1, {MAX_TREE_OUTPUTS}]")
        features, outputs = self.json_value(n_features), self.json_value(n_outputs)
        sizes = [(self._array(n_classes), outputs)] + [(self._array(a), features) for a in n_categories]
        tree = attrs["content"]
        nodes, values = self._array(tree["nodes"]), self._array(tree["values"])
        if not (all(a.dtype.kind == "i" and a.shape == (n,) for a, n in sizes) and nodes.dtype.names
                and len(nodes.shape) == 1 and self._int(tree["node_count"], 1, nodes.shape[0])
                and self.json_value(tree["node_count"]) == nodes.shape[0]
                and self._int(tree["max_depth"], 0, nodes.shape[0])
                and len(values.shape) == 3 and values.shape[:2] == (nodes.shape[0], outputs)):
            self.fail("a tree's class and category counts, node_count, max_depth, nodes and values "
                      "do not agree")
        return [(args, "TupleNode", depth), (attrs, "DictNode", depth)]

    def _reduce(self, state) -> tuple[dict, dict]:
        reduce, attrs = state["__reduce__"], state["content"]
        args = reduce.get("args") if isinstance(reduce, dict) and set(reduce) == {"args"} else None
        if not (isinstance(args, dict) and isinstance(args.get("content"), list)
                and isinstance(attrs, dict) and isinstance(attrs.get("content"), dict)):
            self.fail(f"a {state['__loader__']} has no tuple of arguments and dict of state")
        return args, attrs

    def RandomGeneratorNode(self, state, name, role, depth):
        content = state["content"]
        if not isinstance(content, dict) or set(content) != {"bit_generator", "seed_seq"}:
            self.fail("a random generator node is not a bit generator and a seed sequence")
        bits = self._dict(content["bit_generator"], _BIT_GENERATOR)
        seeds = self._dict(content["seed_seq"], _SEED_SEQUENCE)
        inner = self._dict(bits["state"], {"state", "inc"})
        entropy, spawn_key = seeds["entropy"], seeds["spawn_key"]
        if not (self._is_json(bits["bit_generator"]) and self.json_value(bits["bit_generator"]) == "PCG64"
                and all(self._int(x, 0, _UINT128 - 1)
                        for x in (*inner.values(), bits["has_uint32"], bits["uinteger"]))
                and self._int(seeds["pool_size"], 4, 4) and self._int(seeds["n_children_spawned"], 0, 1 << 32)
                and (self._int(entropy, 0, _UINT128 - 1) if self._is_json(entropy)
                     else self._array(entropy).shape == () and entropy["__class__"] == "uint64")
                and isinstance(spawn_key, dict) and isinstance(spawn_key.get("content"), list)
                and len(spawn_key["content"]) <= 32
                and all(self._int(x, 0, 1 << 64) for x in spawn_key["content"])):
            self.fail("a random generator's state is not a PCG64 state and a seed sequence of pool size 4")
        return [(content["bit_generator"], "DictNode", depth), (content["seed_seq"], "DictNode", depth)]

    def same(self, first: dict, other: dict) -> bool:
        """Whether two nodes of one ``__id__`` are equal but for the ids of the nodes inside
        them and the names of array members of equal content (skops writes an object again
        where it recurs, with fresh copies of its attribute dict and of derived arrays)."""
        pairs = [(first, other)]
        while pairs:
            a, b = pairs.pop()
            if type(a) is not type(b):
                return False
            if isinstance(a, dict):
                if a.keys() - {"__id__"} != b.keys() - {"__id__"}:
                    return False
                if a.get("__loader__") == "NdArrayNode" and a.get("file") != b.get("file"):
                    known = a.get("file") in self.headers and b.get("file") in self.headers
                    if not known or self.headers[a["file"]] != self.headers[b["file"]]:
                        return False
                    pairs.extend((a[k], b[k]) for k in a if k not in ("__id__", "file"))
                else:
                    pairs.extend((a[k], b[k]) for k in a if k != "__id__")
            elif isinstance(a, list):
                if len(a) != len(b):
                    return False
                pairs.extend(zip(a, b))
            elif a != b:
                return False
        return True

    # -- small checks of the raw nodes that a calling node reads -----------------------------
    def _dict(self, state, keys: set) -> dict:
        content = state.get("content") if isinstance(state, dict) else None
        if not (isinstance(content, dict) and set(content) == keys):
            self.fail(f"a random generator's state is not a dict of {sorted(keys)}")
        return content

    @staticmethod
    def _is_json(state) -> bool:
        return isinstance(state, dict) and state.get("__loader__") == "JsonNode"

    def _int(self, state, low: int, high: int) -> bool:
        if not self._is_json(state):
            return False
        value = self.json_value(state)
        return type(value) is int and low <= value <= high

    def _array(self, state) -> ArrayHeader:
        if not (isinstance(state, dict) and state.get("__loader__") == "NdArrayNode"
                and isinstance(state.get("file"), str) and state["file"] in self.headers):
            self.fail("a node's argument is not an array of the file")
        return self.headers[state["file"]]


def _static(cls, key: str):
    """What ``cls`` itself defines under ``key`` (without calling a descriptor), or None."""
    for klass in cls.__mro__:
        if key in vars(klass):
            return vars(klass)[key]
    return None

