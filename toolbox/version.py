"""The toolbox's version: the one place it is written, and the code a result was made by."""

import subprocess
from pathlib import Path

__version__ = "0.1.0"


def code_version() -> dict:
    """``{"toolbox": version, "git": describe}`` of the running code (``git`` ``None`` outside
    a git checkout)."""
    version = {"toolbox": __version__, "git": None}
    try:
        root = Path(__file__).resolve().parents[1]
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, timeout=5, check=False)
        if out.returncode == 0:
            version["git"] = out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return version
