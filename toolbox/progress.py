"""Progress bars of the long stages (evaluation, fitting, the closed loop): one place decides
whether they show."""

from __future__ import annotations

import sys
from collections.abc import Iterable

from tqdm import tqdm


def hidden(progress: bool | None) -> bool:
    """Whether to hide a bar: ``progress=None`` shows it only on a terminal."""
    return not sys.stderr.isatty() if progress is None else not progress


def bar(iterable: Iterable | None = None, *, total: int | None = None, desc: str, unit: str,
        progress: bool | None = None) -> tqdm:
    """A tqdm bar on stderr, hidden off a terminal unless ``progress`` says otherwise."""
    return tqdm(iterable, total=total, desc=desc, unit=unit, disable=hidden(progress))
