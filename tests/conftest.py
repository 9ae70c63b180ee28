"""Shared test fixtures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, so every random test is repeatable."""
    return np.random.default_rng(20261213)


@pytest.fixture
def repo_root() -> Path:
    return REPO
