"""The ray-traced eye's own render loop: pixel × pupil sampled jointly (sampler ``"sobol"``).

:func:`vrr.render.camera.render_colour` renders through ``mi.render``, whose samplers draw the
pixel's point and the pupil's point as two separate 2-D sets. Here each pixel's ``n`` samples
are the first ``n`` points of a 4-D Owen-scrambled Sobol set (:mod:`vrr.render.sobol`): Sobol
dimensions 1-2 (a (0, 2)-sequence) are the pupil point, which carries nearly all of a truth's
noise, and 3-4 the point in the pixel. Each ray comes from the sensor's own ``sample_ray``
(the same eye, pupil map and scatter as ``mi.render`` uses) and is shaded by the scene's
integrator with a Mitsuba ``ldsampler`` for its own dimensions (lights, bounces), seeded per
pixel like ``mi.render`` seeds it (``independent`` where ``ldsampler`` would round a half's
count up). A pixel is the mean of its samples (the box filter).

All of a pixel's samples of one half are taken in one call (a net is a whole set), so a call
holds as many rows as fit :data:`vrr.render.camera.SAMPLES_PER_CHUNK` samples.
"""

from __future__ import annotations

import numpy as np

from vrr.render.camera import SAMPLES_PER_CHUNK

__all__ = ["render_colour_sobol"]


def _integrator_sampler(sensor, spp):
    """The sensor's sampler for ``spp`` a pixel, or ``independent`` where it would round spp."""
    import mitsuba as mi

    sampler = sensor.sampler().clone()
    level = mi.log_level()
    mi.set_log_level(mi.LogLevel.Error)  # a rounded count warns; it is replaced below
    try:
        sampler.set_sample_count(spp)
    finally:
        mi.set_log_level(level)
    if int(sampler.sample_count()) != spp:
        sampler = mi.load_dict({"type": "independent", "sample_count": spp})
    sampler.set_samples_per_wavefront(spp)
    return sampler


def _render_rows(scene, sensor, integrator, row0, rows, width, height, spp, seed):
    """Mean colour of rows ``row0 .. row0 + rows`` at ``spp`` samples, float64 (rows, W, 3)."""
    import drjit as dr
    import mitsuba as mi

    from vrr.render.sobol import owen_sobol

    count = rows * width * spp
    index = dr.arange(mi.UInt32, count)
    pixel = index // spp + dr.opaque(mi.UInt32, row0 * width)
    sample = index % spp
    pixel_seed = pixel ^ dr.opaque(mi.UInt32, (seed * 0x27D4EB2F) & 0xFFFFFFFF)
    pupil_x, pupil_y, offset_x, offset_y = owen_sobol(sample, pixel_seed,
                                                      max(1, int(spp - 1).bit_length()))
    x = mi.Float(pixel % width) + offset_x
    y = mi.Float(pixel // width) + offset_y
    position = mi.Point2f(x / width, y / height)
    ray, weight = sensor.sample_ray_differential(mi.Float(0.0), mi.Float(0.0), position,
                                                 mi.Point2f(pupil_x, pupil_y))
    sampler = _integrator_sampler(sensor, spp)
    sampler.seed(dr.opaque(mi.UInt32, seed), count)
    with dr.suspend_grad():
        colour, _, _ = integrator.sample(scene, sampler, ray)
        colour = mi.Color3f(colour * weight)
        dr.eval(colour)  # one kernel for the paths; block_sum would trace them per channel
        # per channel: block_sum of a Color3f would mix the channels
        total = [dr.block_sum(colour[c], spp) for c in range(3)]
        dr.eval(total)
    return np.stack([np.array(t, dtype=np.float64) for t in total], axis=-1).reshape(
        rows, width, 3) / spp


def render_colour_sobol(scene, sensor, integrator, spp, seed, progress, halves=None):
    """As :func:`vrr.render.camera.render_colour`, with pixel × pupil jointly low-discrepancy.

    Each half is one set per pixel (its own seeds: ``seed * 65537 + pass``), so its spp need
    not be a power of two; every pixel's set is randomised independently.
    """
    import drjit as dr

    from vrr.progress import progress_bar
    from vrr.render.noise import HalfSums, split_halves

    halves = HalfSums() if halves is None else halves
    size = sensor.film().crop_size()
    width, height = int(size[0]), int(size[1])
    with progress_bar(spp, "vrr render: samples", unit="spp", enabled=progress) as bar:
        for half, count in enumerate(split_halves(spp)):
            if count == 0:
                continue
            pass_seed = halves.pass_seed(seed)
            rows_per_call = max(1, SAMPLES_PER_CHUNK // (width * count))
            image = np.empty((height, width, 3), dtype=np.float64)
            for row0 in range(0, height, rows_per_call):
                rows = min(rows_per_call, height - row0)
                image[row0:row0 + rows] = _render_rows(scene, sensor, integrator, row0, rows,
                                                       width, height, count, pass_seed)
                dr.sync_thread()
            halves.add(half, image, count)
            bar.update(count)
    return halves
