"""The toolbox's version: the one place it is written, and the code a result was made by."""

import platform
import subprocess
from importlib import metadata
from pathlib import Path

__version__ = "0.1.0"


PACKAGES = ("numpy", "scikit-learn", "drake")
"""The packages whose versions a result records beside Python's."""


def code_version() -> dict:
    """``{"toolbox": version, "git": describe, "packages": {name: version}}`` of the running
    code (``git`` ``None`` outside a git checkout; packages that are not installed left out)."""
    packages = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    version = {"toolbox": __version__, "git": None, "packages": packages}
    try:
        root = Path(__file__).resolve().parents[1]
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, timeout=5, check=False)
        if out.returncode == 0:
            version["git"] = out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return version
