"""Sub-aperture compositing for any PSF, and when it is needed (``subapertures="auto"``).

Sub-apertures for any PSF
    The layered composite runs once per cell ``a`` of a ``g × g`` split of the pupil with that
    cell's geometric PSFs ``G_a`` (the rays through the cell,
    :func:`vrr.pointspread.subaperture.subaperture_psfs`) and the results are summed with the
    cells' shares ``π_a`` (:func:`vrr.layered.compositing.composite`, ``aperture_weights``):
    partial occlusion then follows where in the pupil each ray passes. For geometric,
    single-wavelength PSFs that is the result. For wave, luminance or retinal PSFs ``K`` (or a
    caller's own), the cells give the parallax and the full aperture the diffraction and
    chromatic blur::

        out = C(K) + [C_cells(G_a) − C(Σ_a π_a G_a)]

    ``C`` the composite. With nothing to occlude the bracket is zero exactly (a composite of
    unoccluded planes is linear in the PSFs), so the result is the full-pupil one; at an
    occlusion it adds what the cells change there. Cost: ``g² + 2`` composites, the cells'
    and the summed PSFs' in one plane loop (:func:`vrr.layered.compositing.composite`,
    ``with_summed``): each plane's split, arrays, pull-push fill and forward FFTs are made
    once for all of them, and only the PSFs' transforms and products, the inverse FFTs and the
    blocking states are repeated per cell (to the bit what one loop per cell gives, where the
    cells' planes share a pyramid level; else each plane takes the finest level any of them
    chose, which only lowers the level's error).

    ``subapertures="auto"`` computes the bracket only where it can differ from zero: on crops
    around the occluding edges that hide a varying surface (:mod:`vrr.layered.crops`; to
    float32 round-off the whole frame's bracket there, and zero elsewhere, so the image there
    is the one-aperture one to the bit). Each plane that every cell blurs over at least a
    pixel of pyramid level :data:`AUTO_LEVEL`, or that no blurred edge can hide, is convolved
    on that level or a coarser one its cells' MTF allows, with the cells' PSFs integrated at
    that level's pitch; the others, near-focus surfaces partly hidden by blurred edges, whose
    texture the bracket carries, on the level their MTF allows (:func:`correction_levels`,
    :func:`hideable_planes`). The full-pupil composite ``C(K)`` is the one-aperture image, for
    geometric PSFs too. Cost: one composite of the frame and ``g² + 1`` of the crops, most of
    their planes at a quarter of their pixels or fewer.

    The level is chosen per plane, not per crop: box-averaging the crop's input instead (as
    before) mixes the vergences of the two sides of every occluding edge into surfaces that
    are not there, and loses the hidden near-focus planes' detail. That took ``"auto"`` below
    one aperture on development scenes s22-004 and -010 (−0.36, −0.44 dB) and on report
    scene s2026-008 (−0.70 dB); with the planes' own levels it is above on every scene of
    both seeds (s22-000 to -011: +0.05 dB at worst, at 1.10× the box-averaged crop's time;
    the report seed: +0.33 dB at worst, at 1.17×; docs/guide/occlusion-accuracy.md).

When sub-apertures are needed
    Blocking the blurred planes behind by the blurred coverage of what is nearer treats the
    two as independent over the pupil. That is exact when what is hidden is seen alike through
    every part of the pupil, and wrong where a surface partly hidden by a nearer blurred one
    has a PSF that varies across the pupil (its image through one part of the pupil is not the
    same as through another, and the occluder takes away different parts at different
    pixels). :func:`auto_grid` returns ``g = AUTO_GRID`` where both hold over at least
    :data:`AUTO_MIN_FRACTION` of the frame, else 1:

    * *partly hidden by a nearer blurred surface*: within the largest blur radius of a pixel
      lies a surface at least ``SELF_OCCLUSION_DPT`` nearer whose geometric blur radius is at
      least :data:`BLURRED_PX`;
    * *its PSF varies across the pupil*: the centroids of its ``g × g`` cells' PSFs
      (the mean ray slope over each cell, :func:`cell_spread_px`), less the parallax a focus
      change alone gives, spread over at least :data:`VARYING_PX`: the eye's aberrations
      (astigmatism, coma, spherical aberration) show the hidden surface differently through
      each part of the pupil.

    The parallax of defocus alone is left out on cost, not from the optics: sub-apertures help
    an aberration-free eye focused between a card and a wall (the ray gather's band: 34.9 →
    40.5 dB, tests/layered/test_occlusion.py) and the bundled road (an aberration-free 4 mm
    eye: 43.59 → 44.95 dB with ``K = 3`` over the whole frame), but counting it made
    ``"auto"`` take cells on the road for 43.18 dB at 6.5× the time (its crops and coarse
    levels do not keep the whole frame's gain there). ``subapertures=3`` forces them.

    Why ``K = 3`` lost 6 dB on the road (fixed): through one cell, neighbouring planes of one
    surface are displaced apart by the difference of their parallax (``Δv · u``: 0.25 D and a
    1.3 mm cell offset give 2.3 px at 0.5′), so the ground's planes no longer partition unity:
    their blurred coverages overlap and part in bands. The sky that the depth-peeled second
    layer puts behind the ground leaked through the bands, and the ground's farther planes
    were blocked by its nearer ones. Neither can happen in the eye: no pupil ray meets a
    continuous surface twice, and what lies behind a surface shows only near where it stops
    hiding it, within the two surfaces' parallax (:mod:`vrr.layered.edges`). Counting any
    occluding edge for the latter (as first done) still kept the sky behind the ground near the
    signs' edges; with the rule as stated, against the ray-traced eye on the 512 × 384 road,
    ``K = 3`` gains 1.36 dB over ``K = 1`` (44.95 against 43.59 dB; it lost 5.9 dB at first,
    then 3.6, then 0.49; docs/guide/occlusion-accuracy.md).

    Both are estimates from the wavefront's slopes on a coarse pupil grid and the vergence map
    at a quarter of its resolution: a few milliseconds, before any PSF is computed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from vrr.layered.edges import SELF_OCCLUSION_DPT, occluding_edges

__all__ = ["AUTO_GRID", "AUTO_MIN_FRACTION", "BLURRED_PX", "VARYING_PX", "cell_kernels",
           "composite_subapertures", "cell_spread_px", "plane_spreads_px", "hidden_reach_px",
           "needed_share", "auto_grid", "auto_crops", "AUTO_LEVEL", "correction_levels",
           "hideable_planes"]

#: Cells per side ``subapertures="auto"`` uses where they are needed (K = 16). The cells would
#: be fine enough once each is seen alike through all its parts, but the spread of a cell's
#: own 3 × 3 parts' centroids stays above :data:`VARYING_PX` on every grid that is affordable
#: (the seed-47 eyes, worst hidden surface: 2.1-35 px at g = 3, 2.0-31 at 4, 1.9-28 at 5: the
#: pupil's rim), so the grid is set by cost. Against 3 × 3 on the same renders, 4 × 4 gains
#: a median 0.57 dB on the report corpus (−0.08 to +1.93 dB) at 1.6× the warm time, 5 × 5
#: 0.9 dB at 3× (docs/guide/occlusion-accuracy.md, "Four cells a side").
AUTO_GRID = 4
#: Share of the frame that must be partly hidden and varying before sub-apertures are used.
AUTO_MIN_FRACTION = 0.002
#: A nearer surface whose geometric blur radius is below this (px) occludes as a sharp edge.
BLURRED_PX = 1.5
#: A hidden surface whose cells' centroids spread less than this (px) is seen alike through
#: every cell: half a pixel, below which the cells' images of it round to the same samples.
#: At 1 px the presbyope-60 eye (0.71-0.77 px at 4.3-4.5 mm) took no cells, and 3 × 3 cells
#: gain 2.0 dB on development scene s22-001 (``"auto"`` at 0.5 px: +1.65 dB).
VARYING_PX = 0.5
#: Finest pyramid level of the blurred planes in ``"auto"``'s correction
#: (:func:`correction_levels`). On the development corpus (seed 22, scenes 0-5) it kept all but
#: 0.0-0.4 dB of level 0's gain and never fell below one aperture, at 40-60 % of its time on
#: four scenes (90-100 % on two whose hidden planes are near the focus).
AUTO_LEVEL = 1
#: Pupil samples per side for the slope estimates of :func:`cell_spread_px`.
_SLOPE_SAMPLES = 36


def cell_kernels(eye, grid: int, defocus_of: Callable[[int], float], pitch_arcmin: float,
                 size_of: Callable[[int], int]
                 ) -> tuple[Callable[[int], np.ndarray], np.ndarray]:
    """Plane ``j`` -> ``(K, 3, n, n)`` geometric cell PSFs ``G_a`` (``n = size_of(j)``), and
    the cells' shares of the rays ``π``."""
    weights, _ = _cell_psfs(eye, 0.0, grid, 1, pitch_arcmin)

    def kernels(j: int) -> np.ndarray:
        cell_weights, cells = _cell_psfs(eye, defocus_of(j), grid, size_of(j), pitch_arcmin)
        if cell_weights.shape != weights.shape:  # (the cells of a pupil do not move)
            raise RuntimeError("sub-aperture cells changed between planes")
        return np.repeat(cells[:, None], 3, axis=1)

    return kernels, weights


