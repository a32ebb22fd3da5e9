"""Progress of the long stages (evaluation, fitting, the closed loop, the report's assets).

On a terminal a tqdm bar with the time left; off a terminal (a log file, CI, a pipe) a line
in the ``toolbox`` log at the start, at least every ``LOG_EVERY_S`` seconds, and at the end,
each with the count done, the rate and the time left, so ``run.log`` and a piped run's stdout
show that a long run is alive and when it will finish.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Iterable, Iterator

from tqdm import tqdm

LOG_EVERY_S = 30.0
"""Largest gap between two progress lines in the log off a terminal."""

log = logging.getLogger("toolbox")
ON_CONSOLE = {"progress": True}
"""Marks a progress line: ``python -m toolbox.run`` prints it on stdout too (off a terminal, a
piped run's output then says it is alive), where other INFO lines go only to ``run.log``."""


def progress_on_stdout() -> None:
    """For a command that keeps no ``run.log``: its progress lines (off a terminal) on stdout,
    once however often it is called."""
    if not any(getattr(h, "toolbox_progress", False) for h in log.handlers):
        handler = logging.StreamHandler(sys.stdout)
        handler.addFilter(lambda record: getattr(record, "progress", False))
        handler.setFormatter(logging.Formatter("%(message)s"))
        handler.toolbox_progress = True
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        log.propagate = False


def hidden(progress: bool | None) -> bool:
    """Whether to hide a bar: ``progress=None`` shows it only on a terminal."""
    return not sys.stderr.isatty() if progress is None else not progress


class LoggedProgress:
    """The part of tqdm's interface the stages use, reported as log lines."""

    def __init__(self, iterable: Iterable | None, total: int | None, desc: str, unit: str,
                 every_s: float = LOG_EVERY_S, clock=time.monotonic):
        self.iterable, self.desc, self.unit, self.every_s, self.clock = iterable, desc, unit, every_s, clock
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)
        self.total, self.n = total, 0
        self._start = self._last = clock()
        self._closed = False
        log.info("%s: started (%s %s)", desc, "?" if total is None else total, unit, extra=ON_CONSOLE)

    def _line(self) -> str:
        elapsed = self.clock() - self._start
        rate = self.n / elapsed if elapsed > 0 else 0.0
        text = f"{self.desc}: {self.n}" + (f"/{self.total}" if self.total is not None else "")
        text += f" {self.unit} in {elapsed:.0f} s"
        if self.total and rate > 0 and self.n < self.total:
            text += f", about {(self.total - self.n) / rate:.0f} s left"
        return text

    def update(self, n: int = 1) -> None:
        self.n += n
        now = self.clock()
        if now - self._last >= self.every_s:
            self._last = now
            log.info("%s", self._line(), extra=ON_CONSOLE)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            log.info("%s (done)", self._line(), extra=ON_CONSOLE)

    def __iter__(self) -> Iterator:
        for item in self.iterable:
            yield item
            self.update()
        self.close()

    def __enter__(self) -> "LoggedProgress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def bar(iterable: Iterable | None = None, *, total: int | None = None, desc: str, unit: str,
        progress: bool | None = None):
    """A tqdm bar on a terminal (or when ``progress`` is True), else progress lines in the log."""
    if hidden(progress):
        return LoggedProgress(iterable, total, desc, unit)
    return tqdm(iterable, total=total, desc=desc, unit=unit)
