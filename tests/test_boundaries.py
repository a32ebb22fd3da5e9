"""Import boundaries of the architecture, checked by walking the package with ``ast``.

- ``toolbox/conseqopt`` imports no other part of the toolbox and no robotics package;
- ``pydrake`` only inside ``toolbox/manipulation/`` and the generic ``toolbox/report/meshcat.py``;
- ``ompl`` in exactly one file;
- ``toolbox/report`` imports no domain (a domain owns its pictures and may use the report's
  generic helpers), and no domain imports another domain or the commands;
- every domain folder is a registered domain;
- no two modules of ``toolbox/`` import each other in a circle, however indirectly (imports
  inside functions count; those under ``if TYPE_CHECKING:`` do not, they never run);
- the rooms of ``toolbox/manipulation/`` import one way: each room only the rooms below it, and
  no room the domain's own modules at the top (``domain``, ``features``, ``config``, ...), but
  ``bounds`` (the numbers every configuration is bounded by, which imports no room).
"""

import ast
from pathlib import Path

import pytest

from toolbox import registry

PACKAGE = Path(__file__).resolve().parents[1] / "toolbox"
ROBOTICS = {"pydrake", "ompl", "meshcat"}
DOMAINS = {f"toolbox.{e.domain.split('.')[1]}" for e in registry.entries()}
COMMANDS = {"toolbox.run", "toolbox.view", "toolbox.pipeline", "toolbox.plan"}
FILES = sorted(PACKAGE.rglob("*.py"))

ROOMS = {  # room of toolbox/manipulation -> the rooms it may import
    "robot": set(),
    "scene": {"robot"},
    "seeds": {"robot", "scene"},
    "judge": {"robot", "scene"},
    "optimize": {"robot", "scene", "judge"},
    "report": {"robot", "scene", "seeds", "judge", "optimize"},
}
BASE = {"toolbox.manipulation.bounds"}
"""Modules at the top of toolbox/manipulation/ that every room may import: plain data (the
numbers every room's configuration is bounded by) that import no other manipulation module."""
MAX_TOP_MODULES = 12


def _module(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


MODULES = {_module(p): p for p in FILES}


def _runtime_nodes(tree: ast.AST):
    """Every node but those under ``if TYPE_CHECKING:``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and isinstance(child.test, ast.Name) and child.test.id == "TYPE_CHECKING":
                stack.extend(child.orelse)
                continue
            stack.append(child)


def _imports(path: Path) -> set[str]:
    """Top-level packages and ``toolbox.<part>`` names a file imports (for the coarse rules)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                names.add(".".join(parts[:2]) if parts[0] == "toolbox" else parts[0])
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            parts = node.module.split(".")
            names.add(".".join(parts[:2]) if parts[0] == "toolbox" and len(parts) > 1 else parts[0])
            if node.module == "toolbox":
                names.update(f"toolbox.{alias.name}" for alias in node.names)
    return names


def _known(name: str) -> str | None:
    """The module of ``toolbox`` a dotted name is, or lies in."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def module_imports(path: Path) -> set[str]:
    """The modules of ``toolbox`` that a file imports when it runs (``from pkg import mod``
    imports ``pkg.mod``; ``from pkg import name`` imports ``pkg``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = set()
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            found.update(m for a in node.names if (m := _known(a.name)))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                target = full if full in MODULES else _known(node.module)
                if target:
                    found.add(target)
    return found - {_module(path)}


GRAPH = {name: module_imports(path) for name, path in MODULES.items()}


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(PACKAGE)) for p in FILES])
def test_import_boundaries(path):
    rel = path.relative_to(PACKAGE)
    names = _imports(path)
    if rel.parts[0] == "conseqopt":
        bad = {n for n in names if n.startswith("toolbox.") and n != "toolbox.conseqopt"}
        bad |= names & ROBOTICS
        assert not bad, f"{rel}: toolbox.conseqopt must not import {sorted(bad)}"
    if "pydrake" in names:
        allowed = rel.parts[0] == "manipulation" or rel.as_posix() == "report/meshcat.py"
        assert allowed, f"{rel}: pydrake may be imported only in toolbox/manipulation/ and report/meshcat.py"
    if rel.parts[0] == "report":
        bad = names & DOMAINS
        assert not bad, f"{rel}: toolbox/report must not import a domain ({sorted(bad)})"
    own = f"toolbox.{rel.parts[0]}"
    if own in DOMAINS:
        bad = names & ((DOMAINS - {own}) | COMMANDS)
        assert not bad, f"{rel}: a domain must not import {sorted(bad)}"


def test_ompl_in_exactly_one_file():
    users = [p.relative_to(PACKAGE).as_posix() for p in FILES if "ompl" in _imports(p)]
    assert users == ["manipulation/optimize/fallback.py"], f"ompl must be imported in exactly one file; found {users}"


def test_every_domain_folder_is_registered():
    folders = {p.parent.name for p in PACKAGE.glob("*/config.py")}
    assert folders == {d.split(".")[1] for d in DOMAINS}, (folders, DOMAINS)


def test_no_file_over_400_lines():
    long = {p.relative_to(PACKAGE).as_posix(): n for p in FILES
            if (n := len(p.read_text().splitlines())) > 400}
    assert not long, f"files over 400 lines: {long}"


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iteratively)."""
    index, low, on_stack, stack, found, counter = {}, {}, set(), [], [], [0]
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = counter[0]
                counter[0] += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph.get(child, ())))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return found


def test_the_cycle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circles():
    circles = _cycles(GRAPH)
    assert not circles, "modules that import each other in a circle: " + "; ".join(
        " <-> ".join(c) for c in circles)


def _room(module: str) -> str | None:
    parts = module.split(".")
    if parts[:2] == ["toolbox", "manipulation"] and len(parts) > 2 and parts[2] in ROOMS:
        return parts[2]
    return None


@pytest.mark.parametrize("room", sorted(ROOMS))
def test_manipulation_rooms_import_one_way(room):
    bad = []
    for module, targets in GRAPH.items():
        if _room(module) != room:
            continue
        for target in targets:
            if not target.startswith("toolbox.manipulation"):
                continue
            other = _room(target)
            if target in BASE:
                continue
            if other != room and other not in ROOMS[room]:
                bad.append(f"{module} imports {target}")
    assert not bad, f"toolbox/manipulation/{room}/ may import only {sorted(ROOMS[room]) or 'no other room'}: {bad}"


def test_the_base_modules_import_no_room():
    for module in BASE:
        inside = {t for t in GRAPH[module] if t.startswith("toolbox.manipulation")}
        assert not inside, f"{module} is imported by every room and may import none: {sorted(inside)}"


def test_every_room_says_what_it_owns_and_may_import():
    for room in ROOMS:
        doc = ast.get_docstring(ast.parse((PACKAGE / "manipulation" / room / "__init__.py").read_text()))
        assert doc and "May import:" in doc, f"toolbox/manipulation/{room}/__init__.py: docstring with 'May import:'"
    folders = {p.name for p in (PACKAGE / "manipulation").iterdir() if (p / "__init__.py").exists()}
    assert folders == set(ROOMS), f"rooms of toolbox/manipulation/: {sorted(folders)} (the test knows {sorted(ROOMS)})"


def test_manipulation_top_level_is_small():
    top = sorted(p.name for p in (PACKAGE / "manipulation").glob("*.py"))
    assert len(top) <= MAX_TOP_MODULES, f"{len(top)} modules directly in toolbox/manipulation/: {top}"
