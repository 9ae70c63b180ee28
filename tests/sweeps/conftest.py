"""A tiny sweep: a 32 x 24 two-depth EXR, two eyes, three focus distances (fast to simulate)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vrr
from tests.helpers import texture, write_text
from vrr.io.exr import format_targets

#: The tiny input's named targets, metres.
TARGETS = {"near": 0.5, "far": 2.0}
#: Frames of the tiny spec: 1 input x 2 eyes x 1 pupil x 3 focus distances.
FRAMES = 6

SPEC = """
inputs = ["tiny.exr"]
eyes = ["emmetrope", "sa.toml"]
focus = [1.0, "inf", "near"]
pupils_mm = [3.0]
format = "exr"
"""

#: Pure spherical aberration over 6 mm (the sweep views it through 3 mm).
SA_EYE = """
name = "sa"
[wavefront]
pupil_diameter_mm = 6.0
coefficients_um = { "12" = 0.1 }
[eye]
chromatic = false
"""


def write_tiny_input(path: Path, rng: np.random.Generator) -> Path:
    """A 32 x 24 texture, left half at 0.5 m, right half at 2 m, with named targets."""
    rgb = 0.8 * texture(rng, (24, 32))
    depth = np.where(np.arange(32)[None, :] < 16, 0.5, 2.0) * np.ones((24, 1), np.float32)
    return vrr.write_exr(path, rgb, depth, attributes={"vrr.targets": format_targets(TARGETS)})


@pytest.fixture(scope="session")
def tiny_psf_cache(tmp_path_factory) -> Path:
    """One on-disk PSF cache for every sweep test: the tiny frames need the same few PSFs."""
    return tmp_path_factory.mktemp("psf-cache")


@pytest.fixture
def tiny_spec(tmp_path, rng, tiny_psf_cache, monkeypatch) -> Path:
    """The tiny spec file, with its input and eye file beside it.

    ``VRR_PSF_CACHE`` points at the shared cache (worker processes inherit it), so only the
    first test pays for the PSFs; what each test checks does not depend on where PSFs come from.
    """
    monkeypatch.setenv("VRR_PSF_CACHE", str(tiny_psf_cache))
    write_tiny_input(tmp_path / "tiny.exr", rng)
    write_text(tmp_path, SA_EYE, "sa.toml")
    return write_text(tmp_path, SPEC, "spec.toml")
