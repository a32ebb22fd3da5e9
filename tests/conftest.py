import os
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
