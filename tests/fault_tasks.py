"""Tasks for the fault tests, importable by spawned workers at little cost (no toolbox import)."""

import os
from pathlib import Path


def square(calls_dir: str, key: int) -> int:
    """A task that leaves one line per call in ``calls_dir/KEY``."""
    with open(Path(calls_dir) / str(key), "a") as calls:
        calls.write(f"{os.getpid()}\n")
    return key * key


def die_once(calls_dir: str, key: int) -> int:
    """Takes its worker down the first time it runs for ``key``, then works."""
    first = not (Path(calls_dir) / str(key)).exists()
    result = square(calls_dir, key)
    if first:
        os._exit(3)
    return result


def die_always(calls_dir: str, key: int) -> int:
    square(calls_dir, key)
    os._exit(3)


def calls(calls_dir: Path, key: int) -> int:
    path = Path(calls_dir) / str(key)
    return len(path.read_text().splitlines()) if path.exists() else 0
