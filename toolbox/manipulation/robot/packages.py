"""Where a robot's files are found: ``package://`` (the toolbox's own ``robots/``, installed as
the data package ``toolbox_robots``, and the packages a scenario names), ``dataset://`` (a
dataset fetched once) and plain paths, each checked before Drake reads it."""

from __future__ import annotations

import importlib.resources
from pathlib import Path
from typing import TYPE_CHECKING

from pydrake.multibody.parsing import PackageMap

from toolbox.domain import ConfigError
from toolbox.manipulation.robot.model_files import MAX_PACKAGE_XML_BYTES
from toolbox.safe_files import FileProblem, check_folder, check_regular_file

if TYPE_CHECKING:  # the robot's configuration imports the mesh checks, which import this
    from toolbox.manipulation.robot.config import RobotConfig

PACKAGE_NAME = "toolbox_robots"
ROBOTS_DIR = Path(str(importlib.resources.files(PACKAGE_NAME)))


def resolve_reference(reference: str, package_map: PackageMap | None = None) -> Path:
    """The file or folder a ``package://``, ``dataset://`` or plain reference names."""
    if reference.startswith("dataset://"):
        from toolbox.datasets import dataset_path  # raises naming the fetch command

        name, _, inside = reference[len("dataset://"):].partition("/")
        path = Path(dataset_path(name)) / inside
    elif reference.startswith("package://"):
        name, _, inside = reference[len("package://"):].partition("/")
        package_map = package_map or add_toolbox_packages(PackageMap())
        if not package_map.Contains(name):
            raise ConfigError(("robot", "packages"), f"package {name!r} of {reference} is not "
                              f"known; name its folder under robot.packages")
        path = Path(package_map.GetPath(name)) / inside
    else:
        path = Path(reference)
    if not path.exists():
        raise ConfigError(("robot",), f"{reference}: not found ({path})")
    return path


def add_toolbox_packages(package_map: PackageMap) -> PackageMap:
    """Register ``toolbox_robots`` (the installed ``robots/`` folder) in ``package_map``."""
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(ROBOTS_DIR / "package.xml"))
    return package_map


def add_packages(package_map: PackageMap, packages: dict[str, str],
                 loc: tuple = ("robot", "packages")) -> PackageMap:
    """``package_map`` with ``toolbox_robots`` and ``packages`` (NAME -> a folder, or its
    ``package.xml``, as a path or ``dataset://`` URL). A package that is neither, or that Drake
    refuses, is a :class:`ConfigError` at ``loc + (NAME,)``."""
    add_toolbox_packages(package_map)
    for name, reference in packages.items():
        path = resolve_reference(reference)
        try:
            if path.is_file():
                check_regular_file(path, MAX_PACKAGE_XML_BYTES, "package.xml")
                package_map.AddPackageXml(str(path))
            elif not package_map.Contains(name):
                check_folder(path, "package folder")
                package_map.Add(name, str(path))
        except FileProblem as problem:
            raise ConfigError((*loc, name), str(problem)) from None
        except RuntimeError as error:  # Drake's PackageMap refuses it (a bad package.xml, ...)
            raise ConfigError((*loc, name), f"{reference}: {first_line(error)}") from None
    return package_map


def first_line(error: Exception) -> str:
    """The first line of Drake's message."""
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def robot_package_map(package_map: PackageMap, robot: RobotConfig) -> PackageMap:
    """``package_map`` with ``toolbox_robots`` and the robot's own packages."""
    return add_packages(package_map, robot.packages)


__all__ = ["PACKAGE_NAME", "ROBOTS_DIR", "add_packages", "add_toolbox_packages", "first_line",
           "resolve_reference", "robot_package_map"]