#: Cell PSFs computed so far, by their request's key and the grid (a simulation meets the same
#: ones on every frame; they cost a fifth of a warm corpus frame with sub-apertures)
_CELLS: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]] = {}
_CELLS_HELD_BYTES = 256 * 2**20


def _cell_psfs(eye, defocus_dpt: float, grid: int, size_px: int,
               pitch_arcmin: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`vrr.pointspread.subaperture.subaperture_psfs`, memoised under the request's key."""
    from vrr.pointspread.subaperture import subaperture_psfs

    key = _cell_key(eye, defocus_dpt, grid, pitch_arcmin, size_px)
    held = _CELLS.get(key)
    if held is None:
        held = subaperture_psfs(eye, defocus_dpt=defocus_dpt, grid=grid, size_px=size_px,
                                pitch_arcmin=pitch_arcmin)
        while _CELLS and sum(c.nbytes for _, c in _CELLS.values()) + held[1].nbytes \
                > _CELLS_HELD_BYTES:
            del _CELLS[next(iter(_CELLS))]  # the oldest
        _CELLS[key] = held
    return held


def composite_subapertures(composite, prepared: dict, eye, grid: int,
                           defocus_of: Callable[[int], float], pitch_arcmin: float, *,
                           geometric: bool, crops: Sequence | None = None, level: int = 0,
                           full: np.ndarray | None = None, **options) -> np.ndarray:
    """The composite with ``grid × grid`` sub-apertures (module notes).

    ``composite`` is :func:`vrr.layered.compositing.composite` and ``prepared`` its arguments
    for the full pupil; ``geometric``: the plane PSFs are the eye's single-wavelength
    geometric ones (then the cells' composites are summed as they are), else the cells'
    geometric correction is added to the full-pupil composite of the given PSFs.
    ``crops``: ``[(context, interior), ...]`` boxes (:func:`vrr.layered.crops.bracket_crops`):
    the correction is computed on each context and kept on its interior only (zero elsewhere),
    for any PSFs, with the blurred planes on pyramid level ``level`` or coarser
    (:func:`correction_levels`); None: over the whole frame.
    ``full``: the full-pupil composite the correction is added to, when computed already (of
    ``prepared``'s input on another plane lattice: :func:`vrr.simulate`'s finer one).
    """
    if geometric and crops is None:
        cells, weights = _cells(eye, grid, defocus_of, pitch_arcmin)
        split = dict(prepared, kernel_of_plane=cells, kernels_of_planes=None)
        return composite(**split, aperture_weights=weights, **options)
    full = composite(**prepared, **options) if full is None else full
    if crops is None:
        # with nothing to occlude the cells' composite is the full one of Σ π_a G_a, exactly:
        # the difference is what the cells change at occlusions, added to the given PSFs'
        correction = _correction(composite, prepared, eye, grid, defocus_of, pitch_arcmin, 0,
                                 options)
    else:
        correction = np.zeros_like(full)
        local = dict(options, overscan_px=0, progress=False)
        for context, interior in crops:
            rows, cols = slice(context[0], context[1]), slice(context[2], context[3])
            inner = (slice(interior[0] - context[0], interior[1] - context[0]),
                     slice(interior[2] - context[2], interior[3] - context[2]))
            cropped = dict(prepared, rgb=prepared["rgb"][rows, cols],
                           vergence_dpt=prepared["vergence_dpt"][rows, cols],
                           behind=[(b[rows, cols], v[rows, cols]) for b, v in prepared["behind"]])
            correction[interior[0]:interior[1], interior[2]:interior[3]] = _correction(
                _quiet(composite), cropped, eye, grid, defocus_of, pitch_arcmin, level,
                local)[inner]
    # the correction can take a dark pixel of the full composite a little below zero, where
    # the cells' geometric occlusion differs from the full PSFs' diffraction: light is >= 0
    return np.maximum(full + correction, 0.0)


def _cell_key(eye, defocus_dpt: float, grid: int, pitch_arcmin: float,
              size_px: int | None = None) -> tuple[str, int]:
    """The cells' PSFs' cache key: their geometric request's and the grid."""
    from vrr.pointspread.request import PSFRequest

    return (PSFRequest.from_optics(eye, defocus_dpt=defocus_dpt, pitch_arcmin=pitch_arcmin,
                                   method="geometric", size_px=size_px).key, grid)


def _cells(eye, grid: int, defocus_of: Callable[[int], float], pitch_arcmin: float):
    """Plane -> cells' PSFs and their shares (at ``pitch_arcmin``)."""
    from vrr.pointspread import psf

    def size_of(j: int) -> int:
        return psf(eye, defocus_dpt=defocus_of(j), method="geometric",
                   pitch_arcmin=pitch_arcmin).shape[-1]

    return cell_kernels(eye, grid, defocus_of, pitch_arcmin, size_of)


def _correction(composite, prepared: dict, eye, grid: int, defocus_of, pitch_arcmin: float,
                level: int, options: dict) -> np.ndarray:
    """``C_cells(G_a) − C(Σ_a π_a G_a)`` of ``prepared``'s input, each blurred plane convolved
    on pyramid level ``level`` or coarser (:func:`correction_levels`; module notes)."""
    cells, weights = _cells(eye, grid, defocus_of, pitch_arcmin)
    split = dict(prepared, kernel_of_plane=cells, kernels_of_planes=None)
    if level > 0:
        planes = np.asarray(prepared["planes_dpt"])
        defocus = [defocus_of(j) for j in range(planes.size)]
        least = correction_levels(eye, defocus, level, grid=grid, pitch_arcmin=pitch_arcmin)
        # the correction carries the light of what blurred edges partly hide: a sharp plane
        # nothing hides (a sharp occluder in front) changes it only through its blocking,
        # alike for the cells and their sum, and goes on the coarse level too (on s22-007 this
        # cost 0.11 dB and saved 40 % of the time)
        radius = plane_spreads_px(eye, defocus, 0.0, pitch_arcmin=pitch_arcmin)[1]
        least = np.where(hideable_planes(prepared["vergence_dpt"], planes, radius), least,
                         level)
        split.update(_at_levels(eye, grid, defocus_of, pitch_arcmin, least))
    # the cells' and their summed PSFs' composites from one plane loop (compositing.composite)
    cells_image, summed = composite(**split, aperture_weights=weights, with_summed=True,
                                    **options)
    return cells_image - summed


#: Pyramid levels of the cells' PSFs chosen so far (a pure function of the request)
_CELL_LEVELS: dict[tuple, tuple[int, float]] = {}
_CELL_LEVELS_HELD = 4096


def _at_levels(eye, grid: int, defocus_of, pitch_arcmin: float, least: np.ndarray) -> dict:
    """:func:`~vrr.layered.compositing.composite`'s ``kernels_of_planes`` and
    ``levels_of_planes`` for the cells: plane ``j`` with ``least[j] = L > 0`` on level ``L``
    or the coarser one its cells' MTF at that level's pitch allows (each cell's and their
    sum's, the finest), its PSFs integrated at that level's pitch (as a level-0 frame of a
    pitch ``2**L`` times coarser would have them); planes with ``L = 0`` as the frame's."""
    from vrr.layered.pyramid import choose_level

    def kernels_of_planes(js, done, *, levels):
        out = []
        for j, lv in zip(js, levels, strict=True):
            out.append(_cells(eye, grid, defocus_of, pitch_arcmin * 2**lv)[0](j))
            done()
        return out

    def levels_of_planes(js, tolerance):
        chosen = []
        for j in js:
            if least[j] == 0:
                chosen.append(None)  # (the frame's pitch, the level from the MTF)
                continue
            pitch = pitch_arcmin * 2 ** int(least[j])
            key = (_cell_key(eye, defocus_of(j), grid, pitch), float(tolerance))
            if key not in _CELL_LEVELS:
                kernels, weights = _cells(eye, grid, defocus_of, pitch)
                cells = kernels(j)[:, 0]
                sets = [*cells, np.tensordot(weights, cells, axes=1)]
                if len(_CELL_LEVELS) >= _CELL_LEVELS_HELD:
                    del _CELL_LEVELS[next(iter(_CELL_LEVELS))]  # the oldest
                _CELL_LEVELS[key] = min(
                    (choose_level(k[None], tolerance, at_level=True) for k in sets),
                    key=lambda c: c[0])
            extra, bound = _CELL_LEVELS[key]
            chosen.append((int(least[j]) + extra, bound))
        return chosen

    return dict(kernels_of_planes=kernels_of_planes, levels_of_planes=levels_of_planes)


def hideable_planes(vergence_dpt: np.ndarray, planes_dpt: np.ndarray,
                    radius_px: np.ndarray) -> npt.NDArray[np.bool_]:
    """``(P,)``: the planes that a blurred occluding edge of the frame can partly hide, those at
    least ``SELF_OCCLUSION_DPT`` farther than the nearest plane holding such an edge (radius at
    least :data:`BLURRED_PX`); the only ones whose light the cells' correction carries."""
    planes = np.asarray(planes_dpt, dtype=np.float64)
    edge = occluding_edges(vergence_dpt)
    at = np.clip(np.searchsorted(planes, np.asarray(vergence_dpt)[edge]), 0, planes.size - 1)
    blurred = at[np.asarray(radius_px)[at] >= BLURRED_PX]
    if blurred.size == 0:
        return np.zeros(planes.size, dtype=bool)
    return planes <= planes[blurred.max()] - SELF_OCCLUSION_DPT


def correction_levels(eye, defocus_dpt: npt.ArrayLike, level: int, *, grid: int = AUTO_GRID,
                      pitch_arcmin: float = 0.5) -> npt.NDArray[np.int64]:
    """``(P,)``: the finest pyramid level on which the cells' correction convolves each plane:
    ``level`` where each of its ``grid × grid`` cells' geometric PSFs has a radius (its rays'
    largest distance from their centroid) of at least that level's pixel, ``2**level`` frame
    pixels, else 0 (then the level the PSFs' MTF allows).

    The correction convolves each plane with the cells' PSFs, which are narrower than the full
    pupil's: a fifth to a half of its radius for defocus, and near the focus of an eye with
    spherical aberration a small part of it. A plane that one cell blurs over less than a
    coarse pixel holds detail there that the level's box average and resampled PSFs would
    lose; one blurred over more holds none finer than the level keeps, and its MTF may put it
    coarser still (:func:`vrr.layered.pyramid.choose_level`).
    """
    pitch = pitch_arcmin * math.pi / (180.0 * 60.0)
    gx0, gy0, inside, unit = _slopes(eye, 0.0)
    gx1, gy1 = _slopes(eye, 1.0)[:2]
    cells = _cells_of(inside, unit, grid)
    out = []
    for d in np.ravel(np.asarray(defocus_dpt, dtype=np.float64)):
        gx, gy = gx0 + d * (gx1 - gx0), gy0 + d * (gy1 - gy0)  # (linear in the defocus)
        sharpest = min(float(np.max(np.hypot(gx[keep] - gx[keep].mean(),
                                             gy[keep] - gy[keep].mean()))) for keep in cells)
        out.append(int(level) if sharpest / pitch >= 2**level else 0)
    return np.asarray(out, dtype=np.int64)


def _quiet(composite):
    """A crop's composite: the frame's border warning is the full composite's to give."""
    import warnings

    from vrr.layered.border import ApproximateBorderWarning

    def quiet(**arguments) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ApproximateBorderWarning)
            return composite(**arguments)

    return quiet


