"""The quadrature reference PSF against physics: the analytic Airy pattern, convergence,
energy, symmetry, tilt, and its own Zernikes against vrr's (two independent implementations)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import j0, j1

import vrr
from vrr.optics import zernike as zk
from vrr.pointspread.quadrature import (
    pixel_intensity,
    pixel_nodes,
    pupil_nodes,
    reference_psf,
    zernike_sum,
)
from vrr.units import ARCMIN_RAD

WAVELENGTH_NM = 555.0
#: Reference vs the analytic pixel-integrated Airy, relative to its peak: both are quadratures
#: converged far below 1e-12 (measured 5e-15 to 2e-10), so 1e-9 leaves round-off room only.
AIRY_REL_TOL = 1e-9
#: L1 change when the default node counts are raised by half: the rules claim ~1e-9.
CONVERGED_L1 = 1e-8
#: Exact symmetries hold to round-off (complex128 sums of a few hundred thousand terms).
SYMMETRY_TOL = 1e-12


def _airy_pixels(n: int, diameter_mm: float, pitch_arcmin: float, nodes: int = 24) -> np.ndarray:
    """``(π R²)² (2 J1(v)/v)²`` averaged over each pixel by Gauss-Legendre, ``v = k R |s|``."""
    t, w = np.polynomial.legendre.leggauss(nodes)
    pitch = pitch_arcmin * ARCMIN_RAD
    axis = ((np.arange(n) - n // 2)[:, None] * pitch + 0.5 * pitch * t[None, :]).ravel()
    v = math.pi * diameter_mm / (WAVELENGTH_NM * 1e-6) * np.hypot(axis[:, None], axis[None, :])
    safe = np.where(v > 0.0, v, 1.0)
    intensity = np.where(v > 0.0, (2.0 * j1(safe) / safe) ** 2, 1.0).reshape(n, nodes, n, nodes)
    peak = (math.pi * (0.5 * diameter_mm) ** 2) ** 2
    return peak * np.einsum("ajbk,j,k->ab", intensity, 0.5 * w, 0.5 * w)


@pytest.mark.parametrize(("diameter", "size", "pitch"),
                         [(2.0, 25, 0.5), (3.0, 25, 0.5), (6.0, 25, 0.5), (6.0, 61, 1.0)])
def test_clear_pupil_is_the_airy_pattern_absolutely(diameter: float, size: int,
                                                    pitch: float) -> None:
    """Not only the shape: the unnormalised intensity is ``(π R²)²`` at the centre; and far
    out (61 px of 1′ at 6 mm: the rows' rule must resolve the phase ``k s_y R sin θ``, π/2
    times faster in ``θ`` than a chord's; with as many rows as chord nodes this missed)."""
    pixels, _ = pixel_intensity(vrr.Wavefront({}, diameter, WAVELENGTH_NM), pitch_arcmin=pitch,
                                size_px=size)
    truth = _airy_pixels(size, diameter, pitch)
    assert np.max(np.abs(pixels - truth)) <= AIRY_REL_TOL * truth.max()


def test_converges_as_nodes_increase() -> None:
    """Raising both node counts by half moves the PSF by < 1e-8; halving them does not."""
    wf = vrr.Wavefront({4: 0.8, 7: -0.3, 12: 0.1}, 4.0, WAVELENGTH_NM)
    base = reference_psf(wf, pitch_arcmin=0.5, size_px=41)
    pixels, _ = pixel_intensity(wf, pitch_arcmin=0.5, size_px=41)
    n_pupil = pupil_nodes(wf, 20.5 * 0.5 * ARCMIN_RAD)
    n_pixel = pixel_nodes(4.0, 0.5 * ARCMIN_RAD, WAVELENGTH_NM)
    finer = reference_psf(wf, pitch_arcmin=0.5, size_px=41, n_pupil=int(1.5 * n_pupil),
                          n_pixel=int(1.5 * n_pixel) + 1)
    coarse = reference_psf(wf, pitch_arcmin=0.5, size_px=41, n_pupil=n_pupil // 3,
                           n_pixel=max(1, n_pixel // 3))
    assert np.abs(finer - base).sum() < CONVERGED_L1
    assert np.abs(coarse - base).sum() > 100 * CONVERGED_L1  # the check can fail
    assert pixels.min() >= 0.0


def test_energy_inside_the_field_is_bounded_by_the_airy_encircled_energy() -> None:
    """A square field of half-width ``a`` holds between EE(a) and EE(a√2) (Parseval total)."""
    diameter, pitch, n = 3.0, 0.5, 31
    pixels, total = pixel_intensity(vrr.Wavefront({}, diameter, WAVELENGTH_NM),
                                    pitch_arcmin=pitch, size_px=n)
    inside = (pitch * ARCMIN_RAD) ** 2 * float(pixels.sum()) / total
    a = 0.5 * n * pitch * ARCMIN_RAD
    ee = [1.0 - j0(v) ** 2 - j1(v) ** 2
          for v in (math.pi * diameter * r / (WAVELENGTH_NM * 1e-6) for r in (a, a * math.sqrt(2)))]
    assert ee[0] < inside < ee[1]


def test_defocus_loses_light_from_the_field_but_never_creates_it() -> None:
    """Parseval: the same pupil's light, spread wider by defocus, fills a fixed field less."""
    clear = vrr.Wavefront({}, 4.0, WAVELENGTH_NM)
    options = dict(pitch_arcmin=0.5, size_px=21)
    sharp, total = pixel_intensity(clear, **options)
    blurred, total_blurred = pixel_intensity(clear.with_defocus(1.0), **options)
    assert total_blurred == pytest.approx(total, rel=1e-12)
    assert blurred.sum() < sharp.sum() < total / (0.5 * ARCMIN_RAD) ** 2


def test_rotationally_symmetric_wavefront_gives_a_symmetric_psf() -> None:
    ref = reference_psf(vrr.Wavefront({4: 0.6, 12: 0.15}, 5.0, WAVELENGTH_NM),
                        pitch_arcmin=0.5, size_px=33)
    for image in (ref[::-1], ref[:, ::-1], ref.T):
        assert np.max(np.abs(image - ref)) < SYMMETRY_TOL


def test_vertical_coma_is_mirror_symmetric_left_right_only() -> None:
    """``Z(3,−1) ∝ sin θ`` is even in x, odd in y: its PSF mirrors left-right, not up-down."""
    ref = reference_psf(vrr.Wavefront({7: 0.3}, 5.0, WAVELENGTH_NM), pitch_arcmin=0.5,
                        size_px=33)
    assert np.max(np.abs(ref[:, ::-1] - ref)) < SYMMETRY_TOL
    assert np.abs(ref[::-1] - ref).sum() > 0.05


def test_tilt_moves_the_psf_to_the_patients_left_by_whole_pixels() -> None:
    """``c(1,1)`` with slope ``2 c / R`` (mrad for µm over mm) of exactly 3 px: OSA +x is the
    patient's left (:mod:`vrr.pointspread`), so the image moves 3 columns left."""
    diameter, pitch = 3.0, 0.5
    c11 = 3 * pitch * ARCMIN_RAD * 1e3 * (0.5 * diameter) / 2.0
    clear = reference_psf(vrr.Wavefront({}, diameter, WAVELENGTH_NM), pitch_arcmin=pitch,
                          size_px=41)
    tilted = reference_psf(vrr.Wavefront({2: c11}, diameter, WAVELENGTH_NM), pitch_arcmin=pitch,
                           size_px=41)
    # compare on the columns both fields hold, each renormalised there
    a, b = tilted[5:-5, 2:-8], clear[5:-5, 5:-5]
    assert np.abs(a / a.sum() - b / b.sum()).sum() < 1e-9


def test_own_zernikes_agree_with_vrr_optics(rng: np.random.Generator) -> None:
    """Two implementations (factorial sum here, Jacobi recurrence in vrr.optics.zernike)."""
    radius = 2.5
    x, y = rng.uniform(-radius, radius, (2, 200))
    coefficients = {j: float(c) for j, c in enumerate(rng.normal(0.0, 0.2, 66)) if j > 0}
    wf = vrr.Wavefront(coefficients, 2 * radius, WAVELENGTH_NM)
    rho, theta = np.hypot(x, y) / radius, np.arctan2(y, x)
    expected = sum(c * zk.zernike(*zk.ansi_to_nm(j), rho, theta) for j, c in coefficients.items())
    assert np.allclose(zernike_sum(wf, x, y), expected, rtol=0.0, atol=1e-10)


def test_clear_engine_psf_within_its_documented_airy_error() -> None:
    """The engine's default wave PSF of a clear 3 mm pupil (vrr.pointspread.wave: L1 ≈ 4e-4)."""
    engine = vrr.psf(vrr.Wavefront({}, 3.0, WAVELENGTH_NM), method="wave", cache=False)
    ref = reference_psf(vrr.Wavefront({}, 3.0, WAVELENGTH_NM), pitch_arcmin=0.5,
                        size_px=engine.shape[0])
    assert np.abs(engine - ref).sum() < 5e-4


@pytest.mark.parametrize(
    "kwargs",
    [dict(pitch_arcmin=0.0, size_px=9), dict(pitch_arcmin=0.5, size_px=8),
     dict(pitch_arcmin=0.5, size_px=9, stiles_crawford_rho=-1.0)],
)
def test_bad_arguments_are_named(kwargs: dict) -> None:
    name = next(k for k, v in kwargs.items() if v in (0.0, 8, -1.0))
    with pytest.raises(ValueError, match=name):
        reference_psf(vrr.Wavefront({}, 3.0, WAVELENGTH_NM), **kwargs)


def test_orders_beyond_the_factorial_sum_are_refused() -> None:
    wf = vrr.Wavefront({zk.nm_to_ansi(22, 0): 0.01}, 3.0, WAVELENGTH_NM)
    with pytest.raises(ValueError, match="order 22"):
        reference_psf(wf, pitch_arcmin=0.5, size_px=9)
