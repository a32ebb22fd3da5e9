"""Import boundaries of the architecture, checked by walking the package with ``ast``.

- ``toolbox/conseqopt`` imports no other part of the toolbox and no robotics package;
- ``pydrake`` only inside ``toolbox/manipulation/`` and the generic ``toolbox/report/meshcat.py``;
- ``ompl`` in exactly one file;
- ``toolbox/report`` imports no domain (a domain owns its pictures and may use the report's
  generic helpers), and no domain imports another domain or the commands;
- every domain folder is a registered domain.
"""

import ast
from pathlib import Path

import pytest

from toolbox import registry

PACKAGE = Path(__file__).resolve().parents[1] / "toolbox"
ROBOTICS = {"pydrake", "ompl", "meshcat"}
DOMAINS = {f"toolbox.{e.domain.split('.')[1]}" for e in registry.entries()}
COMMANDS = {"toolbox.run", "toolbox.view", "toolbox.pipeline"}


def _imports(path: Path) -> set[str]:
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


FILES = sorted(PACKAGE.rglob("*.py"))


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
    assert users == ["manipulation/fallback.py"], f"ompl must be imported in exactly one file; found {users}"


def test_every_domain_folder_is_registered():
    folders = {p.parent.name for p in PACKAGE.glob("*/config.py")}
    assert folders == {d.split(".")[1] for d in DOMAINS}, (folders, DOMAINS)


def test_no_file_over_400_lines():
    long = {p.relative_to(PACKAGE).as_posix(): n for p in FILES
            if (n := len(p.read_text().splitlines())) > 400}
    assert not long, f"files over 400 lines: {long}"