def auto_crops(eye, prepared: dict, sharp_dpt: float, *, pitch_arcmin: float = 0.5) -> list:
    """``subapertures="auto"``: the crops where the cells' correction is computed
    (:func:`vrr.layered.crops.bracket_crops`), ``[]`` where none is needed
    (:func:`needed_share` below :data:`AUTO_MIN_FRACTION`)."""
    from vrr.layered.crops import bracket_crops

    v, planes = prepared["vergence_dpt"], prepared["planes_dpt"]
    spread, radius = plane_spreads_px(eye, planes, sharp_dpt, pitch_arcmin=pitch_arcmin)
    if _needed(v, planes, spread, radius).mean() < AUTO_MIN_FRACTION:
        return []
    return bracket_crops(v, planes, radius, hidden_reach_px(planes, spread, radius),
                         behind_dpt=[b for _, b in prepared["behind"]])


def _slopes(eye, defocus_dpt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ray slopes ``(sx, sy)`` (rad) on a coarse pupil grid, the pupil mask and the cell labels."""
    from vrr.pointspread.polynomial import TensorPolynomial
    from vrr.pointspread.request import PSFRequest

    request = PSFRequest.from_optics(eye, defocus_dpt=defocus_dpt, pitch_arcmin=0.5,
                                     method="geometric")
    poly = TensorPolynomial(request.wavefront)
    radius = poly.radius_mm
    n = _SLOPE_SAMPLES
    axis = -radius + (np.arange(n) + 0.5) * (2.0 * radius / n)
    gx, gy = poly.grid_slopes(axis, axis)
    inside = axis[None, :] ** 2 + axis[:, None] ** 2 <= radius * radius
    return gx, gy, inside, axis / radius


def cell_spread_px(eye, defocus_dpt: float, *, grid: int = AUTO_GRID,
                   pitch_arcmin: float = 0.5) -> tuple[float, float]:
    """``(spread, radius)`` px: how far the ``grid × grid`` cells' PSF centroids lie from where
    a focus change alone would put them (the largest), and the geometric PSF's radius (the
    largest ray slope from its centroid).

    A focus change moves the ray through ``u`` by ``β u`` (``β`` the vergence error, isotropic);
    that part, fitted by least squares over the pupil, is taken out of the slopes before the
    cells' centroids are measured: what is left is how differently the aberrations (and
    astigmatism, an anisotropic ``B u``) show a surface through each part of the pupil.
    """
    return _spread_and_radius(*_slopes(eye, defocus_dpt), grid, pitch_arcmin)


def _spread_and_radius(gx, gy, inside, unit, grid: int, pitch_arcmin: float) -> tuple[float, float]:
    """:func:`cell_spread_px` from the ray slopes on the coarse pupil grid."""
    pitch = pitch_arcmin * math.pi / (180.0 * 60.0)
    ux, uy = np.broadcast_to(unit[None, :], gx.shape), np.broadcast_to(unit[:, None], gx.shape)
    cx, cy = gx[inside].mean(), gy[inside].mean()
    radius = float(np.max(np.hypot(gx[inside] - cx, gy[inside] - cy))) / pitch
    x, y = ux[inside], uy[inside]
    beta = float(np.sum((gx[inside] - cx) * x + (gy[inside] - cy) * y) / np.sum(x * x + y * y))
    rx, ry = gx - cx - beta * ux, gy - cy - beta * uy
    cells = _cells_of(inside, unit, grid)
    spread = max(math.hypot(rx[keep].mean(), ry[keep].mean()) for keep in cells)
    return spread / pitch, radius


def _cells_of(inside: np.ndarray, unit: np.ndarray, grid: int) -> list[np.ndarray]:
    """The coarse pupil grid's samples in each of the ``grid × grid`` cells (masks; the empty
    corner cells of a small grid left out)."""
    cell = np.minimum(((unit + 1.0) / 2.0 * grid).astype(int), grid - 1)
    label = cell[:, None] * grid + cell[None, :]
    masks = [inside & (label == a) for a in range(grid * grid)]
    return [keep for keep in masks if keep.any()]


def plane_spreads_px(eye, planes_dpt: npt.ArrayLike, sharp_dpt: float, *,
                     pitch_arcmin: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """``(spread, radius)``, ``(P,)`` px each: :func:`cell_spread_px` of every plane.

    The slopes are linear in the defocus (it adds to one Zernike coefficient), so they are
    computed at two defocuses and the planes' interpolated: two slope grids, not ``P``.
    """
    planes = np.asarray(planes_dpt, dtype=np.float64)
    gx0, gy0, inside, unit = _slopes(eye, 0.0)
    gx1, gy1 = _slopes(eye, 1.0)[:2]
    stats = np.array([_spread_and_radius(gx0 + d * (gx1 - gx0), gy0 + d * (gy1 - gy0), inside,
                                         unit, AUTO_GRID, pitch_arcmin)
                      for d in planes - sharp_dpt])
    return stats[:, 0], stats[:, 1]


def hidden_reach_px(planes_dpt: npt.ArrayLike, spread_px: np.ndarray,
                    radius_px: np.ndarray) -> np.ndarray:
    """``(P,)`` px: for an occluding edge at each plane, the largest blur radius of the varying
    surfaces at least ``SELF_OCCLUSION_DPT`` farther that it can hide (0 where the edge is
    sharp, below :data:`BLURRED_PX`, or hides nothing varying: the cells change nothing
    there)."""
    planes = np.asarray(planes_dpt, dtype=np.float64)
    reach = np.zeros(planes.size)
    for k in range(planes.size):
        behind = (planes <= planes[k] - SELF_OCCLUSION_DPT) & (spread_px >= VARYING_PX)
        if radius_px[k] >= BLURRED_PX and behind.any():
            reach[k] = float(radius_px[behind].max())
    return reach


def needed_share(eye, vergence_dpt: np.ndarray, planes_dpt: npt.ArrayLike, sharp_dpt: float,
                 *, pitch_arcmin: float = 0.5) -> float:
    """The share of the frame that is partly hidden by a nearer blurred surface and seen
    differently through each cell (module notes).

    An occluding edge is a jump of at least ``SELF_OCCLUSION_DPT`` between neighbouring pixels
    (one continuous surface, a ground, has none: it does not occlude itself); its nearer side
    hides, within its geometric blur radius, what lies at least that much farther.
    """
    v = np.asarray(vergence_dpt, dtype=np.float64)
    planes = np.asarray(planes_dpt, dtype=np.float64)
    spread, radius = plane_spreads_px(eye, planes, sharp_dpt, pitch_arcmin=pitch_arcmin)
    return float(_needed(v, planes, spread, radius).mean())


def _needed(v: np.ndarray, planes: np.ndarray, spread: np.ndarray,
            radius: np.ndarray) -> np.ndarray:
    """``(H, W)`` bool: :func:`needed_share`'s pixels, given the planes' spreads and radii."""
    from scipy.ndimage import distance_transform_edt

    needed = np.zeros(v.shape, dtype=bool)
    if not np.any(spread >= VARYING_PX):
        return needed  # (an aberration-free eye: nothing is seen differently through a cell)
    edge = occluding_edges(v)
    if not edge.any():
        return needed
    varying = np.interp(v, planes, spread) >= VARYING_PX
    level = np.clip(np.searchsorted(planes, v[edge]), 0, planes.size - 1)
    for k in np.unique(level):
        reach = float(radius[k])
        if reach < BLURRED_PX:
            continue
        sources = np.zeros(v.shape, dtype=bool)
        sources[np.flatnonzero(edge.ravel())[level == k] // v.shape[1],
                np.flatnonzero(edge.ravel())[level == k] % v.shape[1]] = True
        near = distance_transform_edt(~sources) <= reach
        needed |= near & (v <= planes[k] - SELF_OCCLUSION_DPT) & varying
    return needed


def auto_grid(eye, vergence_dpt: np.ndarray, planes_dpt: npt.ArrayLike, sharp_dpt: float,
              *, pitch_arcmin: float = 0.5) -> int:
    """``AUTO_GRID`` where sub-apertures are needed (:func:`needed_share` at least
    :data:`AUTO_MIN_FRACTION`), else 1. ``vergence_dpt``: the first visible surface's, D."""
    share = needed_share(eye, vergence_dpt, planes_dpt, sharp_dpt, pitch_arcmin=pitch_arcmin)
    return AUTO_GRID if share >= AUTO_MIN_FRACTION else 1
