"""Shared test fixtures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _no_user_settings(monkeypatch: pytest.MonkeyPatch, tmp_path_factory) -> None:
    """A developer's own memory budget or PSF cache never changes what a test sees.

    The on-disk PSF cache is off in every test (and in the commands tests start, which inherit
    the environment); the user's cache folder points into the test session's temporary
    folder, so nothing is ever written to the real one. Tests of the disk cache set
    ``VRR_PSF_CACHE`` or pass ``cache_dir`` themselves.
    """
    monkeypatch.delenv("VRR_MEMORY_GB", raising=False)
    monkeypatch.delenv("VRR_PSF_CACHE_MB", raising=False)
    monkeypatch.setenv("VRR_PSF_CACHE", "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "xdg-cache"))


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, so every random test is repeatable."""
    return np.random.default_rng(20261213)


@pytest.fixture
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="module")
def variant():
    """Mitsuba's preferred variant for one test module; the previous variant is restored after.

    Module-scoped so a module's renders share one variant; a module that needs Mitsuba asks
    for it (and skips cleanly where Mitsuba is not installed).
    """
    import warnings

    import mitsuba as mi

    from vrr.render import use_variant

    previous = mi.variant()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a machine without usable LLVM
        name = use_variant("auto")
    yield name
    if previous is not None and mi.variant() != previous:
        mi.set_variant(previous)
