"""The wheel: every toolbox module and the robot models (``robots/`` as ``toolbox_robots``),
and a non-editable install finds the arm through the installed package, not the checkout."""

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ARM = "toolbox_iiwa14/urdf/iiwa14_primitive.urdf"


def _source_files(folder: Path) -> list[Path]:
    return sorted(p.relative_to(folder) for p in folder.rglob("*")
                  if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel built from a copy of the sources (the checkout gets no build/ or egg-info)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("toolbox", "robots"):
        shutil.copytree(ROOT / name, src / name, ignore=ignore)
    out = tmp_path_factory.mktemp("wheel")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         str(src), "-w", str(out)],
        capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    wheels = list(out.glob("toolbox-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def test_wheel_ships_the_robots_folder_as_toolbox_robots(wheel):
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        shipped = sorted(n.removeprefix("toolbox_robots/") for n in names
                         if n.startswith("toolbox_robots/"))
        assert shipped == [p.as_posix() for p in _source_files(ROOT / "robots")]
        assert archive.read(f"toolbox_robots/{ARM}") == (ROOT / "robots" / ARM).read_bytes()
        package_xml = archive.read("toolbox_robots/package.xml").decode()
    assert "<name>toolbox_robots</name>" in package_xml


def test_wheel_has_every_toolbox_module(wheel):
    """The packages are listed by name in pyproject.toml: a new one must be added there."""
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    expected = {f"toolbox/{p.as_posix()}" for p in _source_files(ROOT / "toolbox") if p.suffix == ".py"}
    missing = sorted(expected - names)
    assert not missing, f"not in the wheel (add the package to [tool.setuptools] packages): {missing}"


def test_installed_wheel_finds_the_arm_outside_the_checkout(wheel, tmp_path):
    target = tmp_path / "site"
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q",
         "--target", str(target), str(wheel)],
        capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stdout + install.stderr
    probe = (
        "import json, toolbox\n"
        "from toolbox.manipulation.robot.plant import ROBOTS_DIR, build_robot_diagram, resolve_arm_path\n"
        "diagram, arm = build_robot_diagram(None)\n"
        "print(json.dumps({'toolbox': toolbox.__file__, 'robots': str(ROBOTS_DIR),\n"
        "                  'arm': str(resolve_arm_path()),\n"
        "                  'positions': diagram.plant().num_positions()}))\n")
    # PYTHONPATH comes before the editable install's finder, so this imports the wheel's copy
    run = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(target)})
    assert run.returncode == 0, run.stderr
    seen = json.loads(run.stdout.strip().splitlines()[-1])
    assert Path(seen["toolbox"]).resolve() == (target / "toolbox" / "__init__.py").resolve()
    assert Path(seen["robots"]).resolve() == (target / "toolbox_robots").resolve()
    assert Path(seen["arm"]).resolve() == (target / "toolbox_robots" / ARM).resolve()
    assert seen["positions"] == 7
