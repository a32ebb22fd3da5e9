"""The kernels' decorator: cached on disk where numba can write, compiled per process where it
cannot (numba's ``cache=True`` alone fails at import there)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

_PROBE = ("from toolbox.manipulation.optimize import chain_kernels, kernels; "
          "print(type(kernels.obstacle_term._cache).__name__, "
          "type(chain_kernels.chain_poses._cache).__name__)")


@pytest.mark.parametrize("locators, expected", [
    ("IPythonCacheLocator", "NullCache NullCache"),  # outside IPython: no place to cache
    ("UserProvidedCacheLocator", "FunctionCache FunctionCache"),
])
def test_the_kernels_import_with_or_without_a_writable_cache(tmp_path, locators, expected):
    env = {**os.environ, "NUMBA_CACHE_LOCATOR_CLASSES": locators,
           "NUMBA_CACHE_DIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                          env=env, check=True)
    assert done.stdout.split() == expected.split()
