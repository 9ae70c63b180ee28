"""Helpers shared by the tests (fixtures live in ``tests/conftest.py``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vrr.layered.reference import disk_psf
from vrr.quality import psnr_db

__all__ = ["PUPIL_MM", "PITCH_ARCMIN", "ROUND_OFF", "disk_kernels", "texture", "psnr", "write_text",
           "dot_scene"]

#: The aberration-free test eye's pupil, mm, and the image pitch, arcmin.
PUPIL_MM = 3.0
PITCH_ARCMIN = 0.5
#: float32 images through float32 FFTs: ~1e-6 relative round-off, far below any physical effect.
ROUND_OFF = 2e-5


def disk_kernels(defocus_dpt: float, pupil_mm: float = PUPIL_MM) -> np.ndarray:
    """The analytic defocus disk of an aberration-free eye, for all three channels."""
    return np.stack([disk_psf(defocus_dpt, pupil_mm, PITCH_ARCMIN)] * 3)


def texture(rng: np.random.Generator, shape: tuple[int, int], scale: int = 3) -> np.ndarray:
    """A random (H, W, 3) float32 texture of ``scale``-pixel blocks."""
    h, w = shape
    coarse = rng.random((h // scale + 1, w // scale + 1, 3))
    return np.kron(coarse, np.ones((scale, scale, 1)))[:h, :w].astype(np.float32)


def psnr(test: np.ndarray, truth: np.ndarray) -> float:
    """PSNR of unit-range linear images, dB (:func:`vrr.quality.psnr_db` with peak 1)."""
    return psnr_db(truth, test, peak=1.0)


def write_text(folder: Path, text: str, name: str) -> Path:
    """``text`` written to ``folder / name``; the path."""
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def dot_scene(size_px: int, distance_m: float, radius_px: float, pitch_arcmin: float = 0.5) -> dict:
    """A Mitsuba scene dict: a white emitting sphere ``radius_px`` pixels wide on the axis."""
    radius = radius_px * math.tan(math.radians(pitch_arcmin / 60.0)) * distance_m
    return {
        "type": "scene",
        "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": size_px,
                                                    "height": size_px}},
        "dot": {"type": "sphere", "center": [0.0, 0.0, distance_m], "radius": radius,
                "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1, 1, 1]}}},
    }
