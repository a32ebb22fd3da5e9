import os
from html.parser import HTMLParser
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))

# Worker processes and Dask workers must not each start a full BLAS thread pool.
os.environ.setdefault("OMP_NUM_THREADS", "1")


@pytest.fixture
def python() -> str:
    return sys.executable


class _References(HTMLParser):
    def __init__(self):
        super().__init__()
        self.external = []

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key in ("src", "href") and value and value.startswith(("http:", "https:", "//")):
                self.external.append((tag, value))


def external_references(html: str) -> list[tuple[str, str]]:
    """Tags of an HTML page that would load something from the network."""
    parser = _References()
    parser.feed(html)
    return parser.external
