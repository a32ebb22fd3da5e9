"""Fixtures of the navigation tests."""

from __future__ import annotations

import pytest

from toolbox.navigation.config import NavigationConfig

from .helpers import small_config


@pytest.fixture
def config() -> NavigationConfig:
    return small_config()
