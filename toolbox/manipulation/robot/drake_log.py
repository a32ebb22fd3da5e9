"""Drake's log, quieted where it only repeats what never matters here.

Drake's parser warns about parts of a robot file that planning never reads: tags it does not
support (``safety_controller``), mimic joints of fixed fingers, the inertia of links without
mass. A real robot file (MotionBenchMaker's Panda) gives some 20 such lines every time it is
parsed. :func:`install` adds a filter to the ``drake`` logger that drops exactly these
messages and says once per file, on the ``toolbox`` logger at INFO (``run.log``, not the
console), how many it dropped and of which kinds. Every other warning of Drake still shows.
"""

from __future__ import annotations

import logging
import re

BENIGN = {
    "an unsupported tag": re.compile(r"is currently unsupported and will be ignored"),
    "a mimic joint": re.compile(r"mimic element will be ignored"),
    "a link without mass": re.compile(r"While re-expressing as central inertia.*condition 'mass > 0' failed"),
}
"""The kinds of Drake warning that are dropped, each with the pattern of its message."""
_FILE = re.compile(r"^(?P<file>.+?):\d+: warning: ")

log = logging.getLogger("toolbox.manipulation.robot")


class BenignParserWarnings(logging.Filter):
    """Drops Drake's benign parser warnings; the first of each file is said once on ``log``."""

    def __init__(self) -> None:
        super().__init__()
        self.dropped: dict[tuple[str, str], int] = {}

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        kind = next((k for k, pattern in BENIGN.items() if pattern.search(message)), None)
        if kind is None:
            return True
        match = _FILE.match(message)
        key = (match.group("file") if match else "a robot file", kind)
        if key not in self.dropped:
            log.info("Drake's parser: %s in %s is ignored (planning never reads it); further such "
                     "warnings are not shown", kind, key[0])
        self.dropped[key] = self.dropped.get(key, 0) + 1
        return False


_FILTER = BenignParserWarnings()


def install() -> BenignParserWarnings:
    """Add the filter to the ``drake`` logger (once per process); returns it."""
    drake = logging.getLogger("drake")
    if _FILTER not in drake.filters:
        drake.addFilter(_FILTER)
    return _FILTER
