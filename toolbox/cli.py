"""The one way a command builds its ``--help``: a plain description, an example, the exit statuses."""

from __future__ import annotations

import argparse
import re

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")


def plain(text: str) -> str:
    """Docstring markup as plain text: ``code`` -> code, :func:`name` -> name."""
    return _ROLE.sub(r"\1", text).replace("``", "")


def parser(prog: str, doc: str, examples: list[str], exits: dict[int, str]) -> argparse.ArgumentParser:
    """An ``ArgumentParser`` for ``prog``: the first paragraph of ``doc`` as its description,
    then the examples and the exit statuses after the options."""
    epilog = "examples:\n" + "".join(f"  {e}\n" for e in examples)
    epilog += "\nexit status:\n" + "".join(f"  {code:<4} {meaning}\n" for code, meaning in sorted(exits.items()))
    return argparse.ArgumentParser(prog=prog, description=plain(doc.split("\n\n")[0]), epilog=epilog,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)


BAD_INPUT = "bad input: one line naming the file, line and key (nothing written)"
