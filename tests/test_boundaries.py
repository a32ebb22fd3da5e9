"""Import boundaries of ARCHITECTURE.md, checked by walking the package with ``ast``."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "toolbox"
ROBOTICS = {"pydrake", "ompl", "meshcat"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0] if not node.module.startswith("toolbox.")
                      else ".".join(node.module.split(".")[:2]))
    return names


FILES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(PACKAGE)) for p in FILES])
def test_import_boundaries(path):
    rel = path.relative_to(PACKAGE)
    names = _imports(path)
    if rel.parts[0] == "conseqopt":
        bad = names & (ROBOTICS | {"toolbox.manipulation", "toolbox.navigation", "toolbox.report",
                                  "toolbox.pipeline"})
        assert not bad, f"{rel}: toolbox.conseqopt must not import {sorted(bad)}"
    if "pydrake" in names:
        allowed = rel.parts[0] == "manipulation" or rel.as_posix() == "report/recording.py"
        assert allowed, f"{rel}: pydrake may be imported only in toolbox/manipulation/ and report/recording.py"
    if rel.parts[0] in ("manipulation", "navigation"):
        bad = names & {"toolbox.report", "toolbox.run"}
        assert not bad, f"{rel}: a domain must not import {sorted(bad)} (arrows point inward)"


def test_ompl_in_exactly_one_file():
    users = [p.relative_to(PACKAGE).as_posix() for p in FILES if "ompl" in _imports(p)]
    assert len(users) <= 1, f"ompl imported in {users}; only one file may"
